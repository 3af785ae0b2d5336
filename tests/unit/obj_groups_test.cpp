// OBJ `o` / `g` groups become static objects, with the triangles load_mesh() makes of the file.
#include "scene/obj_groups.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <fstream>
#include <sstream>

#include "errors/errors.h"
#include "mesh_generators.h"
#include "scene/scene_eval.h"

namespace stipple {
namespace {

std::filesystem::path temp_file(const std::string& name) {
  return std::filesystem::path(testing::TempDir()) /
         ("obj_groups_" + std::to_string(getpid()) + "_" + name);
}

// Appends `m` moved by `dx` under `header` (e.g. "g ring"); vertex numbers continue from `base`.
void append(std::ostringstream& obj, const std::string& header, const TriangleMesh& m, float dx,
            size_t& base) {
  obj << header << "\n";
  for (const auto& p : m.positions) obj << "v " << p[0] + dx << " " << p[1] << " " << p[2] << "\n";
  for (const auto& t : m.triangles)
    obj << "f " << base + t[0] + 1 << " " << base + t[1] + 1 << " " << base + t[2] + 1 << "\n";
  base += m.positions.size();
}

TEST(ObjGroups, ThreeGroupsBecomeThreeStaticObjects) {
  std::ostringstream obj;
  size_t base = 0;
  const TriangleMesh cube = test::make_cube(2), ball = test::make_icosphere(1),
                     ring = test::make_torus(1.0, 0.3, 12, 6);
  append(obj, "o cube", cube, -4, base);
  append(obj, "g ball", ball, 0, base);
  append(obj, "g  ring ", ring, 4, base);
  // Back in group "cube": a quad of four new vertices in relative indices (two fan triangles)
  // and a face with a repeated corner (dropped).
  obj << "g cube\nv -9 0 0\nv -8 0 0\nv -8 1 0\nv -9 1 0\nf -4 -3 -2 -1\nf -1 -1 -2\n";
  const auto path = temp_file("three.obj");
  std::ofstream(path) << obj.str();
  const SceneReadResult r = read_obj_groups(path);
  const Scene& s = r.scene;
  ASSERT_EQ(s.objects.size(), 3u);
  EXPECT_EQ(s.objects.name, (std::vector<std::string>{"cube", "ball", "ring"}));
  EXPECT_EQ(s.objects.triangle_count[0], cube.triangles.size() + 2);
  EXPECT_EQ(s.objects.triangle_count[1], ball.triangles.size());
  EXPECT_EQ(s.objects.triangle_count[2], ring.triangles.size());
  // The quad: OBJ face number (0-based over all f lines) and its fan triangles 0 and 1.
  const size_t quad_face = cube.triangles.size() + ball.triangles.size() + ring.triangles.size();
  const size_t last = s.objects.triangle_count[0] - 1;
  EXPECT_EQ(s.source_primitive[last], quad_face);
  EXPECT_EQ(s.source_triangle[last], 1u);
  EXPECT_EQ(s.source_triangle[last - 1], 0u);
  // Each object has its own vertices: the cube's and the quad's.
  EXPECT_EQ(s.objects.vertex_count[0], cube.positions.size() + 4);
  // Static, at the file's positions.
  const ScenePose rest = evaluate_scene(s);
  const uint32_t b0 = s.objects.vertex_begin[1];
  for (uint32_t v = 0; v < s.objects.vertex_count[1]; ++v)
    EXPECT_NEAR(rest.positions[b0 + v][0], s.positions[b0 + v][0], 1e-6);
  for (double a : s.rest_area) EXPECT_GT(a, 0.0);
  std::filesystem::remove(path);
}

TEST(ObjGroups, SharedAndRepairedFacesKeepTheirGroup) {
  // Two groups share the edge (2, 3) of a square; group "c" repeats a triangle of "a" in reverse,
  // which load_mesh repairs on copies of the corners.
  const auto path = temp_file("shared.obj");
  std::ofstream(path) << "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 2 0 0\n"
                         "g a\nf 1 2 3\ng b\nf 1 3 4\ng c\nf 2 5 3\nf 3 2 1\n";
  const Scene s = read_obj_groups(path).scene;
  ASSERT_EQ(s.objects.size(), 3u);
  EXPECT_EQ(s.objects.triangle_count, (std::vector<uint32_t>{1, 1, 2}));
  EXPECT_EQ(s.objects.vertex_count, (std::vector<uint32_t>{3, 3, 6}));
  EXPECT_EQ(s.source_primitive, (std::vector<uint32_t>{0, 1, 2, 3}));
  std::filesystem::remove(path);
}

TEST(ObjGroups, FileWithoutGroupsIsOneDefaultObject) {
  const auto path = temp_file("plain.obj");
  test::write_obj(test::make_icosphere(1), path);
  const Scene s = read_obj_groups(path).scene;
  ASSERT_EQ(s.objects.size(), 1u);
  EXPECT_EQ(s.objects.name[0], "default");
  EXPECT_EQ(s.objects.triangle_count[0], 80u);
  std::filesystem::remove(path);
}

TEST(ObjGroups, LoaderErrorsPassThrough) {
  const auto path = temp_file("bad.obj");
  std::ofstream(path) << "g a\nv 0 0 0\nv 1 0 nan\nv 0 1 0\nf 1 2 3\n";
  EXPECT_THROW(read_obj_groups(path), InvalidInput);
  EXPECT_THROW(read_obj_groups(temp_file("missing.obj")), InvalidInput);
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace stipple
