// Parts lying on one another (issue 14): which faces the visible union leaves out.
#include "hierarchy/visibility.h"

#include <gtest/gtest.h>

#include "mesh/surface_mesh.h"
#include "mesh_generators.h"

namespace stipple {
namespace {

TriangleMesh scaled(TriangleMesh m, float s, std::array<float, 3> at) {
  for (auto& p : m.positions)
    for (int k = 0; k < 3; ++k) p[size_t(k)] = at[size_t(k)] + s * p[size_t(k)];
  return m;
}

TEST(Visibility, OnePartOrSeparatePartsHideNothing) {
  const VisibilityResult one = find_hidden_faces(test::make_icosphere(3));
  EXPECT_EQ(one.parts, 1);
  EXPECT_EQ(one.hidden_faces, 0);
  EXPECT_TRUE(one.hidden.empty());
  TriangleMesh two = test::make_icosphere(3);
  test::append(two, scaled(test::make_icosphere(3), 1.0f, {3, 0, 0}));
  const VisibilityResult apart = find_hidden_faces(two);
  EXPECT_EQ(apart.parts, 2);
  EXPECT_EQ(apart.closed_parts, 2);
  EXPECT_EQ(apart.hidden_faces, 0);
  EXPECT_DOUBLE_EQ(apart.visible_area, apart.area);
}

TEST(Visibility, TouchingBoxesHideTheFacesAgainstEachOther) {
  // Box [-1,1]^3 (8 x 8 quads a side) and [1,2]x[-0.5,0.5]^2 (4 x 4): the 4 x 4 quads of the big
  // box's +x side under the small box and the small box's whole -x side, 32 triangles each.
  const TriangleMesh m = test::make_touching_boxes();
  const VisibilityResult v = find_hidden_faces(m);
  EXPECT_EQ(v.parts, 2);
  EXPECT_EQ(v.hidden_faces, 64);
  EXPECT_NEAR(v.visible_area, 24.0 + 4 * 1.0 + 1.0 - 1.0, 1e-4);
  ASSERT_EQ(v.hidden.size(), m.triangles.size());
  for (size_t t = 0; t < m.triangles.size(); ++t) {
    if (!v.hidden[t]) continue;
    for (uint32_t c : m.triangles[t]) EXPECT_NEAR(m.positions[c][0], 1.0f, 1e-6f);  // on x = 1
  }
}

TEST(Visibility, SunkSpheresHideTheirInsideHalvesAndTheBodyUnderThem) {
  const TriangleMesh m = test::make_body_with_sunk_spheres();
  const VisibilityResult v = find_hidden_faces(m);
  EXPECT_EQ(v.parts, 21);
  EXPECT_EQ(v.closed_parts, 21);
  // Hidden: about half of each small sphere and a cap of the body under each: the visible area is
  // the body minus 20 caps plus 20 outer halves (cap area 2 pi r h, h ~ r^2/2 for radius 0.15).
  EXPECT_GT(v.hidden_faces, 20 * 320 / 3);
  EXPECT_LT(v.visible_area, 0.85 * v.area);
  EXPECT_GT(v.visible_area, 0.70 * v.area);
}

TEST(Visibility, APartInsideAnotherIsHiddenWholly) {
  TriangleMesh m = test::make_icosphere(3);
  test::append(m, scaled(test::make_icosphere(2), 0.5f, {0, 0, 0}));
  const VisibilityResult v = find_hidden_faces(m);
  EXPECT_EQ(v.hidden_faces, 320);  // all of the inner sphere, nothing of the outer one
  for (size_t t = 0; t < 1280; ++t) EXPECT_FALSE(v.hidden[t]);
  // The working mesh keeps only visible triangles, with their input faces.
  const SurfaceMesh w = visible_part(make_surface_mesh(m), v.hidden);
  EXPECT_EQ(w.triangles.size(), 1280u);
  for (uint32_t f : w.input_face) EXPECT_LT(f, 1280u);
  EXPECT_EQ(visible_part(m, v.hidden).triangles.size(), 1280u);
}

TEST(Visibility, OpenPartsHideNothing) {
  // An open hemisphere reaching into a closed sphere may be hidden, but never hides.
  TriangleMesh m = scaled(test::make_open_hemisphere(8, 16), 0.5f, {0, 0, 0});
  const size_t open_faces = m.triangles.size();
  test::append(m, scaled(test::make_icosphere(2), 0.4f, {0, 0, 0.45f}));
  const VisibilityResult v = find_hidden_faces(m);
  EXPECT_EQ(v.closed_parts, 1);
  EXPECT_GT(v.hidden_faces, 0);  // hemisphere faces inside the sphere
  ASSERT_EQ(v.hidden.size(), m.triangles.size());
  for (size_t t = open_faces; t < m.triangles.size(); ++t) {
    EXPECT_FALSE(v.hidden[t]) << t;
  }
}

}  // namespace
}  // namespace stipple
