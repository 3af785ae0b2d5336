#include "hierarchy/point_hierarchy.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>

#include "errors/errors.h"
#include "hierarchy/patch_fusion.h"
#include "hierarchy/random.h"
#include "hierarchy/spacing.h"
#include "hierarchy/surface_walk.h"
#include "hierarchy/visibility.h"
#include "mesh/mesh_loader.h"
#include "mesh/subdivision.h"
#include "mesh_generators.h"

namespace stipple {
namespace {

struct Built {
  TriangleMesh input;
  SubdivisionResult sub;
  PatchHierarchy patches;
  PointHierarchyResult result;
};

Built build(TriangleMesh input, int64_t points, int threads = 0, uint64_t seed = 1) {
  Built b;
  b.input = std::move(input);
  SubdivisionParams sp;
  sp.max_face_area = target_face_area(test::surface_area(b.input), points);
  b.sub = subdivide(b.input, sp);
  b.patches = build_patch_hierarchy(b.sub.mesh, {.seed = seed});
  PointHierarchyParams hp;
  hp.target_points = points;
  hp.threads = threads;
  hp.seed = seed;
  b.result = build_point_hierarchy(b.sub.mesh, b.patches, b.input, hp);
  return b;
}

struct Case {
  const char* name;
  TriangleMesh mesh;
  int64_t points;
};

std::vector<Case> cases() {
  return {{"sphere", test::make_icosphere(4), 3000},
          {"torus", test::make_torus(1.0, 0.35, 64, 32), 3000},
          {"open grid", test::make_grid(2.0, 24), 2000},
          {"cube", test::make_cube(6), 3000},
          {"icosahedron", test::make_icosahedron(), 1500}};
}

double bbox_diagonal(const TriangleMesh& m) {
  std::array<double, 3> lo{1e300, 1e300, 1e300}, hi{-1e300, -1e300, -1e300};
  for (const auto& p : m.positions)
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::min(lo[a], double(p[a]));
      hi[a] = std::max(hi[a], double(p[a]));
    }
  return std::sqrt((hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1]) * (hi[1] - lo[1]) +
                   (hi[2] - lo[2]) * (hi[2] - lo[2]));
}

TEST(PointHierarchy, EveryPointLiesOnItsInputFace) {
  for (auto& c : cases()) {
    const Built b = build(c.mesh, c.points);
    const PointHierarchy& h = b.result.points;
    const double tol = 1e-6 * bbox_diagonal(b.input);
    ASSERT_GT(h.size(), 0u);
    for (size_t i = 0; i < h.size(); ++i) {
      ASSERT_GE(h.face[i], 0);
      ASSERT_LT(size_t(h.face[i]), b.input.triangles.size());
      const auto [u, v] = h.uv[i];
      ASSERT_GE(u, 0.0f) << c.name;
      ASSERT_GE(v, 0.0f) << c.name;
      ASSERT_LE(u + v, 1.0f) << c.name;
      const auto& t = b.input.triangles[size_t(h.face[i])];
      Vec3 A{b.input.positions[t[0]][0], b.input.positions[t[0]][1], b.input.positions[t[0]][2]};
      Vec3 B{b.input.positions[t[1]][0], b.input.positions[t[1]][1], b.input.positions[t[1]][2]};
      Vec3 C{b.input.positions[t[2]][0], b.input.positions[t[2]][1], b.input.positions[t[2]][2]};
      const Vec3 n = normalized(cross(B - A, C - A));
      const Vec3 p{h.position[i][0], h.position[i][1], h.position[i][2]};
      ASSERT_LE(std::abs(dot(p - A, n)), tol) << c.name << " point " << i;
      // The stored position is the one the barycentrics give.
      const Vec3 q = A + (B - A) * double(u) + (C - A) * double(v);
      ASSERT_LE(distance(p, q), tol) << c.name << " point " << i;
      const Vec3 hn{h.normal[i][0], h.normal[i][1], h.normal[i][2]};
      ASSERT_NEAR(dot(hn, n), 1.0, 1e-5) << c.name;
    }
  }
}

TEST(PointHierarchy, RadiiNonIncreasingAndPrefixesAreWholeLevels) {
  for (auto& c : cases()) {
    const Built b = build(c.mesh, c.points);
    const PointHierarchy& h = b.result.points;
    for (size_t i = 1; i < h.size(); ++i) {
      ASSERT_LE(h.radius[i], h.radius[i - 1]) << c.name << " at " << i;
      // Levels non-increasing: the prefix down to level L is exactly the points of levels >= L.
      ASSERT_LE(h.level[i], h.level[i - 1]) << c.name << " at " << i;
    }
    EXPECT_GT(h.radius.back(), 0.0f);
    EXPECT_EQ(h.level.back(), 0);
    // Level stats agree with the points.
    std::vector<int64_t> counts(b.result.levels.size(), 0);
    for (int32_t l : h.level) ++counts[size_t(l)];
    for (size_t l = 0; l < counts.size(); ++l) EXPECT_EQ(counts[l], b.result.levels[l].points);
  }
}

TEST(PointHierarchy, LevelCountsShrinkCoarsewardAndTotalMatchesTarget) {
  for (auto& c : cases()) {
    const Built b = build(c.mesh, c.points);
    const auto& L = b.result.levels;
    ASSERT_GE(L.size(), 4u) << c.name;
    for (size_t l = 1; l < L.size(); ++l)
      EXPECT_LT(L[l].points, L[l - 1].points) << c.name << " level " << l;
    // Fusion factor: the prefix sizes shrink by roughly 2.5-6 per level below the top two.
    for (size_t l = 1; l + 2 < L.size(); ++l)
      EXPECT_GT(double(L[l - 1].points) / double(L[l].points), 2.0) << c.name << " level " << l;
    EXPECT_NEAR(double(b.result.points.size()), double(c.points), 0.01 * double(c.points))
        << c.name;
  }
}

bool same(const PointHierarchy& x, const PointHierarchy& y) {
  return x.size() == y.size() &&
         std::memcmp(x.position.data(), y.position.data(), x.size() * 12) == 0 &&
         std::memcmp(x.normal.data(), y.normal.data(), x.size() * 12) == 0 &&
         std::memcmp(x.radius.data(), y.radius.data(), x.size() * 4) == 0 &&
         std::memcmp(x.uv.data(), y.uv.data(), x.size() * 8) == 0 && x.face == y.face &&
         x.level == y.level;
}

TEST(PointHierarchy, OutputIsByteIdenticalForOneTwoAndFourThreads) {
  const TriangleMesh m = test::make_torus(1.0, 0.4, 48, 24);
  const Built a = build(m, 4000, 1), b = build(m, 4000, 2), c = build(m, 4000, 4);
  EXPECT_TRUE(same(a.result.points, b.result.points));
  EXPECT_TRUE(same(a.result.points, c.result.points));
  const Built d = build(m, 4000, 2, 2);
  EXPECT_FALSE(same(a.result.points, d.result.points)) << "the seed must matter";
}

// Issue 14 (memory): the overload that consumes the working mesh and the patch hierarchy frees
// their geometry, mapping, adjacency and levels, and gives the same points bit for bit.
TEST(PointHierarchy, ConsumingBuildFreesItsInputsAndGivesTheSameBytes) {
  for (int64_t points : {int64_t(40), int64_t(3000)}) {  // a tiny build and a multi-level one
    Built a = build(test::make_torus(1.0, 0.4, 48, 24), points, 2);
    PointHierarchyParams hp;
    hp.target_points = points;
    hp.threads = 2;
    const PointHierarchyResult r =
        build_point_hierarchy(std::move(a.sub.mesh), std::move(a.patches), a.input, hp);
    EXPECT_TRUE(same(a.result.points, r.points)) << points;
    EXPECT_EQ(r.levels.size(), a.result.levels.size());
    EXPECT_TRUE(a.sub.mesh.positions.empty() && a.sub.mesh.triangles.empty());   // NOLINT
    EXPECT_TRUE(a.sub.mesh.input_face.empty() && a.sub.mesh.corner_uv.empty());  // NOLINT
    EXPECT_TRUE(a.patches.levels.empty() && a.patches.edge_neighbour.empty());   // NOLINT
  }
}

// The pipeline's order: the mapping is taken before the fusion, on a mesh with hidden faces (so
// the seams between the parts are computed from the taken mapping): the same bytes.
TEST(PointHierarchy, BuildWithTheMappingTakenEarlyGivesTheSameBytes) {
  const TriangleMesh input = test::make_body_with_sunk_spheres();
  SubdivisionParams sp;
  sp.max_face_area = target_face_area(test::surface_area(input), 3000);
  const VisibilityResult vis = find_hidden_faces(input);
  ASSERT_FALSE(vis.hidden.empty());
  SurfaceMesh working = visible_part(subdivide(input, sp).mesh, vis.hidden);
  PatchHierarchy patches = build_patch_hierarchy(working, {.seed = 1});
  PointHierarchyParams hp;
  hp.target_points = 3000;
  hp.threads = 2;
  const PointHierarchyResult want = build_point_hierarchy(working, patches, input, hp);
  InputMapping map = InputMapping::take(working);
  EXPECT_TRUE(working.input_face.empty() && working.corner_uv.empty());  // NOLINT
  const PointHierarchyResult got =
      build_point_hierarchy(std::move(working), std::move(map), std::move(patches), input, hp);
  EXPECT_TRUE(same(want.points, got.points));
}

// The compact mapping returns the very doubles it was given, in each of its three storages.
TEST(InputMapping, ReturnsTheStoredCornersExactlyInEveryStorage) {
  SurfaceMesh m;
  m.triangles.resize(3);
  m.input_face = {0, 1, 2};
  m.corner_uv = {{{{0.0, 0.0}, {1.0, 0.0}, {0.0, 1.0}}},
                 {{{0.5, 0.25}, {0.75, 0.125}, {0.0, 0.5}}},
                 {{{0.375, 0.0}, {1.0, 0.0}, {0.5, 0.5}}}};
  const auto check = [](const SurfaceMesh& mesh, int bits) {
    const InputMapping map(mesh);
    EXPECT_EQ(map.bits(), bits);
    ASSERT_EQ(map.size(), mesh.corner_uv.size());
    for (size_t t = 0; t < map.size(); ++t) {
      EXPECT_EQ(map.face(t), mesh.input_face[t]);
      const InputMapping::CornerUV c = map.corner_uv(t);
      EXPECT_EQ(std::memcmp(c.data(), mesh.corner_uv[t].data(), sizeof c), 0) << bits << " " << t;
    }
  };
  check(m, 16);
  m.corner_uv[1][2][0] = std::ldexp(1.0, -20);  // a 20-bit fraction: 32-bit storage
  check(m, 32);
  m.corner_uv[2][1][1] = 1.0 / 3.0;  // not a dyadic fraction: doubles
  check(m, 64);
  m.corner_uv[2][1][1] = -0.0;  // the sign of a zero is kept too (it reaches the output)
  check(m, 64);
  const InputMapping taken = InputMapping::take(m);
  EXPECT_EQ(taken.size(), 3u);
  EXPECT_TRUE(m.input_face.empty() && m.corner_uv.empty());
}

// Bounds from measurements with margin: icosphere(5), 20,000 points, seeds 1-3 measured
// p1 >= 0.737 and cv <= 0.069 on every prefix of 20 points or more.
TEST(PointHierarchy, EveryPrefixIsWellSpaced) {
  for (uint64_t seed : {1, 2}) {
    const TriangleMesh m = test::make_icosphere(5);
    const Built b = build(m, 20000, 0, seed);
    const SpacingReport r =
        measure_spacing(b.result.points.position, b.result.points.level, test::surface_area(m));
    for (const PrefixSpacing& s : r.prefixes) {
      if (s.points < 20) continue;
      EXPECT_GE(s.p1, 0.55) << "seed " << seed << " prefix " << s.level << " n " << s.points;
      EXPECT_LE(s.cv, 0.15) << "seed " << seed << " prefix " << s.level << " n " << s.points;
    }
  }
}

// The product's bar at the default 100,000 points: every prefix p1 >= 0.5 and cv <= 0.20
// (measured, seeds 1-3: min p1 >= 0.665, max cv <= 0.075 on the horse; >= 0.685 / <= 0.060 on
// the bunny).
TEST(PointHierarchy, ScansHaveWellSpacedPrefixes) {
  const std::filesystem::path dir = STIPPLE_SHARED_MESHES;
  if (!std::filesystem::exists(dir / "horse.ply")) GTEST_SKIP() << "no " << dir;
  for (const char* name : {"horse.ply", "stanford-bunny.obj"}) {
    const LoadResult lr = load_mesh(dir / name);
    const Built b = build(lr.mesh, 100000);
    const SpacingReport r =
        measure_spacing(b.result.points.position, b.result.points.level, lr.stats.surface_area);
    EXPECT_NEAR(double(b.result.points.size()), 100000, 1000);
    for (const PrefixSpacing& s : r.prefixes) {
      if (s.points < 20) continue;
      EXPECT_GE(s.p1, 0.50) << name << " prefix " << s.level << " n " << s.points;
      EXPECT_LE(s.cv, 0.20) << name << " prefix " << s.level << " n " << s.points;
    }
  }
}

TEST(PointHierarchy, RejectsMismatchedInputsAndBadCounts) {
  const TriangleMesh m = test::make_icosphere(2);
  const SurfaceMesh sm = make_surface_mesh(m);
  const PatchHierarchy ph = build_patch_hierarchy(sm);
  PointHierarchyParams p;
  p.target_points = 0;
  EXPECT_THROW(build_point_hierarchy(sm, ph, m, p), InvalidInput);
  p.target_points = 100;
  const PatchHierarchy other = build_patch_hierarchy(make_surface_mesh(test::make_icosphere(1)));
  EXPECT_THROW(build_point_hierarchy(sm, other, m, p), InvalidInput);
  TriangleMesh small = test::make_icosahedron();
  EXPECT_THROW(build_point_hierarchy(sm, ph, small, p), InvalidInput);
  EXPECT_THROW(target_face_area(0.0, 100), InvalidInput);
  EXPECT_THROW(target_face_area(1.0, 0), InvalidInput);
}

TEST(PointHierarchy, TargetFaceAreaGivesAtLeastOneFacePerPoint) {
  EXPECT_LE(target_face_area(10.0, 1000), 10.0 / 1000);
  EXPECT_GT(target_face_area(10.0, 1000), 0.0);
  EXPECT_LT(target_face_area(10.0, 2000), target_face_area(10.0, 1000));
}

TEST(PointHierarchy, MorePointsThanFacesStillSpreadsThem) {
  // No subdivision: 320 faces, 2000 points; the polish has to separate tokens sharing nodes.
  const TriangleMesh m = test::make_icosphere(2);
  const SurfaceMesh sm = make_surface_mesh(m);
  const PatchHierarchy ph = build_patch_hierarchy(sm);
  PointHierarchyParams p;
  p.target_points = 2000;
  const PointHierarchyResult r = build_point_hierarchy(sm, ph, m, p);
  ASSERT_EQ(r.points.size(), 2000u);
  const SpacingReport s = measure_spacing(r.points.position, r.points.level, test::surface_area(m));
  EXPECT_GT(s.prefixes.back().p1, 0.3);
  EXPECT_GT(s.prefixes.back().rho, 0.0);
}

TEST(PointHierarchy, OneTriangleWithoutSubdivisionStillSpreadsItsPoints) {
  // Degenerate use: 20,000 points on one working triangle (one node). The tokens that share the
  // node start at random points of it, so the polish has no pile of coincident points to undo.
  TriangleMesh t;
  t.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  t.triangles = {{0, 1, 2}};
  const SurfaceMesh sm = make_surface_mesh(t);
  const PatchHierarchy ph = build_patch_hierarchy(sm);
  PointHierarchyParams p;
  p.target_points = 20000;
  const PointHierarchyResult r = build_point_hierarchy(sm, ph, t, p);
  ASSERT_EQ(r.points.size(), 20000u);
  const SpacingReport s = measure_spacing(r.points.position, r.points.level, 0.5);
  EXPECT_GT(s.prefixes.back().p1, 0.3);
  EXPECT_GT(s.prefixes.back().rho, 0.0);
}

TEST(SurfaceWalk, LongMovesStayOnTheSurfaceAndSlideAlongTheBorder) {
  // Open grid [0,2]^2 at z = 0: a move far outside ends on the border, not beyond it, and the
  // part of the move along the border is kept (the point slides instead of sticking).
  const SurfaceMesh m = make_surface_mesh(test::make_grid(2.0, 16));
  const SurfaceWalker w(m);
  SurfaceLocation l{w.internal(0), 0.3, 0.3};
  const Vec3 start = w.position(l);
  l = w.move(l, {-5.0, 0.7, 3.0});  // out through x = 0, with some y; z is not tangential
  const Vec3 p = w.position(l);
  EXPECT_NEAR(p.x, 0.0, 1e-9);
  EXPECT_NEAR(p.z, 0.0, 1e-12);
  EXPECT_NEAR(p.y, start.y + 0.7, 1e-9);
  // A sphere: many small random moves keep barycentrics valid (the point is on a triangle).
  const SurfaceMesh s = make_surface_mesh(test::make_icosphere(3));
  const SurfaceWalker ws(s);
  SurfaceLocation q{0, 0.2, 0.2};
  uint64_t state = 7;
  for (int i = 0; i < 2000; ++i) {
    auto r = [&] { return double(splitmix64(state) >> 11) * 0x1.0p-53 - 0.5; };
    q = ws.move(q, Vec3{r(), r(), r()} * 0.3);
    ASSERT_GE(q.b1, 0.0);
    ASSERT_GE(q.b2, 0.0);
    ASSERT_LE(q.b1 + q.b2, 1.0 + 1e-12);
    ASSERT_NEAR(norm(ws.position(q)), 1.0, 0.02);  // on the (slightly inscribed) icosphere
  }
}

}  // namespace
}  // namespace stipple
