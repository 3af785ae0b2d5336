// Scene results drawn at a time of a clip: every point the GPU deformation pass puts out (read back
// by transform feedback) lies on its deformed face as the CPU reference (scene_eval of the input)
// has it, with the deformed face's normal and its radius scaled by the face's area stretch.
#include "scene/scene_render.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>

#include "errors/errors.h"
#include "gltf_test_scenes.h"
#include "scene/gltf_reader.h"
#include "scene/scene_build.h"
#include "scene_test_support.h"

namespace stipple {
namespace {

namespace fs = std::filesystem;

using test::bbox_diagonal;

fs::path temp_dir(const std::string& name) { return test::fresh_temp_dir("scene_render", name); }

// Acceptance 2 (C++ renderer): at 10 sampled times of the clip, every point within 1e-5 of the
// bounding-box diagonal of the CPU reference, its normal the deformed face's, its radius stretched.
void expect_points_on_deformed_faces(const test::GltfDoc& doc, const std::string& name) {
  const fs::path dir = temp_dir(name);
  test::write_bytes(dir / "in.glb", doc.to_glb());
  JobOptions o;
  o.points = 1500;
  const SceneBuildResult built = build_scene(dir / "in.glb", dir / "out", o);
  const Scene input = read_gltf(dir / "in.glb").scene;
  const SceneResult result = read_scene_result(dir / "out");
  SceneAnimator animator(result);
  const ScenePose rest = evaluate_scene(input);
  size_t checked = 0;
  double worst = 0;
  for (int step = 0; step < 10; ++step) {
    const PoseParams at{0, input.clips.duration[0] * step / 9.0};
    const ScenePose ref = evaluate_scene(input, at);
    const double tol = 1e-5 * bbox_diagonal(ref);
    const SceneFrame frame = animator.frame(at);
    const SceneFrame exported = reference_frame(result, at);
    for (size_t k = 0; k < input.objects.size(); ++k) {
      const PointHierarchy& h = result.objects[k];
      const auto& faces = built.index["objects"][k]["faces"]["triangle"];
      for (size_t i = 0; i < h.size(); ++i) {
        const size_t j = frame.point_begin[k] + i;
        const size_t t = input.objects.triangle_begin[k] + faces[size_t(h.face[i])].get<size_t>();
        const auto& c = input.triangles[t];
        const double u = h.uv[i][0], v = h.uv[i][1];
        double d2 = 0;
        for (size_t e = 0; e < 3; ++e) {
          const double p = (1 - u - v) * ref.positions[c[0]][e] + u * ref.positions[c[1]][e] +
                           v * ref.positions[c[2]][e];
          d2 += (frame.points.position[j][e] - p) * (frame.points.position[j][e] - p);
        }
        worst = std::max(worst, std::sqrt(d2) / tol);
        ASSERT_LE(std::sqrt(d2), tol)
            << name << " t=" << at.time << " object " << k << " point " << i;
        double cosn = 0;
        for (size_t e = 0; e < 3; ++e) cosn += frame.points.normal[j][e] * ref.face_normals[t][e];
        ASSERT_GT(std::abs(cosn), 0.999) << name << " normal of point " << i;
        // The rest normal's side is kept: outwards at rest stays outwards.
        double cos_rest = 0;
        for (size_t e = 0; e < 3; ++e) cos_rest += h.normal[i][e] * rest.face_normals[t][e];
        ASSERT_GT(cosn * cos_rest, 0.0) << name << " side of point " << i;
        ASSERT_NEAR(frame.points.radius[j], h.radius[i] * ref.area_stretch[t], 1e-4 * h.radius[i])
            << name << " radius of point " << i;
        // The exported points (the CPU reference frame) likewise.
        double e2 = 0;
        for (size_t e = 0; e < 3; ++e) {
          const double p = (1 - u - v) * ref.positions[c[0]][e] + u * ref.positions[c[1]][e] +
                           v * ref.positions[c[2]][e];
          e2 += (exported.points.position[j][e] - p) * (exported.points.position[j][e] - p);
        }
        ASSERT_LE(std::sqrt(e2), tol) << name << " exported point " << i;
        ++checked;
      }
    }
  }
  EXPECT_GT(checked, 10u * 1000u);
  std::printf("%s: %zu points checked, worst distance %.3g of the tolerance\n", name.c_str(),
              checked, worst);
  fs::remove_all(dir);
}

TEST(SceneRender, BendingCylinderPointsLieOnTheirDeformedFacesAtTenTimes) {
  expect_points_on_deformed_faces(test::make_bending_cylinder(), "cylinder");
}

TEST(SceneRender, HeartbeatPointsLieOnTheirDeformedFacesAtTenTimes) {
  expect_points_on_deformed_faces(test::make_heartbeat(), "heartbeat");
}

TEST(SceneRender, AFolderWithoutASceneIndexIsRefused) {
  const fs::path dir = temp_dir("none");
  EXPECT_FALSE(is_scene_result(dir));
  EXPECT_THROW(read_scene_result(dir), InvalidInput);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace stipple
