// The open boundaries' walls of the polish (worker/hierarchy/polish.*): the nearest wall is found
// exactly, and fast at any radius, also on a rim cut into many short edges.
#include "hierarchy/polish.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "hierarchy/random.h"
#include "hierarchy/spacing.h"
#include "hierarchy/surface_walk.h"
#include "mesh/surface_mesh.h"

namespace stipple {
namespace {

constexpr double kPi = 3.14159265358979323846;

// A unit disk of n triangles around its centre (z = 0), counter-clockwise.
SurfaceMesh disk(int n) {
  SurfaceMesh m;
  m.positions.push_back({0, 0, 0});
  for (int i = 0; i < n; ++i)
    m.positions.push_back({std::cos(2 * kPi * i / n), std::sin(2 * kPi * i / n), 0});
  for (int i = 0; i < n; ++i)
    m.triangles.push_back({0, uint32_t(1 + i), uint32_t(1 + (i + 1) % n)});
  return m;
}

// The nearest rim edge within r of q, by trying every one: its nearest point, or false.
bool nearest_by_scan(const SurfaceMesh& m, const Vec3& q, double r, Vec3& foot) {
  double best = r * r;
  bool found = false;
  for (const auto& t : m.triangles) {
    const Vec3 a = m.positions[t[1]], e = m.positions[t[2]] - a;
    const Vec3 f = a + e * std::clamp(dot(q - a, e) / sqnorm(e), 0.0, 1.0);
    if (sqnorm(q - f) < best) {
      best = sqnorm(q - f);
      foot = f;
      found = true;
    }
  }
  return found;
}

// 100,000 rim edges of 6e-5: one grid sized by the edges made a query of radius 0.5 visit
// ~10^12 cells (a 5,000-corner polygon's build took minutes).
TEST(BoundaryWalls, FindTheNearestWallOfAFinelyCutRimAtAnyRadius) {
  const SurfaceMesh m = disk(100000);
  const BoundaryWalls walls(m, edge_neighbours(m));
  ASSERT_FALSE(walls.empty());
  const Vec3 up{0, 0, 1};
  for (double r : {1e-4, 1e-2, 0.3, 1.5})
    for (const Vec3& q : {Vec3{0.9, 0.1, 0}, Vec3{-0.2, 0.7, 0}, Vec3{0, 0, 0}}) {
      Vec3 foot{}, inward{}, expected{};
      const bool found = walls.nearest(q, r, foot, inward, &up);
      ASSERT_EQ(found, nearest_by_scan(m, q, r, expected)) << "r " << r;
      if (!found) continue;
      // The same distance (the centre is about as far from every edge: which one wins is a tie).
      EXPECT_NEAR(norm(q - foot), norm(q - expected), 1e-12) << "r " << r;
      EXPECT_NEAR(norm(foot), 1.0, 1e-9);
      EXPECT_GT(dot(inward, Vec3{0, 0, 0} - foot), 0.0);  // points into the disk
    }
}

// The smallest distance between two of the points.
double min_distance(const SurfaceWalker& w, const std::vector<SurfaceLocation>& loc) {
  double best = INFINITY;
  for (size_t i = 0; i < loc.size(); ++i)
    for (size_t j = i + 1; j < loc.size(); ++j)
      best = std::min(best, norm(w.position(loc[i]) - w.position(loc[j])));
  return best;
}

// The fine levels (PolishRequest::finest, issue 14 speed) run the wide phase as before and then
// only finest_local local iterations; coarse levels keep their multiplied count. Either way the
// points spread out of a random start.
TEST(PolishPoints, FineLevelsRunTheWidePhaseThenFinestLocalIterations) {
  const SurfaceMesh m = disk(64);
  const SurfaceWalker walker(m);
  ThreadPool pool(1);
  Rng rng(7);
  std::vector<SurfaceLocation> start(200);
  for (auto& l : start) {
    const double a = std::sqrt(rng.uniform()), b = rng.uniform();
    l = {uint32_t(rng.next() % 64), a * (1 - b), a * b};
  }
  PolishParams p;  // 12 iterations, a quarter wide, finest_local 4
  PolishRequest rq;
  rq.d_hex = hex_spacing(kPi, 200.0);
  const double before = min_distance(walker, start);
  struct Case {
    bool finest, coarse;
    int iterations;
  };
  for (const Case& c : {Case{false, false, 12}, Case{true, false, 3 + 4}, Case{true, true, 48}}) {
    rq.finest = c.finest;
    rq.coarse = c.coarse;
    std::vector<SurfaceLocation> loc = start;
    EXPECT_EQ(polish_points(walker, loc, {}, rq, p, pool).iterations, c.iterations);
    EXPECT_GT(min_distance(walker, loc), 0.5 * rq.d_hex) << "finest " << c.finest;
    EXPECT_GT(min_distance(walker, loc), 4 * before);
  }
  p.finest_local = -1;  // off: the fine level runs every iteration
  rq.finest = true;
  rq.coarse = false;
  std::vector<SurfaceLocation> loc = start;
  EXPECT_EQ(polish_points(walker, loc, {}, rq, p, pool).iterations, 12);
}

}  // namespace
}  // namespace stipple
