// Issue 13, acceptance item 1 on the C++ side: the tone holds under zoom in `stipple render`
// because finer levels are built on demand (hierarchy/refinement.h, preview/view_refinement.h).
// A generated unit sphere under the default light; the ink of the same surface patch (normals
// within 15 degrees of the view axis) at camera distances 6 to 1.1 bounding radii.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "cli/commands.h"
#include "errors/errors.h"
#include "ink_grid.h"
#include "mesh_generators.h"

namespace stipple {
namespace {

constexpr int kSize = 256;

struct ZoomScene {
  std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("stipple_deep_zoom_" + std::to_string(getpid()));
  std::string build = (dir / "build").string();
  ZoomScene() {
    std::filesystem::create_directories(dir);
    test::write_obj(test::make_icosphere(4), dir / "sphere.obj");
    cli::run_build({(dir / "sphere.obj").string(), "-o", build, "--points", "20000", "--seed", "1",
                    "--no-tiles"});
  }
  ~ZoomScene() {
    std::error_code ec;
    std::filesystem::remove_all(dir, ec);
  }
};
ZoomScene& scene() {
  static ZoomScene s;
  return s;
}

// Mean ink of the pixels whose ray from the camera at (0, 0, distance) (looking down -z, 40 degree
// field of view, square picture) meets the unit sphere with a normal within 15 degrees of +z.
double patch_ink(const std::filesystem::path& png, double distance, int* pixels) {
  const test::InkGrid g = test::ink_grid(png, kSize, kSize);
  const double t = std::tan(20.0 * M_PI / 180.0), cos_max = std::cos(15.0 * M_PI / 180.0);
  double ink = 0;
  *pixels = 0;
  for (int y = 0; y < kSize; ++y)
    for (int x = 0; x < kSize; ++x) {
      const double dx = (2.0 * (x + 0.5) / kSize - 1.0) * t,
                   dy = (1.0 - 2.0 * (y + 0.5) / kSize) * t;
      const double n = std::sqrt(dx * dx + dy * dy + 1.0);
      const double uz = -1.0 / n;
      const double b = distance * uz;  // o = (0, 0, d): |o + s u|^2 = 1
      const double disc = b * b - (distance * distance - 1.0);
      if (disc < 0) continue;
      const double s = -b - std::sqrt(disc);
      const double hz = distance + s * uz;  // the hit's z = its normal's z
      if (hz < cos_max) continue;
      ink += g.ink[size_t(y) * kSize + size_t(x)];
      ++*pixels;
    }
  return *pixels ? ink / *pixels : 0.0;
}

double render_ink(double distance, bool refine, int* pixels) {
  const auto out =
      scene().dir / ("zoom_" + std::to_string(distance) + (refine ? "" : "_flat") + ".png");
  cli::Args args{
      scene().build,           "-o", out.string(), "--width", std::to_string(kSize), "--distance",
      std::to_string(distance)};
  if (!refine) args.insert(args.end(), {"--refine-points", "0"});
  EXPECT_EQ(cli::run_render(args), 0);
  return patch_ink(out, distance, pixels);
}

TEST(DeepZoom, ToneAtTheCentreHoldsFromDistanceSixToOnePointOne) {
  const std::vector<double> distances{6, 3, 2, 1.5, 1.25, 1.1};
  std::vector<double> ink;
  for (double d : distances) {
    int pixels = 0;
    ink.push_back(render_ink(d, true, &pixels));
    ASSERT_GT(pixels, 800) << "distance " << d;
    std::printf("distance %.2f: ink %.3f over %d pixels\n", d, ink.back(), pixels);
  }
  for (size_t i = 1; i < ink.size(); ++i)
    EXPECT_LT(std::abs(ink[i] - ink[0]) / ink[0], 0.15)
        << "distance " << distances[i] << ": " << ink[i] << " vs " << ink[0] << " at 6";
}

TEST(DeepZoom, WithoutRefinementTheToneFallsAndAFarViewIsUnchanged) {
  int pixels = 0;
  const double far = render_ink(6, true, &pixels);
  std::printf("without refinement (--refine-points 0):");
  std::vector<double> flat;
  for (double d : {6.0, 3.0, 2.0, 1.5, 1.25, 1.1}) {
    flat.push_back(render_ink(d, false, &pixels));
    std::printf(" %.3f", flat.back());
  }
  std::printf(" at 6 3 2 1.5 1.25 1.1\n");
  EXPECT_EQ(flat[0], far);            // distance 6 needs no finer level: the same picture
  EXPECT_LT(flat[4], 0.5 * flat[0]);  // what the refinement fixes
}

TEST(DeepZoom, ABadRefinePointsIsRefused) {
  const std::string out = (scene().dir / "bad.png").string();
  for (const char* bad : {"-1", "x", "100000000"})
    EXPECT_THROW(cli::run_render({scene().build, "-o", out, "--refine-points", bad}), InvalidInput)
        << bad;
}

}  // namespace
}  // namespace stipple
