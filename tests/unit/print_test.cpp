// Print output (issue 17): `stipple render` to SVG and PDF draws exactly the stipples of the PNG
// render of the same view (checked through the external rasterisers rsvg-convert and pdftoppm,
// per cell of an 8x8 grid), stays compact, and posters drawn in tiles match a small render.
// Scene: the engine's hierarchy of a generated torus (fixed seed).
#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "cli/commands.h"
#include "colour_assets.h"
#include "errors/errors.h"
#include "ink_grid.h"
#include "mesh_generators.h"
#include "pipeline/pipeline.h"
#include "preview/previews.h"
#include "preview/stipple_renderer.h"
#include "preview/view_refinement.h"

namespace stipple::preview {
namespace {

namespace fs = std::filesystem;
using test::ink_grid;
using test::max_relative_ink_difference;

// Acceptance: <= 5% ink per cell of an 8x8 grid, relative to the cell's ink; cells with less than
// 5% ink are held to 0.0025 absolute (a relative bound means nothing on near-empty paper).
constexpr double kInkBound = 0.05;
constexpr double kMinInk = 0.05;

struct TorusScene {
  fs::path dir = fs::temp_directory_path() / ("stipple_print_test_" + std::to_string(getpid()));
  fs::path build = dir / "build";
  TorusScene() {
    fs::create_directories(dir);
    test::write_obj(test::make_torus(1.0, 0.4, 96, 48), dir / "torus.obj");
    JobOptions o;
    o.points = 40000;
    o.seed = 3;
    run_pipeline({dir / "torus.obj", build}, o);
  }
  ~TorusScene() {
    std::error_code ec;
    fs::remove_all(dir, ec);
  }
};
TorusScene& scene() {
  static TorusScene s;
  return s;
}

// The options of one view, as `stipple render` takes them.
std::vector<std::string> view_args(int w, int h, const std::string& max_size = "3",
                                   const std::string& dpi = "96") {
  return {"--width",     std::to_string(w),
          "--height",    std::to_string(h),
          "--azimuth",   "25",
          "--elevation", "35",
          "--distance",  "2.6",
          "--max-size",  max_size,
          "--dpi",       dpi};
}

int render(const fs::path& out, std::vector<std::string> args) {
  args.insert(args.begin(), {scene().build.string(), "-o", out.string()});
  return cli::run_render(args);
}

std::string slurp(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

size_t count_of(const std::string& text, const std::string& needle) {
  size_t n = 0;
  for (size_t at = text.find(needle); at != std::string::npos; at = text.find(needle, at + 1)) ++n;
  return n;
}

void rasterise_svg(const fs::path& svg, const fs::path& png, int w, int h) {
  const std::string cmd = "rsvg-convert -w " + std::to_string(w) + " -h " + std::to_string(h) +
                          " -b white -o '" + png.string() + "' '" + svg.string() + "'";
  ASSERT_EQ(test::run_command(cmd), 0) << cmd << " (rsvg-convert: scripts/install-deps.sh)";
}

StippleShapes shapes_of(int w, int h, float max_size = 3.0f) {
  const BuildDirContent c = load_build_dir(scene().build);
  ViewParams v;
  v.width = w;
  v.height = h;
  v.azimuth_deg = 25;
  v.elevation_deg = 35;
  v.distance = 2.6;
  StippleParams p;
  p.max_size_px = max_size;
  // The points `stipple render` draws: the file's and the finer levels this view needs (issue 13).
  const RefinedView refined = refine_for_view(c.points, &*c.mesh, c.info.seed, v, p);
  StippleRenderer r(refined.points, &*c.mesh);
  return r.shapes(v, p);
}

TEST(PrintSvg, HasOneCircleForEachStippleThePngDraws) {
  const fs::path svg = scene().dir / "count.svg";
  ASSERT_EQ(render(svg, view_args(480, 360)), 0);
  const std::string text = slurp(svg);
  const size_t circles = count_of(text, "<circle ");
  const StippleShapes s = shapes_of(480, 360);
  EXPECT_EQ(circles, s.stipples.size());
  ASSERT_GT(s.drawn, 1000);
  // The PNG shows a stipple when any of its fragments passes the depth test; the SVG keeps those
  // whose centre does. They differ only at the rim of occluders.
  EXPECT_LT(std::abs(double(circles) - double(s.drawn)) / double(s.drawn), 0.01)
      << circles << " circles, " << s.drawn << " stipples drawn";
  EXPECT_LT(circles, size_t(s.sized));  // the depth test removed the hidden half of the torus
  EXPECT_EQ(text.rfind("</svg>"), text.size() - 7);
}

TEST(PrintSvg, RasterisedMatchesThePngInkPerCell) {
  const fs::path png = scene().dir / "view.png", svg = scene().dir / "view.svg",
                 raster = scene().dir / "view_svg.png";
  ASSERT_EQ(render(png, view_args(480, 360)), 0);
  ASSERT_EQ(render(svg, view_args(480, 360)), 0);
  rasterise_svg(svg, raster, 480, 360);
  const double d = max_relative_ink_difference(ink_grid(png), ink_grid(raster), kMinInk);
  std::printf("svg vs png: max cell ink difference %.4f\n", d);
  EXPECT_LE(d, kInkBound);
}

TEST(PrintPdf, RendersWithPdftoppmToThePngInkPerCell) {
  const fs::path png = scene().dir / "pdfview.png", pdf = scene().dir / "view.pdf";
  ASSERT_EQ(render(png, view_args(480, 360)), 0);
  ASSERT_EQ(render(pdf, view_args(480, 360)), 0);
  EXPECT_EQ(slurp(pdf).rfind("%PDF-", 0), 0u);
  const fs::path stem = scene().dir / "pdfpage";
  // At print resolution (6 x 96 dpi): at 96 dpi poppler's anti-aliasing loses a quarter of the ink
  // of stipples a pixel or two wide (measured, docs/BENCHMARKS.md); the ink per cell is the same
  // at any resolution.
  const std::string cmd =
      "pdftoppm -png -singlefile -r 576 '" + pdf.string() + "' '" + stem.string() + "'";
  ASSERT_EQ(test::run_command(cmd), 0) << cmd << " (pdftoppm: scripts/install-deps.sh)";
  const double d =
      max_relative_ink_difference(ink_grid(png), ink_grid(stem.string() + ".png"), kMinInk);
  std::printf("pdf vs png: max cell ink difference %.4f\n", d);
  EXPECT_LE(d, kInkBound);
}

TEST(PrintSvg, StaysUnderSixtyBytesAStipple) {
  // Acceptance: 100K visible stipples in <= 6 MB.
  const fs::path svg = scene().dir / "big.svg";
  ASSERT_EQ(render(svg, view_args(1600, 1200)), 0);
  const std::string text = slurp(svg);
  const size_t circles = count_of(text, "<circle ");
  ASSERT_GT(circles, 10000u);
  EXPECT_LE(double(text.size()) / double(circles), 60.0) << text.size() << " bytes";
}

TEST(PrintSvg, DrawsTheVisibleSharpEdgesAsAPath) {
  const fs::path dir = scene().dir / "cube";
  fs::create_directories(dir);
  test::write_obj(test::make_cube(4), dir / "cube.obj");
  JobOptions o;
  o.points = 8000;
  o.seed = 2;
  run_pipeline({dir / "cube.obj", dir / "build"}, o);
  const BuildDirContent c = load_build_dir(dir / "build");
  StippleRenderer r(c.points, &*c.mesh);
  ViewParams v;
  v.width = v.height = 256;
  v.azimuth_deg = 30;
  v.elevation_deg = 25;
  StippleParams p;
  p.sharp_edges = true;
  const StippleShapes s = r.shapes(v, p);
  // A cube seen from above a corner shows 9 of its 12 edges: the hidden 3 must be left out.
  double visible = 0, all = 0;
  for (const EdgeSegment& e : s.edges) visible += std::hypot(e.x1 - e.x0, e.y1 - e.y0);
  const Camera cam = r.camera(v);
  for (const auto& e : sharp_edges(*c.mesh, p.edge_angle_deg)) {
    const auto a = cam.project(c.mesh->positions[e[0]]), b = cam.project(c.mesh->positions[e[1]]);
    all += std::hypot(a[0] - b[0], a[1] - b[1]);
  }
  EXPECT_GT(visible, 0.6 * all) << visible << " of " << all << " px";
  EXPECT_LT(visible, 0.9 * all) << visible << " of " << all << " px";
  const fs::path svg = dir / "edges.svg", png = dir / "edges.png", raster = dir / "edges_svg.png";
  ASSERT_EQ(cli::run_render({(dir / "build").string(), "-o", svg.string(), "--width", "256",
                             "--azimuth", "30", "--elevation", "25", "--edges"}),
            0);
  ASSERT_EQ(cli::run_render({(dir / "build").string(), "-o", png.string(), "--width", "256",
                             "--azimuth", "30", "--elevation", "25", "--edges"}),
            0);
  EXPECT_EQ(count_of(slurp(svg), "<path "), 1u);
  rasterise_svg(svg, raster, 256, 256);
  EXPECT_LE(max_relative_ink_difference(ink_grid(png), ink_grid(raster), kMinInk), 0.1);
}

// Ink from colour (issue 11) in print: a plane textured red | blue, face-on. Each circle has
// its own fill, and the SVG and PDF, rasterised by rsvg-convert and pdftoppm, show red ink on the
// left, blue on the right, with the PNG's ink per cell.
TEST(PrintColour, InkFromColourGivesEachCircleItsSurfaceColour) {
  const fs::path dir = scene().dir / "colour";
  const fs::path obj = test::write_textured_plane(dir / "in", 16);
  test::write_bytes(dir / "in" / "half.png",
                    test::encode_png(64, 64, test::make_pixels(64, 64, [](int x, int) {
                                       return x < 32 ? 0xff0000u : 0x0000ffu;
                                     })));
  JobOptions o;
  o.points = 20000;
  o.seed = 7;
  run_pipeline({obj, dir / "build"}, o);
  auto draw = [&](const fs::path& out) {
    return cli::run_render({(dir / "build").string(), "-o", out.string(), "--width", "320",
                            "--height", "320", "--distance", "2", "--light", "0,0,1,0.9",
                            "--ink-from-colour"});
  };
  ASSERT_EQ(draw(dir / "v.png"), 0);
  ASSERT_EQ(draw(dir / "v.svg"), 0);
  ASSERT_EQ(draw(dir / "v.pdf"), 0);
  const std::string svg = slurp(dir / "v.svg");
  EXPECT_GT(count_of(svg, "<circle"), 1000u);
  EXPECT_EQ(count_of(svg, "<circle") + 2, count_of(svg, " fill=\"#"));  // + the paper, the group
  EXPECT_GT(count_of(svg, "fill=\"#ff0000\""), 100u);
  EXPECT_GT(count_of(svg, "fill=\"#0000ff\""), 100u);
  rasterise_svg(dir / "v.svg", dir / "v_svg.png", 320, 320);
  const std::string cmd = "pdftoppm -png -singlefile -r 576 '" + (dir / "v.pdf").string() + "' '" +
                          (dir / "v_pdf").string() + "'";
  ASSERT_EQ(test::run_command(cmd), 0) << cmd;
  for (const fs::path& raster : {dir / "v_svg.png", dir / "v_pdf.png"}) {
    const double d =
        max_relative_ink_difference(ink_grid(dir / "v.png"), ink_grid(raster), kMinInk);
    std::printf("%s vs png: max cell ink difference %.4f\n", raster.filename().c_str(), d);
    EXPECT_LE(d, kInkBound) << raster;
    // Red minus blue of the ink, per half (columns 2..5 of 16 and 10..13, the middle rows).
    const test::InkGrid r = test::ink_grid_channel(raster, 0, 16, 16);
    const test::InkGrid b = test::ink_grid_channel(raster, 2, 16, 16);
    double left = 0, right = 0;
    for (int row = 4; row < 12; ++row)
      for (int c = 2; c < 6; ++c) {
        left += b.ink[size_t(row * 16 + c)] - r.ink[size_t(row * 16 + c)];
        right += r.ink[size_t(row * 16 + c + 8)] - b.ink[size_t(row * 16 + c + 8)];
      }
    // Red ink takes blue and green from the paper, not red: its "blue ink" exceeds its red.
    EXPECT_GT(left / 32, 0.1) << raster;
    EXPECT_GT(right / 32, 0.1) << raster;
  }
}

TEST(PrintPoster, TiledRenderMatchesTheSingleFrame) {
  const BuildDirContent c = load_build_dir(scene().build);
  StippleRenderer r(c.points, &*c.mesh);
  ViewParams v;
  v.width = 400;
  v.height = 300;
  v.azimuth_deg = 25;
  v.elevation_deg = 35;
  const Image whole = r.render(v).image;
  Image tiled = whole;
  int strips = 0;
  r.render_strips(
      v, {},
      [&](const Image& strip, int y0) {
        ++strips;
        std::copy(strip.rgba.begin(), strip.rgba.end(), tiled.rgba.begin() + size_t(y0) * 400 * 4);
      },
      128);
  EXPECT_EQ(strips, 3);
  size_t differ = 0;
  for (size_t i = 0; i < whole.rgba.size(); ++i) differ += whole.rgba[i] != tiled.rgba[i];
  // Tiles rasterise the same stipples; only rounding at the seams may move a pixel's value.
  EXPECT_LT(double(differ) / double(whole.rgba.size()), 0.01) << differ << " bytes differ";
}

TEST(PrintPoster, LargerThanOneGlFrameMatchesASmallRenderScaledDown) {
  // 5x the small render with stipples 5x as large (the same print size at 5x the dpi); 4800 px is
  // wider than one GL frame here (max_tile_size() <= 4096), so it is drawn in tiles and streamed.
  const fs::path small = scene().dir / "small.png", poster = scene().dir / "poster.png";
  ASSERT_EQ(render(small, view_args(960, 640, "0.8mm", "96")), 0);
  ASSERT_EQ(render(poster, view_args(4800, 3200, "0.8mm", "480")), 0);
  const double d = max_relative_ink_difference(ink_grid(small), ink_grid(poster), kMinInk);
  std::printf("poster vs small: max cell ink difference %.4f\n", d);
  EXPECT_LE(d, kInkBound);
}

TEST(PrintCommand, RejectsBadFormatsAndSizes) {
  const fs::path out = scene().dir / "bad.gif";
  EXPECT_THROW(render(out, view_args(64, 64)), InvalidInput);
  EXPECT_THROW(render(scene().dir / "x.svg", view_args(64, 64, "3cm")), InvalidInput);
  EXPECT_THROW(render(scene().dir / "x.svg", view_args(20000, 64)), InvalidInput);
  EXPECT_THROW(render(scene().dir / "x.png", {"--format", "tiff"}), InvalidInput);
  EXPECT_FALSE(fs::exists(scene().dir / "x.svg"));
  EXPECT_EQ(render(scene().dir / "forced.out", {"--width", "64", "--format", "svg"}), 0);
  EXPECT_EQ(slurp(scene().dir / "forced.out").rfind("<?xml", 0), 0u);
}

}  // namespace
}  // namespace stipple::preview
