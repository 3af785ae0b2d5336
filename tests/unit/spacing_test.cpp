#include "hierarchy/spacing.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "errors/errors.h"

namespace stipple {
namespace {

// Hexagonal lattice of spacing s on a plane: each point's Voronoi cell has area (sqrt(3)/2) s^2,
// so with A = n (sqrt(3)/2) s^2 the lattice spacing is exactly d_hex.
TEST(Spacing, HexagonalLatticeHasAllRatiosOneAndZeroCv) {
  const double s = 0.1;
  std::vector<std::array<float, 3>> pts;
  for (int j = 0; j < 60; ++j)
    for (int i = 0; i < 60; ++i)
      pts.push_back({float(s * (i + 0.5 * (j % 2))), float(s * j * std::sqrt(3.0) / 2), 1.0f});
  const double area = double(pts.size()) * std::sqrt(3.0) / 2 * s * s;
  const SpacingReport r = measure_spacing(pts, std::vector<int32_t>(pts.size(), 0), area);
  ASSERT_EQ(r.prefixes.size(), 1u);
  const PrefixSpacing& p = r.prefixes[0];
  EXPECT_EQ(p.points, 3600);
  EXPECT_NEAR(p.rho, 1.0, 1e-5);
  EXPECT_NEAR(p.p1, 1.0, 1e-5);
  EXPECT_NEAR(p.mean, 1.0, 1e-5);
  EXPECT_NEAR(p.cv, 0.0, 1e-5);
}

// Uniform random points: nearest-neighbour distances are Rayleigh distributed, mean
// 0.5 sqrt(A/n) = 0.465 d_hex and CV sqrt(4/pi - 1) = 0.523 (a little more mean at the border).
TEST(Spacing, UniformRandomPointsHaveCvAboutHalf) {
  std::mt19937_64 rng(3);
  std::vector<std::array<float, 3>> pts(40000);
  for (auto& p : pts)
    p = {float(double(rng() >> 11) * 0x1.0p-53), float(double(rng() >> 11) * 0x1.0p-53), 0.0f};
  const SpacingReport r = measure_spacing(pts, std::vector<int32_t>(pts.size(), 0), 1.0);
  EXPECT_NEAR(r.prefixes[0].cv, 0.523, 0.02);
  EXPECT_NEAR(r.prefixes[0].mean, 0.465, 0.015);
  EXPECT_LT(r.prefixes[0].p1, 0.15);
}

TEST(Spacing, MatchesBruteForceOnEveryPrefix) {
  std::mt19937_64 rng(5);
  const int n = 700;
  std::vector<std::array<float, 3>> pts(n);
  for (auto& p : pts)
    for (auto& c : p) c = float(double(rng() >> 11) * 0x1.0p-53 * 10.0);
  std::vector<int32_t> level(n);
  for (int i = 0; i < n; ++i) level[i] = i < 10 ? 3 : i < 60 ? 2 : i < 250 ? 1 : 0;
  const double area = 123.0;
  const SpacingReport r = measure_spacing(pts, level, area);
  ASSERT_EQ(r.prefixes.size(), 4u);
  const int ends[4] = {10, 60, 250, 700};
  for (int k = 0; k < 4; ++k) {
    const int m = ends[k];
    EXPECT_EQ(r.prefixes[k].level, 3 - k);
    EXPECT_EQ(r.prefixes[k].points, m);
    std::vector<double> d(m, 1e300);
    for (int i = 0; i < m; ++i)
      for (int j = 0; j < m; ++j) {
        if (i == j) continue;
        double s = 0;
        for (int a = 0; a < 3; ++a) {
          const double t = double(pts[i][a]) - double(pts[j][a]);
          s += t * t;
        }
        d[i] = std::min(d[i], std::sqrt(s));
      }
    const double dh = std::sqrt(2 * area / (std::sqrt(3.0) * m));
    double mn = 1e300, sum = 0;
    for (double x : d) {
      mn = std::min(mn, x);
      sum += x;
    }
    EXPECT_NEAR(r.prefixes[k].rho, mn / dh, 1e-9);
    EXPECT_NEAR(r.prefixes[k].mean, sum / m / dh, 1e-9);
  }
}

TEST(Spacing, SinglePointPrefixReportsZeros) {
  std::vector<std::array<float, 3>> pts = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  const SpacingReport r = measure_spacing(pts, {1, 0, 0}, 1.0);
  ASSERT_EQ(r.prefixes.size(), 2u);
  EXPECT_EQ(r.prefixes[0].points, 1);
  EXPECT_EQ(r.prefixes[0].rho, 0);
  EXPECT_EQ(r.prefixes[1].points, 3);
  EXPECT_GT(r.prefixes[1].rho, 0);
}

TEST(Spacing, RejectsIncreasingLevelsMismatchedSizesAndZeroArea) {
  std::vector<std::array<float, 3>> pts = {{0, 0, 0}, {1, 0, 0}};
  EXPECT_THROW(measure_spacing(pts, {0, 1}, 1.0), InvalidInput);
  EXPECT_THROW(measure_spacing(pts, {0}, 1.0), InvalidInput);
  EXPECT_THROW(measure_spacing(pts, {0, 0}, 0.0), InvalidInput);
}

}  // namespace
}  // namespace stipple
