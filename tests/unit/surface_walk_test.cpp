// The walker (hierarchy/surface_walk): a move across a sharp crease goes on into the next face at
// full length (issue 14: points pushed outward used to stop on 90-degree creases and collect in
// rows there); across a gentle fold the rest of the move is projected as before.
#include <gtest/gtest.h>

#include <cmath>

#include "hierarchy/surface_walk.h"

namespace stipple {
namespace {

// Two triangles sharing the edge (0,0,0)-(0,1,0): the first in the plane z = 0 (x <= 0), the
// second folded down by `fold_degrees` about that edge.
SurfaceMesh folded(double fold_degrees) {
  const double a = fold_degrees * M_PI / 180;
  SurfaceMesh m;
  m.positions = {{0, 0, 0}, {0, 1, 0}, {-1, 0.5, 0}, {std::cos(a), 0.5, -std::sin(a)}};
  m.triangles = {{0, 1, 2}, {1, 0, 3}};
  m.input_face = {0, 1};
  m.corner_uv.resize(2);
  return m;
}

// From (-0.2, 0.5, 0) on the flat triangle, 0.5 towards +x: the edge is reached after 0.2.
Vec3 walk_across(const SurfaceMesh& m) {
  const SurfaceWalker w(m);
  const SurfaceLocation start{w.internal(0), 0.4, 0.2};  // (-0.2, 0.5, 0)
  const Vec3 p = w.position(start);
  EXPECT_NEAR(p.x, -0.2, 1e-12);
  EXPECT_NEAR(p.y, 0.5, 1e-12);
  const SurfaceLocation end = w.move(start, Vec3{0.5, 0, 0});
  EXPECT_EQ(w.external(end.tri), 1u);
  return w.position(end);
}

TEST(SurfaceWalk, AMoveAcrossARightAngledCreaseGoesOnAtFullLength) {
  const Vec3 q = walk_across(folded(90));
  // Projected onto the second plane, the rest (0.3 along +x) would vanish: the point would stop on
  // the crease at z = 0. Turned into the plane it goes 0.3 down.
  EXPECT_NEAR(q.x, 0, 1e-6);
  EXPECT_NEAR(q.y, 0.5, 1e-6);
  EXPECT_NEAR(q.z, -0.3, 1e-6);
}

TEST(SurfaceWalk, AMoveAcrossAGentleFoldIsProjectedAsBefore) {
  const Vec3 q = walk_across(folded(30));
  // The rest 0.3 projected onto the folded plane: 0.3 cos 30 along it.
  const double along = 0.3 * std::cos(M_PI / 6);
  EXPECT_NEAR(q.x, along * std::cos(M_PI / 6), 1e-6);
  EXPECT_NEAR(q.y, 0.5, 1e-6);
  EXPECT_NEAR(q.z, -along * std::sin(M_PI / 6), 1e-6);
}

}  // namespace
}  // namespace stipple
