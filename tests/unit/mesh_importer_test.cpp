// Triangulation of the loader's polygons (worker/mesh/mesh_importer.*) and the corner counts
// checked before any reader trusts them, through load_mesh as users call it.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <string>
#include <utility>
#include <vector>

#include "mesh/mesh_importer.h"
#include "mesh/mesh_loader.h"
#include "mesh_test_util.h"

namespace stipple {
namespace {

using test::append_floats;
using test::append_value;
using test::contains;
using test::invalid_message;
using MeshImporterTest = test::MeshFileTest;

constexpr double kPi = 3.14159265358979323846;

// Nine significant digits: a float's coordinates, exactly.
std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

// One convex polygon of n corners on the unit circle (counter-clockwise seen from +z) as OFF.
std::string circle_off(int n) {
  std::string s = "OFF\n" + std::to_string(n) + " 1 0\n";
  for (int i = 0; i < n; ++i) {
    const double a = 2 * kPi * i / n;
    s += num(std::cos(a)) + " " + num(std::sin(a)) + " 0\n";
  }
  s += std::to_string(n);
  // append, not `" " + std::to_string(i)`: GCC 12 warns falsely (-Wrestrict) on the latter.
  for (int i = 0; i < n; ++i) s.append(" ").append(std::to_string(i));
  return s + "\n";
}

// The most triangles any one corner belongs to: OpenMesh's add_face walks every edge of its
// corners, so this bounds the work per triangle.
size_t max_triangles_per_corner(const TriangleMesh& m) {
  std::vector<size_t> uses(m.positions.size(), 0);
  for (const auto& t : m.triangles)
    for (uint32_t v : t) ++uses[v];
  return *std::max_element(uses.begin(), uses.end());
}

// Every triangle faces +z (the polygon's orientation is kept).
bool all_face_up(const TriangleMesh& m) {
  for (const auto& t : m.triangles) {
    const auto& a = m.positions[t[0]];
    const auto& b = m.positions[t[1]];
    const auto& c = m.positions[t[2]];
    const double z = (double(b[0]) - a[0]) * (double(c[1]) - a[1]) -
                     (double(b[1]) - a[1]) * (double(c[0]) - a[0]);
    if (!(z > 0)) return false;
  }
  return true;
}

TEST_F(MeshImporterTest, SplitsA200000CornerPolygonIntoAStripOfBoundedValence) {
  const int n = 200000;
  LoadResult r = load_mesh(write("big.off", circle_off(n)));
  EXPECT_EQ(r.stats.faces_read, 1);
  EXPECT_EQ(r.stats.polygons_triangulated, 1);
  // Where the strip's two ends meet, its triangles join three neighbours of the circle, which
  // float coordinates cannot tell from a line (a fan has the same at its two ends): dropped.
  EXPECT_EQ(r.stats.triangles + r.stats.degenerate_dropped, n - 2);
  EXPECT_LT(r.stats.degenerate_dropped, n / 1000);
  // A fan would give corner 0 all n - 2 triangles, and cost n^2 / 2 edge steps to build.
  EXPECT_LE(max_triangles_per_corner(r.mesh), 4u);
  EXPECT_TRUE(all_face_up(r.mesh));
  // The triangles tile the polygon: its area, n/2 sin(2 pi / n).
  EXPECT_NEAR(r.stats.surface_area, 0.5 * n * std::sin(2 * kPi / n), 1e-4);
}

TEST_F(MeshImporterTest, KeepsTheFanFromTheFirstCornerUpTo32Corners) {
  LoadResult r = load_mesh(write("fan.off", circle_off(32)));
  ASSERT_EQ(r.stats.triangles, 30);
  for (size_t k = 0; k < r.mesh.triangles.size(); ++k) {
    const auto& t = r.mesh.triangles[k];
    EXPECT_EQ(t, (std::array<uint32_t, 3>{0, uint32_t(k + 1), uint32_t(k + 2)}));
  }
  LoadResult strip = load_mesh(write("strip.off", circle_off(33)));
  EXPECT_EQ(strip.stats.triangles, 31);
  EXPECT_LE(max_triangles_per_corner(strip.mesh), 4u);
  EXPECT_TRUE(all_face_up(strip.mesh));
  EXPECT_NEAR(strip.stats.surface_area, 0.5 * 33 * std::sin(2 * kPi / 33), 1e-5);
}

TEST_F(MeshImporterTest, LargeObjPolygonIsAStripToo) {
  const int n = 5000;
  std::string obj;
  for (int i = 0; i < n; ++i) {
    const double a = 2 * kPi * i / n;
    obj += "v " + num(std::cos(a)) + " " + num(std::sin(a)) + " 0\n";
  }
  obj += "f";
  for (int i = 1; i <= n; ++i) obj.append(" ").append(std::to_string(i));
  LoadResult r = load_mesh(write("big.obj", obj + "\n"));
  EXPECT_EQ(r.stats.triangles, n - 2);
  EXPECT_LE(max_triangles_per_corner(r.mesh), 4u);
  EXPECT_TRUE(all_face_up(r.mesh));
}

// A disk of n triangles around one centre vertex, written face by face (OBJ); shuffled with a
// fixed seed, the faces arrive in no order around the centre.
std::string fan_obj(int n, bool shuffled) {
  std::string obj = "v 0 0 0\n";
  for (int i = 0; i < n; ++i) {
    const double a = 2 * kPi * i / n;
    obj += "v " + num(std::cos(a)) + " " + num(std::sin(a)) + " 0\n";
  }
  std::vector<int> order(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) order[size_t(i)] = i;
  uint64_t state = 12345;
  for (size_t i = order.size(); shuffled && i > 1; --i) {
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    std::swap(order[i - 1], order[size_t((state >> 33) % i)]);
  }
  for (int i : order)
    obj.append("f 1 ")
        .append(std::to_string(2 + i))
        .append(" ")
        .append(std::to_string(2 + (i + 1) % n))
        .append("\n");
  return obj;
}

// It used to cost n^2 / 2 edge steps in OpenMesh's add_face (minutes at this size).
TEST_F(MeshImporterTest, SplitsAOneVertexFanOf200000TrianglesIntoWedges) {
  const int n = 200000;
  LoadResult r = load_mesh(write("fan.obj", fan_obj(n, false)));
  EXPECT_EQ(r.stats.triangles, n);
  EXPECT_EQ(r.stats.faces_repaired, 0);
  EXPECT_EQ(r.stats.vertices_split, (n + 1023) / 1024 - 1);
  EXPECT_LE(max_triangles_per_corner(r.mesh), size_t(kMaxTrianglesPerVertex));
  EXPECT_TRUE(all_face_up(r.mesh));
  EXPECT_NEAR(r.stats.surface_area, 0.5 * n * std::sin(2 * kPi / n), 1e-4);
  // Every copy of the centre sits at the centre.
  size_t at_centre = 0;
  for (const auto& p : r.mesh.positions) at_centre += p[0] == 0 && p[1] == 0 && p[2] == 0;
  EXPECT_EQ(at_centre, size_t(r.stats.vertices_split + 1));

  LoadResult s = load_mesh(write("shuffled.obj", fan_obj(50000, true)));
  EXPECT_EQ(s.stats.triangles, 50000);
  EXPECT_LE(max_triangles_per_corner(s.mesh), size_t(kMaxTrianglesPerVertex));
  EXPECT_TRUE(all_face_up(s.mesh));
}

TEST_F(MeshImporterTest, KeepsAVertexOf1024TrianglesWhole) {
  const int n = int(kMaxTrianglesPerVertex);
  LoadResult r = load_mesh(write("fan.obj", fan_obj(n, false)));
  EXPECT_EQ(r.stats.vertices_split, 0);
  ASSERT_EQ(r.mesh.triangles.size(), size_t(n));
  for (size_t k = 0; k < r.mesh.triangles.size(); ++k)
    EXPECT_EQ(r.mesh.triangles[k],
              (std::array<uint32_t, 3>{0, uint32_t(1 + k), uint32_t(1 + (k + 1) % n)}));
}

// A face declaring two billion corners but giving three: refused from the bytes left, before a
// reader pushes two billion indices (it used to run 104 s and take 8.4 GB, then succeed).
TEST_F(MeshImporterTest, RefusesAFaceDeclaringMoreCornersThanTheFileHolds) {
  const std::string verts = "0 0 0\n1 0 0\n0 1 0\n";
  std::string m = invalid_message(write("a.off", "OFF\n3 1 0\n" + verts + "2000000000 0 1 2\n"));
  EXPECT_TRUE(contains(m, "2000000000 corners")) << m;

  std::string off = "OFF BINARY\n";
  for (uint32_t v : {3u, 1u, 0u}) append_value(off, v);
  append_floats(off, {0, 0, 0, 1, 0, 0, 0, 1, 0});
  for (uint32_t v : {2000000000u, 0u, 1u, 2u}) append_value(off, v);
  m = invalid_message(write("b.off", off));
  EXPECT_TRUE(contains(m, "2000000000 corners")) << m;

  const std::string header =
      "element vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
      "element face 1\nproperty list uint int vertex_indices\nend_header\n";
  m = invalid_message(
      write("a.ply", "ply\nformat ascii 1.0\n" + header + verts + "2000000000 0 1 2\n"));
  EXPECT_TRUE(contains(m, "list of 2000000000 items")) << m;
  std::string ply = "ply\nformat binary_little_endian 1.0\n" + header;
  append_floats(ply, {0, 0, 0, 1, 0, 0, 0, 1, 0});
  for (uint32_t v : {2000000000u, 0u, 1u, 2u}) append_value(ply, v);
  m = invalid_message(write("b.ply", ply));
  EXPECT_TRUE(contains(m, "list of 2000000000 items")) << m;
}

TEST_F(MeshImporterTest, LoadsBinaryOffLikeItsAsciiTwin) {
  const std::string ascii = "OFF\n4 2 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n3 0 1 2\n4 0 1 2 3\n";
  std::string binary = "OFF BINARY\n";
  for (uint32_t v : {4u, 2u, 0u}) append_value(binary, v);
  append_floats(binary, {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0});
  for (uint32_t v : {3u, 0u, 1u, 2u, 4u, 0u, 1u, 2u, 3u}) append_value(binary, v);
  LoadResult a = load_mesh(write("a.off", ascii));
  LoadResult b = load_mesh(write("b.off", binary));
  EXPECT_EQ(a.mesh.triangles, b.mesh.triangles);
  EXPECT_EQ(a.mesh.positions, b.mesh.positions);
  EXPECT_EQ(b.stats.triangles, 3);
}

}  // namespace
}  // namespace stipple
