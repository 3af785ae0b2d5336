// Colour drives the tone (issue 11, acceptance 1 to 3) through the shared shaders on llvmpipe: a
// plane textured half black, half white, lit evenly and seen face-on; a checkerboard-textured
// sphere; a vertex-coloured PLY; the ratio kept when the camera halves its distance. All built by
// the real pipeline from files generated in code. Ink = 1 - mean(RGB) / 255 over a region.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include "colour_assets.h"
#include "format/hierarchy_draco.h"
#include "pipeline/pipeline.h"
#include "preview/stipple_renderer.h"
#include "preview_ink.h"

namespace stipple::test {
namespace {

namespace fs = std::filesystem;
using preview::Camera;
using preview::Image;
using preview::StippleParams;
using preview::StippleRenderer;
using preview::Tone;
using preview::ViewParams;

struct Built {
  DecodedHierarchy h;
  TriangleMesh mesh;
};

Built build(const fs::path& mesh, const fs::path& out, int points) {
  JobOptions o;
  o.points = points;
  o.seed = 11;
  run_pipeline({mesh, out}, o);
  return {read_hierarchy_drc(out / "hierarchy.drc"), read_mesh_drc(out / "mesh.drc")};
}

fs::path temp_dir(const char* name) {
  const fs::path d = fs::temp_directory_path() /
                     ("stipple_tone_" + std::string(name) + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

// One light along the view direction: every face-on point gets Lambert `intensity`.
StippleParams even_light(float intensity) {
  StippleParams p;
  p.lights = {preview::Light{{0, 0, 1}, intensity}};
  return p;
}

class TexturedPlane : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = temp_dir("plane");
    built_ = new Built(build(write_textured_plane(dir_ / "in", 16), dir_ / "out", 40000));
    renderer_ = new StippleRenderer(built_->h.points, &built_->mesh);
  }
  static void TearDownTestSuite() {
    delete renderer_;
    delete built_;
    fs::remove_all(dir_);
  }
  static ViewParams view(double distance) {
    ViewParams v;
    v.width = v.height = 512;
    v.distance = distance;
    return v;
  }
  static inline fs::path dir_;
  static inline Built* built_ = nullptr;
  static inline StippleRenderer* renderer_ = nullptr;
};

TEST_F(TexturedPlane, BlackPaintGetsAtLeastFourTimesTheInkOfWhitePaint) {
  const ViewParams v = view(2.0);
  const Image img = renderer_->render(v, even_light(0.9f)).image;
  const Camera cam = renderer_->camera(v);
  const double black = region_ink(img, cam, 0.1, 0.4, 0.1, 0.9);
  const double white = region_ink(img, cam, 0.6, 0.9, 0.1, 0.9);
  std::printf("ink over black paint %.4f, over white paint %.4f (ratio %.1f)\n", black, white,
              black / white);
  EXPECT_GE(black, 4.0 * white);
  EXPECT_NEAR(black, 0.6, 0.1);  // the saturation cap
  EXPECT_GT(white, 0.02);        // lit to 0.9: white paint still gets its 10 % of ink
}

TEST_F(TexturedPlane, TheInkStepLiesWithinTwoSpacingsOfThePaintBorder) {
  const ViewParams v = view(2.0);
  const StippleParams style = even_light(0.9f);
  const Image img = renderer_->render(v, style).image;
  const Camera cam = renderer_->camera(v);
  const double black = region_ink(img, cam, 0.1, 0.4, 0.2, 0.8);
  const double white = region_ink(img, cam, 0.6, 0.9, 0.2, 0.8);
  const double mid = (black + white) / 2;
  // Stipple spacing over the black paint: hexagonal spacing of the stipples drawn there.
  const auto x_of = [&](double wx) { return cam.project({float(wx), 0.5f, 0}); };
  const double px_per_world = x_of(1)[0] - x_of(0)[0];
  int64_t drawn_black = 0;
  for (const auto& st : renderer_->shapes(v, style).stipples) {
    const double wx = (st.x - x_of(0)[0]) / px_per_world;
    drawn_black += wx > 0.0 && wx < 0.5 ? 1 : 0;
  }
  const double spacing = std::sqrt(0.5 / (0.8660254 * double(drawn_black)));
  // The ink profile in windows of two spacings: the step is where it crosses the midpoint between
  // the two levels, coming from the black side.
  const double window = std::max(2 * spacing, 4 / px_per_world);
  double step = -1;
  for (double x = 0.3; x < 0.7; x += 0.5 / px_per_world) {
    if (region_ink(img, cam, x - window / 2, x + window / 2, 0.2, 0.8) < mid) {
      step = x;
      break;
    }
  }
  std::printf("ink step at x = %.4f, border at 0.5, spacing %.4f (%.1f px)\n", step, spacing,
              spacing * px_per_world);
  EXPECT_LT(std::abs(step - 0.5), 2 * spacing);
}

TEST_F(TexturedPlane, ZoomingInKeepsTheBlackWhiteRatioWithinFifteenPercent) {
  auto ratio = [&](double distance) {
    const ViewParams v = view(distance);
    const Image img = renderer_->render(v, even_light(0.9f)).image;
    const Camera cam = renderer_->camera(v);
    return region_ink(img, cam, 0.25, 0.4, 0.3, 0.7) / region_ink(img, cam, 0.6, 0.75, 0.3, 0.7);
  };
  const double far = ratio(3.0), near = ratio(1.5);
  std::printf("black/white ink ratio far %.2f, near %.2f\n", far, near);
  EXPECT_LT(std::abs(near / far - 1), 0.15);
}

TEST_F(TexturedPlane, ToneLightingIgnoresThePaint) {
  const ViewParams v = view(2.0);
  StippleParams p = even_light(0.5f);
  p.tone = Tone::Lighting;
  const Image img = renderer_->render(v, p).image;
  const Camera cam = renderer_->camera(v);
  const double black = region_ink(img, cam, 0.1, 0.4, 0.1, 0.9);
  const double white = region_ink(img, cam, 0.6, 0.9, 0.1, 0.9);
  EXPECT_NEAR(black / white, 1.0, 0.15);
  p.tone = Tone::Colour;  // colour alone: the light no longer matters, white paint gets none
  const Image c = renderer_->render(v, p).image;
  EXPECT_LT(region_ink(c, cam, 0.6, 0.9, 0.1, 0.9), 0.01);
  EXPECT_GT(region_ink(c, cam, 0.1, 0.4, 0.1, 0.9), 0.45);
}

TEST_F(TexturedPlane, InkFromColourDrawsStipplesInTheirSurfaceColour) {
  const ViewParams v = view(2.0);
  StippleParams p = even_light(0.9f);
  p.ink_from_colour = true;
  p.stipple_color = {1, 0, 0};  // not used: the colour comes from the texture (black here)
  const Image img = renderer_->render(v, p).image;
  int red = 0;
  for (size_t i = 0; i < img.rgba.size(); i += 4) red += img.rgba[i] > img.rgba[i + 1] + 40 ? 1 : 0;
  EXPECT_EQ(red, 0);
}

// Ink over squares the texture paints black against white ones, face-on from +z.
TEST(ColourTone, CheckerboardSphereShowsItsSquares) {
  const fs::path d = temp_dir("checker");
  const Built b = build(write_checker_sphere(d / "in", 4, 4), d / "out", 60000);
  StippleRenderer r(b.h.points, &b.mesh);
  ViewParams v;
  v.width = v.height = 512;
  StippleParams p = even_light(1.0f);
  p.max_size_px = 6;  // enough ink per point for the saturation cap on this many points
  const Image img = r.render(v, p).image;
  const Camera cam = r.camera(v);
  double ink[2] = {0, 0};
  int n[2] = {0, 0};
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) {
      // Pixel -> sphere point (x, y) seen face-on (orthographic is enough away from the rim).
      const auto c = cam.project({0, 0, 0});
      const auto e = cam.project({1, 0, 0});
      const double sx = (x + 0.5 - c[0]) / (e[0] - c[0]), sy = -(y + 0.5 - c[1]) / (e[0] - c[0]);
      if (sx * sx + sy * sy > 0.3) continue;  // lit to 0.84 and more
      // Stay off the square borders (an eighth of a square).
      const double fx = (sx + 1) * 2, fy = (sy + 1) * 2;
      if (std::abs(fx - std::round(fx)) < 0.125 || std::abs(fy - std::round(fy)) < 0.125) continue;
      const int k = checker_black(sx, sy, 4) ? 0 : 1;
      ink[k] += ink_at(img, x, y);
      ++n[k];
    }
  if (!std::getenv("STIPPLE_KEEP")) fs::remove_all(d);
  ASSERT_GT(n[0], 2000);
  ASSERT_GT(n[1], 2000);
  std::printf("checker sphere: black squares %.4f, white squares %.4f\n", ink[0] / n[0],
              ink[1] / n[1]);
  EXPECT_GE(ink[0] / n[0], 4.0 * ink[1] / n[1] + 1e-3);
}

TEST(ColourTone, VertexColouredPlyDarkensItsBlackHalf) {
  const fs::path d = temp_dir("ply");
  const Built b = build(write_coloured_ply(d / "in", 4), d / "out", 40000);
  StippleRenderer r(b.h.points, &b.mesh);
  ViewParams v;
  v.width = v.height = 512;
  StippleParams p = even_light(1.0f);
  p.max_size_px = 6;
  const Image img = r.render(v, p).image;
  const Camera cam = r.camera(v);
  const auto c = cam.project({0, 0, 0});
  const auto e = cam.project({1, 0, 0});
  const double px = e[0] - c[0];
  double left = 0, right = 0;
  int nl = 0, nr = 0;
  for (int y = int(c[1] - 0.35 * px); y < int(c[1] + 0.35 * px); ++y) {
    for (int x = int(c[0] - 0.45 * px); x < int(c[0] - 0.15 * px); ++x, ++nl)
      left += ink_at(img, x, y);
    for (int x = int(c[0] + 0.15 * px); x < int(c[0] + 0.45 * px); ++x, ++nr)
      right += ink_at(img, x, y);
  }
  fs::remove_all(d);
  std::printf("coloured PLY: black half %.4f, white half %.4f\n", left / nl, right / nr);
  EXPECT_GE(left / nl, 4.0 * right / nr + 1e-3);
}

}  // namespace
}  // namespace stipple::test
