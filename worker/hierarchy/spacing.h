#pragma once
// The spacing measure of a point hierarchy, per level prefix: what stats.json, the tests and the
// benchmarks report.
#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

namespace stipple {

// d_hex: the spacing of n points on a hexagonal lattice covering area A, sqrt(2A / (sqrt(3) n));
// 0 when n <= 0. Every spacing ratio and every radius scaled "in units of d_hex" uses this one.
inline double hex_spacing(double area, double n) {
  return n > 0 ? std::sqrt(2.0 * area / (std::sqrt(3.0) * n)) : 0.0;
}

// For the prefix of all points with level >= `level`: n = points, A = surface area,
// d_hex = sqrt(2A / (sqrt(3) n)) (the spacing of a hexagonal lattice of that density);
// rho = min nearest-neighbour distance / d_hex, p1 = 1st percentile of the NN distances / d_hex,
// mean = mean NN distance / d_hex, cv = standard deviation / mean of the NN distances.
// A prefix of one point has all four at 0.
struct PrefixSpacing {
  int level = 0;
  int64_t points = 0;
  double rho = 0, p1 = 0, mean = 0, cv = 0;
};

struct SpacingReport {
  std::vector<PrefixSpacing> prefixes;  // coarsest prefix first
};

// positions in prefix order with their levels (non-increasing along the array). Exact nearest
// neighbours (hashed grid, ring search), O(n) per prefix.
// threads: 0 = all cores; the result is the same for any count.
// Throws InvalidInput if the sizes differ, levels increase along the array, or surface_area <= 0.
SpacingReport measure_spacing(const std::vector<std::array<float, 3>>& positions,
                              const std::vector<int32_t>& level, double surface_area,
                              int threads = 0);

}  // namespace stipple
