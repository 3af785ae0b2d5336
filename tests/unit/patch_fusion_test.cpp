#include "hierarchy/patch_fusion.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "errors/errors.h"
#include "mesh/subdivision.h"
#include "mesh/surface_mesh.h"
#include "mesh_generators.h"

namespace stipple {
namespace {

struct Case {
  const char* name;
  TriangleMesh mesh;
};

std::vector<Case> cases() {
  return {{"sphere", test::make_icosphere(5)},
          {"torus", test::make_torus(1.0, 0.3, 96, 48)},
          {"grid", test::make_grid(1.0, 64)},
          {"cube", test::make_cube(24)}};
}

TEST(PatchFusion, EveryPatchHasAParentExceptTheTop) {
  for (const auto& c : cases()) {
    const PatchHierarchy h = build_patch_hierarchy(make_surface_mesh(c.mesh));
    ASSERT_GE(h.levels.size(), 2u) << c.name;
    for (size_t l = 0; l + 1 < h.levels.size(); ++l) {
      ASSERT_EQ(h.levels[l].parent.size(), h.levels[l].size()) << c.name << " level " << l;
      for (uint32_t p : h.levels[l].parent) ASSERT_LT(p, h.levels[l + 1].size()) << c.name;
    }
    EXPECT_TRUE(h.levels.back().parent.empty()) << c.name;
  }
}

TEST(PatchFusion, ChildrenPartitionTheLevelBelow) {
  for (const auto& c : cases()) {
    const PatchHierarchy h = build_patch_hierarchy(make_surface_mesh(c.mesh));
    EXPECT_TRUE(h.levels[0].child.empty());
    for (size_t l = 1; l < h.levels.size(); ++l) {
      const PatchLevel& L = h.levels[l];
      const PatchLevel& below = h.levels[l - 1];
      ASSERT_EQ(L.child_offset.size(), L.size() + 1);
      std::vector<int> seen(below.size(), 0);
      for (uint32_t p = 0; p < L.size(); ++p) {
        ASSERT_LT(L.child_offset[p], L.child_offset[p + 1]) << "patch without children";
        for (uint32_t e = L.child_offset[p]; e < L.child_offset[p + 1]; ++e) {
          ++seen[L.child[e]];
          EXPECT_EQ(below.parent[L.child[e]], p);
        }
      }
      for (int s : seen) ASSERT_EQ(s, 1) << c.name << " level " << l;
    }
  }
}

TEST(PatchFusion, AreasSumToTheSurfaceAreaAtEveryLevel) {
  for (const auto& c : cases()) {
    const double area = test::surface_area(c.mesh);
    const PatchHierarchy h = build_patch_hierarchy(make_surface_mesh(c.mesh));
    for (const PatchLevel& L : h.levels) {
      double s = 0;
      for (double a : L.area) s += a;
      EXPECT_NEAR(s, area, 1e-6 * area) << c.name;
    }
  }
}

TEST(PatchFusion, AdjacencyIsSymmetricWithoutSelfLoops) {
  for (const auto& c : cases()) {
    const PatchHierarchy h = build_patch_hierarchy(make_surface_mesh(c.mesh));
    for (const PatchLevel& L : h.levels) {
      ASSERT_EQ(L.neighbour_offset.size(), L.size() + 1);
      for (uint32_t p = 0; p < L.size(); ++p)
        for (uint32_t e = L.neighbour_offset[p]; e < L.neighbour_offset[p + 1]; ++e) {
          const uint32_t q = L.neighbour[e];
          ASSERT_NE(q, p);
          const auto b = L.neighbour.begin() + L.neighbour_offset[q];
          const auto en = L.neighbour.begin() + L.neighbour_offset[q + 1];
          EXPECT_NE(std::find(b, en, p), en) << c.name << ": " << p << " -> " << q;
        }
    }
  }
}

TEST(PatchFusion, LevelsShrinkByMoreThan1_8xAndTopHasFewerThanTen) {
  for (const auto& c : cases()) {
    const PatchHierarchy h = build_patch_hierarchy(make_surface_mesh(c.mesh));
    for (size_t l = 1; l < h.levels.size(); ++l)
      EXPECT_GT(double(h.levels[l - 1].size()) / double(h.levels[l].size()), 1.8)
          << c.name << " level " << l;
    EXPECT_LT(h.levels.back().size(), 10u) << c.name;
    EXPECT_GE(h.levels[h.levels.size() - 2].size(), 10u) << c.name;
  }
}

TEST(PatchFusion, CentreLiesOnATriangleOfItsPatch) {
  for (const auto& c : cases()) {
    const SurfaceMesh m = make_surface_mesh(c.mesh);
    const PatchHierarchy h = build_patch_hierarchy(m);
    for (size_t l = 0; l < h.levels.size(); ++l) {
      const PatchLevel& L = h.levels[l];
      for (uint32_t p = 0; p < L.size(); ++p) {
        uint32_t a = L.centre_triangle[p];
        for (size_t k = 0; k < l; ++k) a = h.levels[k].parent[a];
        ASSERT_EQ(a, p) << c.name << " level " << l;
        const auto& t = m.triangles[L.centre_triangle[p]];
        const auto [b1, b2] = L.centre_bary[p];
        ASSERT_GE(b1, 0);
        ASSERT_GE(b2, 0);
        ASSERT_LE(b1 + b2, 1 + 1e-12);
        const Vec3 q = m.positions[t[0]] + (m.positions[t[1]] - m.positions[t[0]]) * b1 +
                       (m.positions[t[2]] - m.positions[t[0]]) * b2;
        ASSERT_LT(distance(q, L.centre[p]), 1e-12);
      }
    }
  }
}

TEST(PatchFusion, IsDeterministicForASeedAndSeedChangesCentres) {
  const SurfaceMesh m = make_surface_mesh(test::make_icosphere(4));
  const PatchHierarchy a = build_patch_hierarchy(m, {.seed = 7});
  const PatchHierarchy b = build_patch_hierarchy(m, {.seed = 7});
  const PatchHierarchy c = build_patch_hierarchy(m, {.seed = 8});
  ASSERT_EQ(a.levels.size(), b.levels.size());
  for (size_t l = 0; l < a.levels.size(); ++l) {
    EXPECT_EQ(a.levels[l].parent, b.levels[l].parent);
    EXPECT_EQ(a.levels[l].neighbour, b.levels[l].neighbour);
    EXPECT_EQ(a.levels[l].centre_triangle, b.levels[l].centre_triangle);
    EXPECT_EQ(a.levels[l].centre_bary, b.levels[l].centre_bary);
  }
  EXPECT_NE(a.levels[0].centre_bary, c.levels[0].centre_bary);
}

// FNV-1a over every array of every level: one number pins the bytes of a hierarchy.
uint64_t fingerprint(const PatchHierarchy& h) {
  uint64_t x = 1469598103934665603ull;
  auto mix = [&](const auto& v) {
    const auto* c = reinterpret_cast<const unsigned char*>(v.data());
    for (size_t i = 0; i < v.size() * sizeof(v[0]); ++i) x = (x ^ c[i]) * 1099511628211ull;
  };
  for (const PatchLevel& L : h.levels) {
    mix(L.area), mix(L.centre), mix(L.centre_triangle), mix(L.centre_bary), mix(L.parent);
    mix(L.child_offset), mix(L.child), mix(L.neighbour_offset), mix(L.neighbour);
  }
  mix(h.edge_neighbour);
  return x;
}

// A subdivided torus with a cut (boundary) and uneven faces: ~100K working triangles.
SurfaceMesh big_working_mesh() {
  TriangleMesh m = test::make_torus(1.0, 0.3, 31, 11);
  m.triangles.resize(m.triangles.size() - 6);
  for (auto& p : m.positions) p[2] *= 1.6f;
  SubdivisionParams sp;
  sp.max_face_area = 1.8e-4;
  return subdivide(m, sp).mesh;
}

TEST(PatchFusion, ParallelRoundsGiveTheSerialHierarchyForAnyThreadCount) {
  const SurfaceMesh mesh = big_working_mesh();
  ASSERT_GT(mesh.triangles.size(), 80000u);
  PatchHierarchyParams p;
  p.threads = 1;
  const uint64_t serial = fingerprint(build_patch_hierarchy(mesh, p));
  p.greedy_rounds = true;
  p.parallel_from = 100;  // every level but the top few through the rounds
  for (int threads : {1, 2, 3, 8}) {
    p.threads = threads;
    EXPECT_EQ(fingerprint(build_patch_hierarchy(mesh, p)), serial) << threads << " threads";
  }
  p.grow_group = false;
  p.threads = 1;
  p.parallel_from = int64_t(1) << 40;
  const uint64_t seed_only = fingerprint(build_patch_hierarchy(mesh, p));
  p.threads = 2;
  p.parallel_from = 100;
  EXPECT_EQ(fingerprint(build_patch_hierarchy(mesh, p)), seed_only);
}

TEST(PatchFusion, HierarchyBytesAreTheSerialAlgorithms) {
  // The value of the serial implementation (main at 194a85a, before the parallel rounds).
  const SurfaceMesh mesh = big_working_mesh();
  PatchHierarchyParams p;
  p.threads = 2;
  p.greedy_rounds = true;
  p.parallel_from = 100;
  const PatchHierarchy h = build_patch_hierarchy(mesh, p);
  EXPECT_EQ(mesh.triangles.size(), 118000u);
  EXPECT_EQ(h.levels.size(), 8u);
  EXPECT_EQ(fingerprint(h), 11619772147327395651ull);
}

TEST(PatchFusion, RejectsAnEmptyMesh) {
  EXPECT_THROW(build_patch_hierarchy(SurfaceMesh{}), InvalidInput);
}

TEST(PatchFusion, RejectsAVertexIndexOutOfRange) {
  TriangleMesh t = test::make_icosahedron();
  t.triangles[3][1] = 99;
  EXPECT_THROW(build_patch_hierarchy(make_surface_mesh(t)), InvalidInput);
}

TEST(PatchFusion, StopsWhenComponentsCannotFuse) {
  // 30 separate triangles: no patch has a neighbour, so fusion ends at once.
  TriangleMesh t;
  for (uint32_t i = 0; i < 30; ++i) {
    const float x = float(i) * 3;
    t.positions.push_back({x, 0, 0});
    t.positions.push_back({x + 1, 0, 0});
    t.positions.push_back({x, 1, 0});
    t.triangles.push_back({3 * i, 3 * i + 1, 3 * i + 2});
  }
  const PatchHierarchy h = build_patch_hierarchy(make_surface_mesh(t));
  ASSERT_EQ(h.levels.size(), 1u);
  EXPECT_EQ(h.levels[0].size(), 30u);
}

TEST(PatchFusion, ManyComponentsStopWhenFusionStalls) {
  // 40 separate small spheres: fusion cannot go below one patch per sphere; the rounds that would
  // shrink a level by less than 1.5x are dropped instead of adding near-copies of a level.
  TriangleMesh all;
  for (int c = 0; c < 40; ++c) {
    const TriangleMesh s = test::make_icosphere(2);
    const uint32_t base = uint32_t(all.positions.size());
    for (auto p : s.positions) all.positions.push_back({p[0] + 3.0f * float(c), p[1], p[2]});
    for (auto t : s.triangles) all.triangles.push_back({t[0] + base, t[1] + base, t[2] + base});
  }
  const PatchHierarchy h = build_patch_hierarchy(make_surface_mesh(all));
  ASSERT_GE(h.levels.size(), 3u);
  for (size_t l = 1; l < h.levels.size(); ++l)
    EXPECT_GE(double(h.levels[l - 1].size()) / double(h.levels[l].size()), 1.5) << "level " << l;
  EXPECT_GE(h.levels.back().size(), 40u);
  EXPECT_EQ(h.edge_neighbour.size(), 3 * all.triangles.size());
}

}  // namespace
}  // namespace stipple
