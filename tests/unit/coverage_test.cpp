#include "hierarchy/coverage.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "errors/errors.h"
#include "mesh_generators.h"

namespace stipple {
namespace {

// A hexagonal lattice of spacing s over [lo, hi]^2 (z = 0), offset by (off, off): every point of
// the plane inside it is within s / sqrt(3) of a lattice point.
std::vector<std::array<float, 3>> hex_lattice(double s, double lo, double hi, double off) {
  std::vector<std::array<float, 3>> pts;
  const double h = s * std::sqrt(3.0) / 2;
  for (int j = 0; lo + off + j * h <= hi + 1e-9; ++j)
    for (int i = 0; lo + off + (i + 0.5 * (j % 2)) * s <= hi + 1e-9; ++i)
      pts.push_back({float(lo + off + (i + 0.5 * (j % 2)) * s), float(lo + off + j * h), 0.0f});
  return pts;
}

TEST(Coverage, HexagonalLatticeHoleIsItsCircumradius) {
  const TriangleMesh square = test::make_grid(1.0, 8);
  // The lattice reaches a row beyond the square, so no border gap: the hole is s / sqrt(3), and
  // d_hex (from the ~8% more points than the square holds) 0.96 s: 0.60 d_hex.
  const auto pts = hex_lattice(0.02, -0.02, 1.02, 0);
  const std::vector<int32_t> level(pts.size(), 0);
  const CoverageReport r = measure_coverage(pts, level, square);
  ASSERT_EQ(r.prefixes.size(), 1u);
  EXPECT_GT(r.prefixes[0].hole, 0.52);
  EXPECT_LT(r.prefixes[0].hole, 0.64);
  EXPECT_EQ(r.boundary_edges, 32);
}

TEST(Coverage, MissingPatchOfPointsShowsAsAHole) {
  const TriangleMesh square = test::make_grid(1.0, 8);
  auto pts = hex_lattice(0.02, 0, 1, 0.005);
  std::vector<std::array<float, 3>> holed;
  for (const auto& p : pts)
    if (std::hypot(p[0] - 0.5, p[1] - 0.5) > 0.1) holed.push_back(p);
  const std::vector<int32_t> level(holed.size(), 0);
  const CoverageReport r = measure_coverage(holed, level, square);
  const double dh = std::sqrt(2.0 / (std::sqrt(3.0) * double(holed.size())));
  EXPECT_NEAR(r.prefixes[0].hole * dh, 0.1, 0.012);  // the probe nearest the centre
}

TEST(Coverage, PointsPiledOnTheBorderMakeADenseBand) {
  const TriangleMesh square = test::make_grid(1.0, 8);
  // Lattice rows kept 0.005 (~0.25 d_hex) off the edges: nothing in the 0.1 d_hex band.
  auto even = hex_lattice(0.02, 0, 1, 0.005);
  const std::vector<int32_t> level(even.size(), 0);
  const double lattice_band = measure_coverage(even, level, square).prefixes[0].band_density;
  EXPECT_LT(lattice_band, 0.3);
  auto piled = even;
  for (int k = 0; k < 400; ++k) piled.push_back({float((k + 0.5) / 400), 0.0f, 0.0f});
  const std::vector<int32_t> level2(piled.size(), 0);
  const CoverageReport r = measure_coverage(piled, level2, square);
  EXPECT_GT(r.prefixes[0].band_density, 2.0);
  EXPECT_GE(r.prefixes[0].band_points, 400);
}

TEST(Coverage, ClosedMeshHasNoBandFigure) {
  const TriangleMesh sphere = test::make_icosphere(3);
  std::vector<std::array<float, 3>> pts;
  for (const auto& p : sphere.positions) pts.push_back(p);
  std::vector<int32_t> level(pts.size(), 0);
  for (size_t i = 0; i < 42; ++i) level[i] = 1;  // a coarser prefix first
  const CoverageReport r = measure_coverage(pts, level, sphere);
  ASSERT_EQ(r.prefixes.size(), 2u);
  EXPECT_EQ(r.boundary_edges, 0);
  for (const auto& c : r.prefixes) EXPECT_EQ(c.band_density, -1);
  EXPECT_EQ(r.prefixes[0].points, 42);
  EXPECT_GT(r.prefixes[0].hole, 0.5);
}

TEST(Coverage, RejectsLevelsOutOfPrefixOrder) {
  const TriangleMesh square = test::make_grid(1.0, 2);
  const std::vector<std::array<float, 3>> pts = {{0, 0, 0}, {1, 1, 0}};
  EXPECT_THROW(measure_coverage(pts, {0, 1}, square), InvalidInput);
  EXPECT_THROW(measure_coverage(pts, {0}, square), InvalidInput);
}

}  // namespace
}  // namespace stipple
