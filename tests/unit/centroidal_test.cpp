// The centroidal pass (issue 14, holes): Lloyd steps on the working mesh move points into the gaps
// the polish leaves, keep a hexagonal lattice where it is, and give the same result for any thread
// count; in the whole engine every prefix's largest hole stays below 0.95 d_hex.
#include "hierarchy/centroidal.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "hierarchy/coverage.h"
#include "hierarchy/patch_fusion.h"
#include "hierarchy/point_hierarchy.h"
#include "hierarchy/spacing.h"
#include "mesh/subdivision.h"
#include "mesh/surface_mesh.h"
#include "mesh_generators.h"

namespace stipple {
namespace {

constexpr double kSpacing = 0.5;  // lattice spacing on the 10 x 10 plane

// Points of a hexagonal lattice of spacing kSpacing on the plane [0, 10]^2 (z = 0), rows
// 1 <= y <= 9, columns 1 <= x <= 9, placed by walking from a start location (exact on a plane).
std::vector<SurfaceLocation> lattice(const SurfaceWalker& w, std::vector<Vec3>& at) {
  std::vector<SurfaceLocation> loc;
  const SurfaceLocation start{w.internal(0), 1.0 / 3, 1.0 / 3};
  const double dy = kSpacing * std::sqrt(3.0) / 2;
  for (int r = 0; 1 + r * dy <= 9; ++r)
    for (int c = 0; 1 + c * kSpacing <= 9; ++c) {
      const Vec3 p{1 + c * kSpacing + (r % 2) * kSpacing / 2, 1 + r * dy, 0};
      loc.push_back(w.move(start, p - w.position(start)));
      at.push_back(p);
    }
  return loc;
}

// The distance from q to the nearest point of loc.
double nearest_distance(const SurfaceWalker& w, const std::vector<SurfaceLocation>& loc,
                        const Vec3& q) {
  double best = INFINITY;
  for (const auto& l : loc) best = std::min(best, norm(w.position(l) - q));
  return best;
}

TEST(Centroidal, KeepsAHexagonalLatticeInPlace) {
  const SurfaceMesh m = make_surface_mesh(test::make_grid(10.0, 1));
  const SurfaceWalker w(m);
  std::vector<Vec3> at;
  std::vector<SurfaceLocation> loc = lattice(w, at);
  for (size_t i = 0; i < loc.size(); ++i) at[i] = w.position(loc[i]);  // as the walker has it
  ThreadPool pool(1);
  CentroidalRequest rq;
  rq.d_hex = kSpacing;
  CentroidalParams p;
  p.iterations = 1;  // a second step would pass the edge rows' moves on inwards
  centroidal_points(w, loc, {}, rq, p, pool);
  // Interior cells are the lattice's hexagons (circumradius 0.577 d inside the 1.0 d disc): their
  // centroids are the points. Points near the lattice's edge move outwards (their cells are cut
  // by the disc only), so look 2.5 spacings inside.
  int checked = 0;
  for (size_t i = 0; i < loc.size(); ++i) {
    if (at[i].x < 2.25 || at[i].x > 7.75 || at[i].y < 2.25 || at[i].y > 7.75) continue;
    EXPECT_LT(norm(w.position(loc[i]) - at[i]), 1e-6 * kSpacing) << "point " << i;
    ++checked;
  }
  EXPECT_GT(checked, 100);
}

TEST(Centroidal, MovesNeighboursIntoAGapAndMovesThemApartNot) {
  const SurfaceMesh m = make_surface_mesh(test::make_grid(10.0, 1));
  const SurfaceWalker w(m);
  std::vector<Vec3> at;
  std::vector<SurfaceLocation> all = lattice(w, at);
  // Remove the lattice points within 0.6 spacings of the centre: a gap of one missing point.
  const Vec3 centre = at[at.size() / 2];
  std::vector<SurfaceLocation> loc;
  std::vector<Vec3> fixed;
  for (size_t i = 0; i < all.size(); ++i) {
    const double r = norm(at[i] - centre);
    if (r < 0.6 * kSpacing) continue;
    // The ring around the gap moves, the rest is fixed (as coarser levels are in the engine).
    if (r < 2.1 * kSpacing)
      loc.push_back(all[i]);
    else
      fixed.push_back(at[i]);
  }
  const double before = nearest_distance(w, loc, centre);
  EXPECT_NEAR(before, kSpacing, 1e-6);  // the walker keeps edges in float
  ThreadPool pool(2);
  CentroidalRequest rq;
  rq.d_hex = kSpacing;
  CentroidalParams p;
  p.iterations = 8;
  const CentroidalResult r = centroidal_points(w, loc, fixed, rq, p, pool);
  EXPECT_EQ(r.iterations, 8);
  const double after = nearest_distance(w, loc, centre);
  std::printf("gap: nearest point %.3f d -> %.3f d\n", before / kSpacing, after / kSpacing);
  EXPECT_LT(after, 0.9 * before);
  // The gap is shared out, not filled by two points piling up: no pair closer than 0.6 d.
  for (size_t i = 0; i < loc.size(); ++i)
    for (size_t j = i + 1; j < loc.size(); ++j)
      EXPECT_GT(norm(w.position(loc[i]) - w.position(loc[j])), 0.6 * kSpacing);
}

// The neighbour query runs in two rings (1.5 H first, out to 2 H only for cells still wider
// than 0.75 H): a lone neighbour at 1.7 H lies in the second ring and must still cut the cell
// (its bisector at 0.85 H), moving the point away by the centroid of the cut disc (~0.032 H);
// one at 2.1 H cuts nothing.
TEST(Centroidal, ANeighbourInTheOuterRingStillCutsTheCell) {
  const SurfaceMesh m = make_surface_mesh(test::make_grid(10.0, 1));
  const SurfaceWalker w(m);
  const SurfaceLocation start{w.internal(0), 1.0 / 3, 1.0 / 3};
  const Vec3 centre{5, 5, 0};
  ThreadPool pool(1);
  CentroidalRequest rq;
  rq.d_hex = kSpacing;  // H = cell_radius x d_hex = kSpacing
  CentroidalParams p;
  p.iterations = 1;
  for (const double at : {1.7, 2.1}) {
    std::vector<SurfaceLocation> loc{w.move(start, centre - w.position(start))};
    const Vec3 before = w.position(loc[0]);
    centroidal_points(w, loc, {centre + Vec3{at * kSpacing, 0, 0}}, rq, p, pool);
    const Vec3 moved = w.position(loc[0]) - before;
    if (at < 2) {
      EXPECT_LT(moved.x, -0.02 * kSpacing) << "neighbour at " << at << " H";
      EXPECT_GT(moved.x, -0.05 * kSpacing) << "neighbour at " << at << " H";
    } else {
      EXPECT_LT(std::fabs(moved.x), 1e-9) << "neighbour at " << at << " H";
    }
    EXPECT_LT(std::fabs(moved.y), 1e-9);
  }
}

TEST(Centroidal, SameResultForAnyThreadCount) {
  const SurfaceMesh m = make_surface_mesh(test::make_icosphere(4));
  const SurfaceWalker w(m);
  std::vector<SurfaceLocation> loc;
  std::vector<Vec3> fixed;
  for (uint32_t t = 0; t < w.num_triangles(); t += 2) loc.push_back({t, 0.2, 0.3});
  for (uint32_t t = 1; t < w.num_triangles(); t += 97) fixed.push_back(w.position({t, 0.3, 0.3}));
  CentroidalRequest rq;
  rq.d_hex = hex_spacing(4 * M_PI, double(loc.size() + fixed.size()));
  std::vector<SurfaceLocation> one = loc, two = loc;
  ThreadPool p1(1), p2(2);
  centroidal_points(w, one, fixed, rq, {}, p1);
  centroidal_points(w, two, fixed, rq, {}, p2);
  for (size_t i = 0; i < loc.size(); ++i) {
    ASSERT_EQ(one[i].tri, two[i].tri) << i;
    ASSERT_EQ(one[i].b1, two[i].b1) << i;
    ASSERT_EQ(one[i].b2, two[i].b2) << i;
  }
}

// The engine with and without the pass on a closed surface: every prefix of at least 20 points
// has its largest hole below 0.95 d_hex with it, and the finest prefix's hole is larger without.
struct Figures {
  double worst_hole = 0, finest_hole = 0, min_p1 = 10, max_cv = 0;
};

Figures engine_figures(const TriangleMesh& input, int centroidal_iterations) {
  constexpr int64_t kPoints = 20000;
  const double area = test::surface_area(input);
  SubdivisionParams sp;
  sp.max_face_area = target_face_area(area, kPoints);
  const SubdivisionResult sub = subdivide(input, sp);
  const PatchHierarchy patches = build_patch_hierarchy(sub.mesh, {.seed = 1});
  PointHierarchyParams hp;
  hp.target_points = kPoints;
  hp.centroidal.iterations = centroidal_iterations;
  const PointHierarchyResult r = build_point_hierarchy(sub.mesh, patches, input, hp);
  const SpacingReport s = measure_spacing(r.points.position, r.points.level, area);
  const CoverageReport c = measure_coverage(r.points.position, r.points.level, input);
  Figures f;
  for (size_t i = 0; i < s.prefixes.size(); ++i) {
    std::printf("centroidal %d: n %6lld p1 %.3f cv %.3f hole %.3f\n", centroidal_iterations,
                static_cast<long long>(s.prefixes[i].points), s.prefixes[i].p1, s.prefixes[i].cv,
                c.prefixes[i].hole);
    if (s.prefixes[i].points < 20) continue;
    f.worst_hole = std::max(f.worst_hole, c.prefixes[i].hole);
    f.min_p1 = std::min(f.min_p1, s.prefixes[i].p1);
    f.max_cv = std::max(f.max_cv, s.prefixes[i].cv);
  }
  f.finest_hole = c.prefixes.back().hole;
  return f;
}

TEST(Centroidal, EngineClosesTheHolesOfEveryPrefixOnATorus) {
  const TriangleMesh torus = test::make_torus(1.0, 0.4, 96, 48);
  const Figures with = engine_figures(torus, CentroidalParams{}.iterations);
  const Figures without = engine_figures(torus, 0);
  EXPECT_LE(with.worst_hole, 0.95);
  EXPECT_GE(with.min_p1, 0.70);
  EXPECT_LE(with.max_cv, 0.08);
  EXPECT_GT(without.finest_hole, with.finest_hole);
}

}  // namespace
}  // namespace stipple
