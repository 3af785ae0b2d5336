#include "hierarchy/spacing.h"

#include <algorithm>
#include <cmath>

#include "errors/errors.h"
#include "geometry/vec3.h"
#include "hierarchy/parallel.h"
#include "hierarchy/spatial_hash.h"

namespace stipple {
namespace {

constexpr int64_t kChunk = 4096;

}  // namespace

SpacingReport measure_spacing(const std::vector<std::array<float, 3>>& positions,
                              const std::vector<int32_t>& level, double surface_area, int threads) {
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
  ThreadPool pool(threads);
  std::vector<double> dist_at(n_all);
  // Queries along a space-filling curve keep the grid buckets they touch in cache.
  const double total_area_cell = hex_spacing(surface_area, double(n_all));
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
      const double dh = hex_spacing(surface_area, double(end));
      grid.build(pts.data(), end, 2 * dh);
      dist.resize(end);
      // Each chunk of the curve writes its own slots and its own partial sum; the partial sums
      // are added in chunk order, so the result does not depend on the thread count.
      const int64_t chunks = ThreadPool::num_chunks(int64_t(n_all), kChunk);
      std::vector<double> part(size_t(std::max<int64_t>(chunks, 1)), 0.0);
      pool.parallel_for(int64_t(n_all), kChunk, [&](int64_t b, int64_t e, int64_t c) {
        std::vector<std::pair<double, uint32_t>> nn;
        double s_local = 0;
        for (int64_t k = b; k < e; ++k) {
          const uint32_t i = curve[size_t(k)];
          if (i >= end) {
            dist_at[size_t(k)] = -1;
            continue;
          }
          grid.nearest_hint(pts[i], i, 1, dh, nn);
          dist_at[size_t(k)] = std::sqrt(nn[0].first);
          s_local += dist_at[size_t(k)];
        }
        part[size_t(c)] = s_local;
      });
      double sum = 0;
      for (double v : part) sum += v;
      size_t at = 0;
      for (double d : dist_at)
        if (d >= 0) dist[at++] = d;
      const double mean = sum / double(end);
      double var = 0;
      for (double d : dist) var += (d - mean) * (d - mean);
      var /= double(end);
      s.rho = *std::min_element(dist.begin(), dist.end()) / dh;
      const auto p1 = dist.begin() + long(0.01 * double(end - 1));
      std::nth_element(dist.begin(), p1, dist.end());
      s.p1 = *p1 / dh;
      s.mean = mean / dh;
      s.cv = mean > 0 ? std::sqrt(var) / mean : 0.0;
    }
    report.prefixes.push_back(s);
  }
  return report;
}

}  // namespace stipple
