#include "mesh/subdivision.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <map>
#include <utility>
#include <vector>

#include "errors/errors.h"
#include "mesh/mesh_loader.h"
#include "mesh_generators.h"

namespace stipple {
namespace {

Vec3 to_vec(const std::array<float, 3>& p) { return {p[0], p[1], p[2]}; }

double tri_area(const Vec3& a, const Vec3& b, const Vec3& c) {
  return 0.5 * norm(cross(b - a, c - a));
}

double total_area(const SurfaceMesh& m) {
  double s = 0;
  for (const auto& t : m.triangles)
    s += tri_area(m.positions[t[0]], m.positions[t[1]], m.positions[t[2]]);
  return s;
}

// Undirected edge -> (uses a->b with a < b, uses b->a).
std::map<std::pair<uint32_t, uint32_t>, std::pair<int, int>> edge_uses(const SurfaceMesh& m) {
  std::map<std::pair<uint32_t, uint32_t>, std::pair<int, int>> uses;
  for (const auto& t : m.triangles)
    for (int k = 0; k < 3; ++k) {
      uint32_t a = t[k], b = t[(k + 1) % 3];
      auto& u = uses[std::minmax(a, b)];
      (a < b ? u.first : u.second)++;
    }
  return uses;
}

double min_angle_deg(const SurfaceMesh& m) {
  double best = 180;
  for (const auto& t : m.triangles)
    for (int k = 0; k < 3; ++k) {
      const Vec3& p = m.positions[t[k]];
      Vec3 u = normalized(m.positions[t[(k + 1) % 3]] - p);
      Vec3 v = normalized(m.positions[t[(k + 2) % 3]] - p);
      best = std::min(best, std::acos(std::clamp(dot(u, v), -1.0, 1.0)) * 180 / M_PI);
    }
  return best;
}

TEST(Subdivision, EveryFaceEndsBelowTheTargetArea) {
  TriangleMesh ico = test::make_icosahedron();
  const double face = test::surface_area(ico) / 20;
  SubdivisionParams p;
  p.max_face_area = face / 37;
  SubdivisionResult r = subdivide(ico, p);
  EXPECT_GT(r.rounds, 0);
  EXPECT_EQ(r.faces_in, 20);
  EXPECT_EQ(r.faces_out, int64_t(r.mesh.num_triangles()));
  EXPECT_GE(r.faces_out, 20 * 37);
  // Bisection halves areas, so no face should be far below the target either.
  EXPECT_LE(r.faces_out, 20 * 37 * 4);
  for (const auto& t : r.mesh.triangles)
    EXPECT_LE(tri_area(r.mesh.positions[t[0]], r.mesh.positions[t[1]], r.mesh.positions[t[2]]),
              p.max_face_area);
}

TEST(Subdivision, PreservesTotalArea) {
  TriangleMesh torus = test::make_torus(2.0, 0.5, 12, 8);
  SubdivisionParams p;
  p.max_face_area = test::surface_area(torus) / 5000;
  SubdivisionResult r = subdivide(torus, p);
  ASSERT_GT(r.faces_out, 5000);
  const double before = test::surface_area(torus);
  EXPECT_NEAR(total_area(r.mesh), before, 1e-9 * before);
}

TEST(Subdivision, EveryCornerMapsBackToItsPositionOnTheInputFace) {
  TriangleMesh ico = test::make_icosahedron();
  SubdivisionParams p;
  p.max_face_area = 0.001;
  SubdivisionResult r = subdivide(ico, p);
  ASSERT_EQ(r.mesh.input_face.size(), r.mesh.num_triangles());
  ASSERT_EQ(r.mesh.corner_uv.size(), r.mesh.num_triangles());
  for (size_t t = 0; t < r.mesh.num_triangles(); ++t) {
    const auto& f = ico.triangles[r.mesh.input_face[t]];
    const Vec3 A = to_vec(ico.positions[f[0]]), B = to_vec(ico.positions[f[1]]),
               C = to_vec(ico.positions[f[2]]);
    const Vec3 n = normalized(cross(B - A, C - A));
    for (int k = 0; k < 3; ++k) {
      const Vec3& x = r.mesh.positions[r.mesh.triangles[t][k]];
      const auto& uv = r.mesh.corner_uv[t][k];
      EXPECT_GE(uv[0], -1e-12);
      EXPECT_GE(uv[1], -1e-12);
      EXPECT_LE(uv[0] + uv[1], 1 + 1e-12);
      EXPECT_LT(norm(A + uv[0] * (B - A) + uv[1] * (C - A) - x), 1e-9);
      EXPECT_LT(std::fabs(dot(x - A, n)), 1e-9);  // on the input face's plane
    }
  }
}

TEST(Subdivision, ClosedInputStaysWatertightAndConsistentlyOriented) {
  TriangleMesh cube = test::make_cube(2);
  SubdivisionParams p;
  p.max_face_area = 0.003;
  SubdivisionResult r = subdivide(cube, p);
  ASSERT_GT(r.faces_out, 8000);
  // A T-junction or a hole would leave an edge used once; a flip would use a direction twice.
  for (const auto& [edge, uses] : edge_uses(r.mesh)) {
    EXPECT_EQ(uses.first, 1) << edge.first << "-" << edge.second;
    EXPECT_EQ(uses.second, 1) << edge.first << "-" << edge.second;
  }
  // Every triangle faces the same way as its input face.
  for (size_t t = 0; t < r.mesh.num_triangles(); ++t) {
    const auto& f = cube.triangles[r.mesh.input_face[t]];
    Vec3 n_in = cross(to_vec(cube.positions[f[1]]) - to_vec(cube.positions[f[0]]),
                      to_vec(cube.positions[f[2]]) - to_vec(cube.positions[f[0]]));
    const auto& w = r.mesh.triangles[t];
    Vec3 n_out = cross(r.mesh.positions[w[1]] - r.mesh.positions[w[0]],
                       r.mesh.positions[w[2]] - r.mesh.positions[w[0]]);
    EXPECT_GT(dot(n_in, n_out), 0);
  }
}

TEST(Subdivision, OpenGridKeepsItsBoundaryOnTheSquare) {
  TriangleMesh grid = test::make_grid(1.0, 3);
  SubdivisionParams p;
  p.max_face_area = 1e-4;
  SubdivisionResult r = subdivide(grid, p);
  int boundary = 0;
  for (const auto& [edge, uses] : edge_uses(r.mesh)) {
    ASSERT_LE(uses.first + uses.second, 2);
    if (uses.first + uses.second == 2) continue;
    ++boundary;
    const Vec3 m = (r.mesh.positions[edge.first] + r.mesh.positions[edge.second]) * 0.5;
    const bool on_side = m.x == 0 || m.x == 1 || m.y == 0 || m.y == 1;
    EXPECT_TRUE(on_side) << m.x << "," << m.y;
  }
  EXPECT_GE(boundary, 4 * 3);
}

TEST(Subdivision, SmallestAngleStaysAboveHalfTheInputs) {
  // Rivara: longest-edge bisection never goes below half the smallest input angle.
  TriangleMesh ico = test::make_icosahedron();
  SubdivisionParams p;
  p.max_face_area = 0.0005;
  SubdivisionResult r = subdivide(ico, p);
  EXPECT_GE(min_angle_deg(r.mesh), 30.0 - 1e-6);
}

TEST(Subdivision, LongThinTrianglesAreSplitAlongTheirLongEdge) {
  // Long thin triangles: a 10 x 0.1 strip. Bisecting the longest edge shortens it first: meeting
  // the area limit (1/40 of each input face) halves the 10-long edges several times.
  TriangleMesh strip;
  strip.positions = {{0, 0, 0}, {10, 0, 0}, {10, 0.1f, 0}, {0, 0.1f, 0}};
  strip.triangles = {{0, 1, 2}, {0, 2, 3}};
  SubdivisionParams p;
  p.max_face_area = 0.0125;
  SubdivisionResult r = subdivide(strip, p);
  double longest = 0;
  for (const auto& t : r.mesh.triangles)
    for (int k = 0; k < 3; ++k)
      longest =
          std::max(longest, distance(r.mesh.positions[t[k]], r.mesh.positions[t[(k + 1) % 3]]));
  EXPECT_LE(longest, 2.0);
  for (const auto& t : r.mesh.triangles) {
    const Vec3 &a = r.mesh.positions[t[0]], &b = r.mesh.positions[t[1]],
               &c = r.mesh.positions[t[2]];
    EXPECT_LE(0.5 * norm(cross(b - a, c - a)), p.max_face_area * (1 + 1e-9));
  }
  EXPECT_NEAR(total_area(r.mesh), 1.0, 1e-6);
}

TEST(Subdivision, MeshFinerThanTheTargetIsUntouched) {
  TriangleMesh sphere = test::make_icosphere(3);
  SubdivisionParams p;
  p.max_face_area = 1.0;
  SubdivisionResult r = subdivide(sphere, p);
  SurfaceMesh same = make_surface_mesh(sphere);
  EXPECT_EQ(r.rounds, 0);
  EXPECT_EQ(r.faces_out, r.faces_in);
  EXPECT_EQ(r.mesh.triangles, same.triangles);
  EXPECT_EQ(r.mesh.input_face, same.input_face);
  EXPECT_EQ(r.mesh.corner_uv, same.corner_uv);
  ASSERT_EQ(r.mesh.positions.size(), same.positions.size());
  for (size_t i = 0; i < same.positions.size(); ++i) {
    EXPECT_EQ(r.mesh.positions[i].x, same.positions[i].x);
    EXPECT_EQ(r.mesh.positions[i].y, same.positions[i].y);
    EXPECT_EQ(r.mesh.positions[i].z, same.positions[i].z);
  }
}

TEST(Subdivision, ZeroLimitsMeanNoSubdivision) {
  TriangleMesh ico = test::make_icosahedron();
  SubdivisionResult r = subdivide(ico);
  EXPECT_EQ(r.rounds, 0);
  EXPECT_EQ(r.faces_out, 20);
}

TEST(Subdivision, FacesFarFromLargeOnesAreKeptWhole) {
  // A 4 x 4 grid of small triangles (area 1/32) with one large triangle attached on its right side.
  TriangleMesh grid = test::make_grid(1.0, 4);
  grid.positions.push_back({3, 0.125f, 0});
  grid.triangles.push_back({9, 4, 25});  // shares the grid edge (1,0)-(1,0.25), same orientation
  SubdivisionParams p;
  p.max_face_area = 1.5 / 32;
  SubdivisionResult r = subdivide(grid, p);
  EXPECT_GT(r.faces_out, r.faces_in);
  // The closure stays local: every grid triangle in the left half comes back whole, once.
  const std::array<std::array<double, 2>, 3> whole = {{{0.0, 0.0}, {1.0, 0.0}, {0.0, 1.0}}};
  std::vector<int> copies(grid.triangles.size(), 0);
  for (size_t t = 0; t < r.mesh.num_triangles(); ++t)
    if (r.mesh.corner_uv[t] == whole) ++copies[r.mesh.input_face[t]];
  int left_half = 0;
  for (size_t f = 0; f < grid.triangles.size(); ++f) {
    bool left = true;
    for (uint32_t v : grid.triangles[f]) left = left && grid.positions[v][0] <= 0.5f;
    if (!left) continue;
    ++left_half;
    EXPECT_EQ(copies[f], 1) << "face " << f;
  }
  EXPECT_EQ(left_half, 16);
  EXPECT_EQ(copies.back(), 0);  // the large triangle was split
}

TEST(Subdivision, IsDeterministic) {
  TriangleMesh torus = test::make_torus(1.0, 0.3, 10, 6);
  SubdivisionParams p;
  p.max_face_area = 0.002;
  SubdivisionResult a = subdivide(torus, p);
  SubdivisionResult b = subdivide(torus, p);
  EXPECT_EQ(a.rounds, b.rounds);
  EXPECT_EQ(a.mesh.triangles, b.mesh.triangles);
  EXPECT_EQ(a.mesh.input_face, b.mesh.input_face);
  EXPECT_EQ(a.mesh.corner_uv, b.mesh.corner_uv);
  ASSERT_EQ(a.mesh.positions.size(), b.mesh.positions.size());
  EXPECT_EQ(0, std::memcmp(a.mesh.positions.data(), b.mesh.positions.data(),
                           a.mesh.positions.size() * sizeof(Vec3)));
}

// FNV-1a over every output array, so one number pins the bytes and the order of the result.
uint64_t fingerprint(const SubdivisionResult& r) {
  uint64_t h = 1469598103934665603ull;
  auto mix = [&](const void* data, size_t bytes) {
    const auto* c = static_cast<const unsigned char*>(data);
    for (size_t i = 0; i < bytes; ++i) h = (h ^ c[i]) * 1099511628211ull;
  };
  mix(r.mesh.positions.data(), r.mesh.positions.size() * sizeof(Vec3));
  mix(r.mesh.triangles.data(), r.mesh.triangles.size() * sizeof(r.mesh.triangles[0]));
  mix(r.mesh.input_face.data(), r.mesh.input_face.size() * sizeof(uint32_t));
  mix(r.mesh.corner_uv.data(), r.mesh.corner_uv.size() * sizeof(r.mesh.corner_uv[0]));
  return h;
}

// A torus with an open cut (a boundary) and a few long thin faces: several rounds of closure.
TriangleMesh uneven_torus() {
  TriangleMesh m = test::make_torus(1.0, 0.3, 23, 9);
  m.triangles.resize(m.triangles.size() - 4);
  for (auto& p : m.positions) p[0] *= 1.7f;
  return m;
}

TEST(Subdivision, OutputIsTheSameForAnyThreadCount) {
  const TriangleMesh m = uneven_torus();
  SubdivisionParams p;
  p.max_face_area = 1.5e-4;
  p.threads = 1;
  const SubdivisionResult one = subdivide(m, p);
  ASSERT_GT(one.faces_out, 100000);  // several chunks of the parallel loops
  EXPECT_GE(one.rounds, 8);
  for (int threads : {2, 3, 8}) {
    p.threads = threads;
    EXPECT_EQ(fingerprint(subdivide(m, p)), fingerprint(one)) << threads << " threads";
  }
}

TEST(Subdivision, OutputBytesAreTheSerialAlgorithms) {
  // The value of the serial implementation (main at 194a85a, before the parallel rounds): the
  // parallel rounds place every vertex, face and edge where the serial order put it.
  const TriangleMesh m = uneven_torus();
  SubdivisionParams p;
  p.max_face_area = 1.5e-4;
  p.threads = 2;
  const SubdivisionResult r = subdivide(m, p);
  EXPECT_EQ(r.faces_out, 180924);
  EXPECT_EQ(r.rounds, 9);
  EXPECT_EQ(fingerprint(r), 15562053173886486723ull);
}

TEST(Subdivision, RefusesRunawayFaceCount) {
  TriangleMesh ico = test::make_icosahedron();
  SubdivisionParams p;
  p.max_face_area = 1e-12;
  try {
    subdivide(ico, p);
    FAIL() << "expected InvalidInput";
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("needs more than 50000000 faces"), std::string::npos)
        << e.what();
  }
}

TEST(Subdivision, RejectsBadLimitsAndIndices) {
  TriangleMesh ico = test::make_icosahedron();
  SubdivisionParams p;
  p.max_face_area = -1;
  EXPECT_THROW(subdivide(ico, p), InvalidInput);
  p.max_face_area = std::nan("");
  EXPECT_THROW(subdivide(ico, p), InvalidInput);
  ico.triangles[3][1] = 99;
  EXPECT_THROW(subdivide(ico), InvalidInput);
}

TEST(Subdivision, RejectsEdgeWithMoreThanTwoTriangles) {
  TriangleMesh fin;
  fin.positions = {{0, 0, 0}, {1, 0, 0}, {0.5f, 1, 0}, {0.5f, -1, 0}, {0.5f, 0, 1}};
  fin.triangles = {{0, 1, 2}, {1, 0, 3}, {0, 1, 4}};
  SubdivisionParams p;
  p.max_face_area = 0.01;
  EXPECT_THROW(subdivide(fin, p), InvalidInput);
}

TEST(Subdivision, LoadedSharedMeshesRefineWithoutMovingTheSurface) {
  // The loader's output (repaired, manifold edges) is what the pipeline subdivides.
  const std::filesystem::path dir(STIPPLE_SHARED_MESHES);
  if (!std::filesystem::exists(dir / "suzanne.obj")) GTEST_SKIP() << "no " << dir;
  for (const char* name : {"suzanne.obj", "beetle.obj", "cow.obj", "woody.obj"}) {
    SCOPED_TRACE(name);
    LoadResult in = load_mesh(dir / name);
    SubdivisionParams p;
    p.max_face_area = in.stats.surface_area / 20000;
    SubdivisionResult r = subdivide(in.mesh, p);
    EXPECT_GE(r.faces_out, 20000);
    EXPECT_NEAR(total_area(r.mesh), in.stats.surface_area, 1e-6 * in.stats.surface_area);
    for (const auto& [edge, uses] : edge_uses(r.mesh)) EXPECT_LE(uses.first + uses.second, 2);
  }
}

}  // namespace
}  // namespace stipple
