// The open boundaries' walls of the polish (worker/hierarchy/polish.*): the nearest wall is found
// exactly, and fast at any radius, also on a rim cut into many short edges.
#include "hierarchy/polish.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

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

}  // namespace
}  // namespace stipple
