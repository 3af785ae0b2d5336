#include "hierarchy/point_radii.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include "hierarchy/spatial_hash.h"

namespace stipple {
namespace {
constexpr int64_t kChunk = 2048;
}  // namespace

void assign_radii(const std::vector<Vec3>& positions, size_t first, double d_hex,
                  const RadiusParams& p, std::vector<double>& radius, ThreadPool& pool) {
  SpatialHash grid;
  grid.build(positions, 3 * d_hex);
  radius.resize(positions.size());
  const int kn = std::max(1, p.neighbours);
  pool.parallel_for(int64_t(positions.size() - first), kChunk, [&](int64_t b, int64_t e, int64_t) {
    std::vector<std::pair<double, uint32_t>> nn;
    for (int64_t i = b; i < e; ++i) {
      const size_t id = first + size_t(i);
      grid.nearest_hint(positions[id], uint32_t(id), kn, 1.5 * d_hex, nn);
      double s = 0;
      for (const auto& [d2, q] : nn) s += std::sqrt(d2);
      radius[id] = nn.empty() ? 2 * d_hex : s / double(nn.size());
    }
  });
}

OrderResult order_points(const std::vector<int32_t>& level, const std::vector<double>& radius) {
  const size_t n = level.size();
  // Each level is a contiguous run of the fixing order: sort inside runs.
  std::vector<std::pair<double, uint32_t>> key(n);
  for (size_t i = 0; i < n; ++i) key[i] = {-radius[i], uint32_t(i)};
  for (size_t b = 0; b < n;) {
    size_t e = b;
    while (e < n && level[e] == level[b]) ++e;
    std::sort(key.begin() + long(b), key.begin() + long(e));
    b = e;
  }
  OrderResult r;
  r.order.resize(n);
  r.radius.resize(n);
  float prev = INFINITY;
  for (size_t i = 0; i < n; ++i) {
    const uint32_t s = key[i].second;
    r.order[i] = s;
    const float rad = std::min(prev, float(radius[s]));
    r.clamped += rad < float(radius[s]);
    r.radius[i] = rad;
    prev = rad;
  }
  return r;
}

PointHierarchy gather_in_order(const PointHierarchy& mapped, const std::vector<int32_t>& level,
                               const OrderResult& order) {
  const size_t n = order.order.size();
  PointHierarchy out;
  out.resize(n);
  for (size_t i = 0; i < n; ++i) {
    const uint32_t s = order.order[i];
    out.position[i] = mapped.position[s];
    out.normal[i] = mapped.normal[s];
    out.uv[i] = mapped.uv[s];
    out.face[i] = mapped.face[s];
    out.level[i] = level[s];
    out.radius[i] = order.radius[i];
  }
  return out;
}

}  // namespace stipple
