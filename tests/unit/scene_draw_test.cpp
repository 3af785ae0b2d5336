// Scene frames as pictures: layer styles in the heartbeat (acceptance 5), the elastic tone of an
// inflating sphere (acceptance 4) and frame coherence at 30 fps (acceptance 3).
#include "scene/scene_draw.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <map>

#include "errors/errors.h"
#include "gltf_test_scenes.h"
#include "mesh/texture_image.h"
#include "scene/scene_build.h"

namespace stipple {
namespace {

namespace fs = std::filesystem;
using S = ObjectStyle;
using preview::Image;

struct Built {
  fs::path dir;
  SceneResult result;
};

Built build(const test::GltfDoc& doc, const std::string& name, int64_t points,
            const std::map<std::string, ObjectOptions>& objects = {}) {
  const fs::path dir =
      fs::path(testing::TempDir()) / ("scene_draw_" + std::to_string(getpid()) + "_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  test::write_bytes(dir / "in.glb", doc.to_glb());
  JobOptions o;
  o.points = points;
  o.objects = objects;
  build_scene(dir / "in.glb", dir / "out", o);
  return {dir, read_scene_result(dir / "out")};
}

preview::ViewParams view(int size) {
  preview::ViewParams v;
  v.width = v.height = size;
  return v;
}

double luminance(const Image& im, size_t px) {
  return (im.rgba[4 * px] + im.rgba[4 * px + 1] + im.rgba[4 * px + 2]) / 3.0;
}

// Pixels within [r0, r1) pixels of the picture's centre.
std::vector<size_t> annulus(int size, double r0, double r1) {
  std::vector<size_t> out;
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x) {
      const double r = std::hypot(x + 0.5 - size / 2.0, y + 0.5 - size / 2.0);
      if (r >= r0 && r < r1) out.push_back(size_t(y) * size + x);
    }
  return out;
}

double fraction(const std::vector<size_t>& px, const std::function<bool(size_t)>& f) {
  return double(std::count_if(px.begin(), px.end(), f)) / double(px.size());
}

double ink(const Image& im, const std::vector<size_t>& px) {
  double s = 0;
  for (size_t p : px) s += 1.0 - luminance(im, p) / 255.0;
  return s / double(px.size());
}

// Acceptance 5. The heartbeat from +z: shell (radius 1) around the heart (radius 0.5); at 256 px
// the heart's outline is about 28 px from the centre, the shell's about 56 px.
TEST(SceneDraw, HeartbeatLayersShowHideAndShadeTheHeart) {
  const Built b = build(test::make_heartbeat(), "heart", 20000);
  SceneAnimator animator(b.result);
  const SceneFrame f = animator.frame({0, 0.0});
  const Box box = clip_box(b.result.scene, 0);
  const int size = 256;
  const SceneDrawParams defaults;
  auto draw = [&](S shell, S heart) {
    SceneDrawParams p = defaults;
    p.styles = {shell, heart};
    return draw_scene_frame(f, box, view(size), p);
  };
  const auto centre = annulus(size, 0, 20), ring = annulus(size, 36, 46);
  auto differ = [](const Image& a, const Image& b2) {
    return [&a, &b2](size_t p) { return std::abs(luminance(a, p) - luminance(b2, p)) > 8; };
  };
  // Shell transparent, heart stippled: the heart's stipples inside the shell's outline change the
  // centre; the ring (shell only) stays as it is without the heart.
  const Image t_s = draw(S::Transparent, S::Stippled), t_h = draw(S::Transparent, S::Hidden);
  EXPECT_GT(fraction(centre, differ(t_s, t_h)), 0.05);
  EXPECT_LT(fraction(ring, differ(t_s, t_h)), 0.005);
  EXPECT_GT(ink(t_s, centre), 0.02);
  // Shell stippled hides the heart: the picture is the one without it.
  const Image s_s = draw(S::Stippled, S::Stippled), s_h = draw(S::Stippled, S::Hidden);
  const auto all = annulus(size, 0, size);
  EXPECT_LT(fraction(all, differ(s_s, s_h)), 0.002);
  const Image t_g = draw(S::Transparent, S::Shaded);
  // Heart shaded: grey polygons fill the centre (no paper left there), the ring is unchanged.
  auto grey = [&](size_t p) { return luminance(t_g, p) < 240; };
  EXPECT_GT(fraction(centre, grey), 0.95);
  EXPECT_LT(fraction(ring, differ(t_g, t_h)), 0.005);
  // Shell stipples behind the opaque heart are hidden: over the heart only the shell's front
  // stipples darken the grey, about half the ink the shell puts there with the heart hidden.
  const Image h_g = draw(S::Hidden, S::Shaded);
  auto stipple_over = [](const Image& im, const Image& base) {
    return [&im, &base](size_t p) { return luminance(im, p) < 0.6 * luminance(base, p); };
  };
  Image paper = h_g;
  std::fill(paper.rgba.begin(), paper.rgba.end(), uint8_t(255));
  const double front_only = fraction(centre, stipple_over(t_g, h_g));
  const double front_and_back = fraction(centre, stipple_over(t_h, paper));
  EXPECT_GT(front_only, 0.0);
  EXPECT_LT(front_only, 0.75 * front_and_back) << front_only << " vs " << front_and_back;
  std::printf(
      "layers: centre changed %.3f, ring changed %.4f, hidden-by-shell changed %.4f, grey "
      "%.2f, shell stipples over the heart %.3f vs %.3f without it\n",
      fraction(centre, differ(t_s, t_h)), fraction(ring, differ(t_s, t_h)),
      fraction(all, differ(s_s, s_h)), fraction(centre, grey), front_only, front_and_back);
  fs::remove_all(b.dir);
}

// Issue 10: the build's per-object styles are the frame's defaults, which --style overrides; the
// worker's previews draw them (a hidden shell shows the heart the default stippled shell hides).
TEST(SceneDraw, BuildStylesAreTheDefaultsOfEveryFrameAndStyleOverridesThem) {
  const Built b = build(test::make_heartbeat(), "defaults", 3000, {{"shell", {-1, "hidden"}}});
  const std::vector<std::string>& names = b.result.scene.objects.name;
  EXPECT_EQ(b.result.styles, (std::vector<std::string>{"hidden", ""}));
  EXPECT_EQ(parse_object_styles("", names, b.result.styles),
            (std::vector<S>{S::Hidden, S::Stippled}));
  EXPECT_EQ(parse_object_styles("shell=transparent", names, b.result.styles),
            (std::vector<S>{S::Transparent, S::Stippled}));
  EXPECT_EQ(parse_object_styles("heart=shaded", names, b.result.styles),
            (std::vector<S>{S::Hidden, S::Shaded}));
  write_scene_previews(b.dir / "out");
  const Built plain = build(test::make_heartbeat(), "plain", 3000);
  EXPECT_EQ(plain.result.styles, (std::vector<std::string>{"", ""}));
  write_scene_previews(plain.dir / "out");
  auto ring_ink = [](const fs::path& png) {  // the shell alone: stipples, or paper when hidden
    const TextureImage im = read_texture(png, png.string());
    EXPECT_EQ(im.width, 256u);
    double s = 0;
    const auto ring = annulus(256, 36, 46);
    for (size_t p : ring)
      s += 1.0 - (im.rgb[3 * p] + im.rgb[3 * p + 1] + im.rgb[3 * p + 2]) / 765.0;
    return s / double(ring.size());
  };
  const double hidden = ring_ink(b.dir / "out" / "thumbnail.png");
  const double stippled = ring_ink(plain.dir / "out" / "thumbnail.png");
  EXPECT_GT(stippled, 0.01);
  EXPECT_LT(hidden, 0.2 * stippled) << hidden << " vs " << stippled;
  fs::remove_all(b.dir);
  fs::remove_all(plain.dir);
}

// Acceptance 4. Inflated to 1.5x its radius, the sphere's lit centre keeps its ink within 15%: the
// stipples ride the stretching surface and their radii grow with it, and the tone adds stipples.
TEST(SceneDraw, InflatedSphereKeepsTheInkOfItsLitCentre) {
  const Built b = build(test::make_inflating_sphere(), "inflate", 20000);
  SceneAnimator animator(b.result);
  const Box box = clip_box(b.result.scene, 0);
  const int size = 384;
  // The sphere's projected radius in pixels at scale s: from the camera of the box.
  const double half =
      0.5 * std::hypot(box[1][0] - box[0][0], box[1][1] - box[0][1], box[1][2] - box[0][2]);
  const double px_per_world = size / 2.0 / (3.0 * half * std::tan(20.0 * M_PI / 180.0));
  double inks[2];
  const SceneDrawParams defaults;
  for (int i = 0; i < 2; ++i) {
    const double scale = i == 0 ? 1.0 : 1.5;
    const Image im = draw_scene_frame(animator.frame({0, double(i)}), box, view(size), defaults);
    // The lit centre: a disc a third of the projected radius around the point facing the light
    // (view direction (-0.5, 0.6, 0.62), about 50 degrees from the viewer).
    const double r = scale * px_per_world;
    const double lx = -0.5 / 1.0, ly = 0.6 / 1.0;
    std::vector<size_t> disc;
    for (int y = 0; y < size; ++y)
      for (int x = 0; x < size; ++x)
        if (std::hypot(x + 0.5 - (size / 2.0 + 0.5 * lx * r),
                       y + 0.5 - (size / 2.0 - 0.5 * ly * r)) < r / 3)
          disc.push_back(size_t(y) * size + x);
    inks[i] = ink(im, disc);
  }
  std::printf("elastic tone: lit-centre ink %.4f at rest, %.4f inflated (%.1f%%)\n", inks[0],
              inks[1], 100 * (inks[1] / inks[0] - 1));
  EXPECT_GT(inks[0], 0.005);
  EXPECT_NEAR(inks[1] / inks[0], 1.0, 0.15);
  fs::remove_all(b.dir);
}

// Acceptance 3. The heartbeat at 30 fps, 256 px: no stipple moves more than 2 px between frames
// (the stipples ride the surface, which moves up to ~1.3 px a frame here), and the ink of the
// picture changes smoothly (largest frame-to-frame step <= 3x the median).
TEST(SceneDraw, HeartbeatFramesAreCoherentAtThirtyFps) {
  const Built b = build(test::make_heartbeat(), "coherent", 20000);
  SceneAnimator animator(b.result);
  const Box box = clip_box(b.result.scene, 0);
  const int size = 256;
  // The camera of every pass: the box's sphere (its corners are the farthest points).
  preview::BoundingSphere sphere;
  for (size_t e = 0; e < 3; ++e) sphere.centre[e] = 0.5f * (box[0][e] + box[1][e]);
  sphere.radius =
      0.5f * std::hypot(box[1][0] - box[0][0], box[1][1] - box[0][1], box[1][2] - box[0][2]);
  const preview::Camera cam = preview::make_camera(view(size), sphere);
  const SceneDrawParams defaults;
  std::vector<std::array<double, 3>> before;
  std::vector<double> inks;
  double worst_jump = 0;
  const auto all = annulus(size, 0, size);
  for (int i = 0; i <= 30; ++i) {
    const SceneFrame f = animator.frame({0, i / 30.0});
    std::vector<std::array<double, 3>> now;
    for (const auto& p : f.points.position) now.push_back(cam.project(p));
    for (size_t j = 0; j < before.size(); ++j)
      worst_jump =
          std::max(worst_jump, std::hypot(now[j][0] - before[j][0], now[j][1] - before[j][1]));
    before = now;
    inks.push_back(ink(draw_scene_frame(f, box, view(size), defaults), all));
  }
  std::vector<double> steps;
  for (size_t i = 1; i < inks.size(); ++i) steps.push_back(std::abs(inks[i] - inks[i - 1]));
  std::vector<double> sorted = steps;
  std::sort(sorted.begin(), sorted.end());
  const double median = sorted[sorted.size() / 2], largest = sorted.back();
  std::printf("coherence: largest stipple jump %.3f px, ink step largest %.5f, median %.5f\n",
              worst_jump, largest, median);
  EXPECT_LE(worst_jump, 2.0);
  EXPECT_GT(median, 0.0);
  EXPECT_LE(largest, 3 * median);
  fs::remove_all(b.dir);
}

TEST(SceneDraw, StylesNameTheKnownObjects) {
  const std::vector<std::string> names = {"shell", "heart"};
  EXPECT_EQ(parse_object_styles("heart=shaded", names),
            (std::vector<ObjectStyle>{S::Stippled, S::Shaded}));
  try {
    parse_object_styles("lung=shaded", names);
    FAIL() << "no error";
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("shell, heart"), std::string::npos) << e.what();
  }
  EXPECT_THROW(parse_object_styles("heart=glossy", names), InvalidInput);
}

}  // namespace
}  // namespace stipple
