#include "hierarchy/spacing.h"

#include <algorithm>
#include <cmath>

#include "errors/errors.h"
#include "geometry/vec3.h"
#include "hierarchy/spatial_hash.h"

namespace stipple {

SpacingReport measure_spacing(const std::vector<std::array<float, 3>>& positions,
                              const std::vector<int32_t>& level, double surface_area) {
  if (positions.size() != level.size())
    throw InvalidInput("measure_spacing: positions and levels differ in size");
  if (!(surface_area > 0)) throw InvalidInput("measure_spacing: surface area must be positive");
  for (size_t i = 1; i < level.size(); ++i)
    if (level[i] > level[i - 1])
      throw InvalidInput("measure_spacing: levels increase along the array at point " +
                         std::to_string(i));
  SpacingReport report;
  const size_t n_all = positions.size();
  std::vector<Vec3> pts(n_all);
  for (size_t i = 0; i < n_all; ++i) pts[i] = {positions[i][0], positions[i][1], positions[i][2]};
  SpatialHash grid;
  std::vector<std::pair<double, uint32_t>> nn;
  // Queries along a space-filling curve keep the grid buckets they touch in cache.
  double total_area_cell = std::sqrt(2.0 * surface_area / (std::sqrt(3.0) * double(n_all)));
  const std::vector<uint32_t> curve = spatial_order(pts, 2 * total_area_cell);
  std::vector<double> dist;
  size_t end = 0;
  while (end < n_all) {
    const int32_t L = level[end];
    while (end < n_all && level[end] == L) ++end;
    PrefixSpacing s;
    s.level = L;
    s.points = int64_t(end);
    if (end >= 2) {
      const double dh = std::sqrt(2.0 * surface_area / (std::sqrt(3.0) * double(end)));
      grid.build(pts.data(), end, 2 * dh);
      dist.resize(end);
      double sum = 0;
      size_t at = 0;
      for (uint32_t i : curve) {
        if (i >= end) continue;
        grid.nearest_hint(pts[i], i, 1, dh, nn);
        dist[at] = std::sqrt(nn[0].first);
        sum += dist[at];
        ++at;
      }
      const double mean = sum / double(end);
      double var = 0;
      for (double d : dist) var += (d - mean) * (d - mean);
      var /= double(end);
      std::sort(dist.begin(), dist.end());
      s.rho = dist.front() / dh;
      s.p1 = dist[size_t(0.01 * double(end - 1))] / dh;
      s.mean = mean / dh;
      s.cv = mean > 0 ? std::sqrt(var) / mean : 0.0;
    }
    report.prefixes.push_back(s);
  }
  return report;
}

}  // namespace stipple
