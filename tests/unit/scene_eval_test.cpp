// The CPU reference of scene evaluation: skinning, morph targets and the three interpolations,
// checked against positions worked out by hand from the test scenes' definitions.
#include "scene/scene_eval.h"

#include <gtest/gtest.h>

#include <cmath>

#include "errors/errors.h"
#include "gltf_test_scenes.h"
#include "scene/gltf_reader.h"

namespace stipple {
namespace {

using P3 = std::array<double, 3>;

Scene read(const test::GltfDoc& doc) {
  const auto bytes = doc.to_glb();
  return read_gltf_from_bytes(bytes, "test.glb").scene;
}

P3 ring_centre(const ScenePose& pose, int ring) {
  P3 c = {0, 0, 0};
  for (int j = 0; j < test::kCylinderSegments; ++j)
    for (size_t e = 0; e < 3; ++e)
      c[e] += pose.positions[size_t(ring * test::kCylinderSegments + j)][e] / test::kCylinderSegments;
  return c;
}

void expect_near(const P3& a, const P3& b, double tol, const std::string& what) {
  for (size_t e = 0; e < 3; ++e) EXPECT_NEAR(a[e], b[e], tol) << what << " component " << e;
}

TEST(SceneEval, BentCylinderTipEndsWhereTheNinetyDegreeBendPutsIt) {
  const Scene s = read(test::make_bending_cylinder());
  const int clip = find_clip(s, "bend");
  const int top = test::kCylinderRings - 1;
  const ScenePose rest = evaluate_scene(s);
  expect_near(ring_centre(rest, top), {0, 2, 0}, 1e-6, "rest tip");
  const ScenePose end = evaluate_scene(s, {clip, 1.0});
  expect_near(ring_centre(end, top), {-1, 1, 0}, 1e-5, "tip at the end");
  // The top ring lies in the plane x = -1 with its radius kept: (x, 2, z) -> (-1, 1 + x, z).
  for (int j = 0; j < test::kCylinderSegments; ++j) {
    const auto& r = s.positions[size_t(top * test::kCylinderSegments + j)];
    expect_near(end.positions[size_t(top * test::kCylinderSegments + j)], {-1, 1 + r[0], r[2]}, 1e-5,
                "top ring vertex");
  }
  const double h = std::sqrt(0.5);
  expect_near(ring_centre(evaluate_scene(s, {clip, 0.5}), top), {-h, 1 + h, 0}, 1e-5, "tip at 45 degrees");
  expect_near(ring_centre(end, 0), {0, 0, 0}, 1e-6, "base stays");
  // Rigid parts keep their areas; the top ring's faces keep their normals' length.
  for (size_t t = 0; t < 2 * test::kCylinderSegments; ++t) EXPECT_NEAR(end.area_stretch[t], 1.0, 1e-6);
  EXPECT_NEAR(end.area_stretch.back(), 1.0, 1e-5);
}

P3 mover_at(const Scene& s, const char* clip, double t) {
  return evaluate_scene(s, {find_clip(s, clip), t}).positions[0];
}

TEST(SceneEval, StepSamplesTheKeyAtOrBeforeTheTime) {
  const Scene s = read(test::make_keyed_triangle());
  expect_near(mover_at(s, "step", -1.0), {0, 0, 0}, 1e-12, "before the first key");
  expect_near(mover_at(s, "step", 0.5), {0, 0, 0}, 1e-12, "between keys 0 and 1");
  expect_near(mover_at(s, "step", 1.0), {1, 0, 0}, 1e-12, "at key 1");
  expect_near(mover_at(s, "step", 2.99), {1, 0, 0}, 1e-12, "just before key 2");
  expect_near(mover_at(s, "step", 3.0), {1, 2, 0}, 1e-12, "at key 2");
  expect_near(mover_at(s, "step", 9.0), {1, 2, 0}, 1e-12, "after the last key");
}

TEST(SceneEval, LinearInterpolatesBetweenKeysAndHitsThemExactly) {
  const Scene s = read(test::make_keyed_triangle());
  expect_near(mover_at(s, "linear", 0.0), {0, 0, 0}, 1e-12, "key 0");
  expect_near(mover_at(s, "linear", 0.25), {0.25, 0, 0}, 1e-12, "a quarter to key 1");
  expect_near(mover_at(s, "linear", 1.0), {1, 0, 0}, 1e-12, "key 1");
  expect_near(mover_at(s, "linear", 2.0), {1, 1, 0}, 1e-12, "half way to key 2");
  expect_near(mover_at(s, "linear", 3.0), {1, 2, 0}, 1e-12, "key 2");
}

TEST(SceneEval, CubicSplineFollowsTheHermiteOfGltfAppendixC) {
  const Scene s = read(test::make_keyed_triangle());
  expect_near(mover_at(s, "cubic", 0.0), {0, 0, 0}, 1e-12, "key 0");
  expect_near(mover_at(s, "cubic", 1.0), {1, 0, 0}, 1e-12, "key 1");
  expect_near(mover_at(s, "cubic", 3.0), {1, 2, 0}, 1e-12, "key 2");
  // u = 1/2, dt = 1: p0/8*4 + m0/8 + p1/2 - m1/8 with m0 = (2,0,0), m1 = (1,1,0).
  expect_near(mover_at(s, "cubic", 0.5), {0.625, -0.125, 0}, 1e-6, "mid 0-1");
  // u = 1/2, dt = 2: m0 = 2 * (0,1,0), m1 = 0.
  expect_near(mover_at(s, "cubic", 2.0), {1, 1.25, 0}, 1e-6, "mid 1-2");
}

TEST(SceneEval, HeartbeatStretchFollowsTheMorphWeights) {
  const Scene s = read(test::make_heartbeat());
  const ScenePose p = evaluate_scene(s, {find_clip(s, "beat"), 0.3});
  // At 0.3 s the heart's weight is 1 (scale 1.4) and the shell's 0.6 (scale 1 + 0.15 * 0.6).
  const size_t shell_tri = s.objects.triangle_begin[0], heart_tri = s.objects.triangle_begin[1];
  for (size_t t = 0; t < s.objects.triangle_count[1]; ++t)
    EXPECT_NEAR(p.area_stretch[heart_tri + t], 1.4, 1e-5);
  for (size_t t = 0; t < s.objects.triangle_count[0]; ++t)
    EXPECT_NEAR(p.area_stretch[shell_tri + t], 1.09, 1e-5);
  // Normals are unit and point outwards (the spheres are centred on the origin).
  for (size_t t = 0; t < s.triangles.size(); ++t) {
    const auto& n = p.face_normals[t];
    EXPECT_NEAR(n[0] * n[0] + n[1] * n[1] + n[2] * n[2], 1.0, 1e-9);
    const auto& a = p.positions[s.triangles[t][0]];
    EXPECT_GT(n[0] * a[0] + n[1] * a[1] + n[2] * a[2], 0.0);
  }
  const ScenePose end = evaluate_scene(s, {find_clip(s, "beat"), 1.0});
  EXPECT_NEAR(end.area_stretch[heart_tri], 1.0, 1e-6);
}

TEST(SceneEval, RestPosePlacesStaticObjectsByTheirWorldTransform) {
  const Scene s = read(test::make_static_three());
  const ScenePose rest = evaluate_scene(s);
  // The ball: unit icosphere scaled 2 under "group" at x = 3.
  const size_t vb = s.objects.vertex_begin[2];
  for (size_t v = 0; v < s.objects.vertex_count[2]; ++v) {
    const auto& q = rest.positions[vb + v];
    EXPECT_NEAR(std::hypot(q[0] - 3, q[1], q[2]), 2.0, 1e-5);
  }
  // The first box at x = -3.
  EXPECT_NEAR(rest.positions[0][0], s.positions[0][0] - 3.0, 1e-6);
  for (double a : rest.area_stretch) EXPECT_DOUBLE_EQ(a, 1.0);
}

TEST(SceneEval, UnknownClipNamesTheKnownOnes) {
  const Scene s = read(test::make_keyed_triangle());
  try {
    find_clip(s, "walk");
    FAIL();
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("known: linear, step, cubic"), std::string::npos) << e.what();
  }
  EXPECT_THROW(evaluate_scene(s, {7, 0.0}), InvalidInput);
}

}  // namespace
}  // namespace stipple
