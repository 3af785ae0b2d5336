#pragma once
// A uniform grid hashed into a flat table (counting sort, O(n) build): the neighbour search of the
// relaxation, the polish and the spacing measure. Cells that collide in the table share a bucket;
// callers filter by distance, so results are exact. Iteration order is deterministic (item order
// inside a bucket is input order).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <utility>
#include <vector>

#include "geometry/vec3.h"

namespace stipple {

// A permutation of the points sorted along a Morton curve of cells of size `cell` (ties by index):
// processing points in this order keeps the grid buckets a query touches in cache.
std::vector<uint32_t> spatial_order(const std::vector<Vec3>& points, double cell);

class ThreadPool;

class SpatialHash {
 public:
  // cell > 0. Points are copied (in bucket order) for cache-friendly queries. With a pool, the
  // bounding box and the cell keys are computed in parallel; the table is the same either way.
  void build(const Vec3* points, size_t n, double cell, ThreadPool* pool = nullptr);
  void build(const std::vector<Vec3>& points, double cell, ThreadPool* pool = nullptr) {
    build(points.data(), points.size(), cell, pool);
  }

  size_t size() const { return index_.size(); }
  double cell() const { return cell_; }

  // f(index, squared distance) for every point within r of q (r <= cell keeps it to 27 cells).
  template <class F>
  void for_each_within(const Vec3& q, double r, F&& f) const {
    if (index_.empty()) return;
    const double r2 = r * r;
    const int64_t x0 = coord(q.x - r), x1 = coord(q.x + r);
    const int64_t y0 = coord(q.y - r), y1 = coord(q.y + r);
    const int64_t z0 = coord(q.z - r), z1 = coord(q.z + r);
    const uint64_t* keys = key_.data();
    const Vec3* pos = pos_.data();
    const uint32_t* index = index_.data();
    for (int64_t x = x0; x <= x1; ++x) {
      for (int64_t y = y0; y <= y1; ++y) {
        for (int64_t z = z0; z <= z1; ++z) {
          const uint64_t key = pack(x, y, z);
          const uint32_t b = bucket(key), end = start_[b + 1];
          for (uint32_t i = start_[b]; i < end; ++i) {
            if (keys[i] != key) continue;  // another cell sharing the bucket
            const double d2 = sqnorm(pos[i] - q);
            if (d2 <= r2) f(index[i], d2);
          }
        }
      }
    }
  }

  // The k nearest points to q other than `exclude` (pass UINT32_MAX for none), nearest first, as
  // (squared distance, index); ties broken by index. Exact (ring search with a stop bound).
  void nearest(const Vec3& q, uint32_t exclude, int k,
               std::vector<std::pair<double, uint32_t>>& out) const;

  // Same result as nearest(), faster when the k nearest usually lie within r (pick the cell at
  // least 2r so that this first try touches at most 8 cells); falls back to nearest() otherwise.
  void nearest_hint(const Vec3& q, uint32_t exclude, int k, double r,
                    std::vector<std::pair<double, uint32_t>>& out) const {
    out.clear();
    for_each_within(q, r, [&](uint32_t j, double d2) {
      if (j != exclude) out.push_back({d2, j});
    });
    if (int(out.size()) < k) return nearest(q, exclude, k, out);
    std::partial_sort(out.begin(), out.begin() + k, out.end());
    out.resize(size_t(k));
  }

 private:
  int64_t coord(double v) const { return int64_t(std::floor((v - origin_) * inv_cell_)); }
  // Cell coordinates stay within +-2^20 (build() widens the cell if needed), so 21 bits each.
  static uint64_t pack(int64_t x, int64_t y, int64_t z) {
    return (uint64_t(x) & 0x1FFFFF) | ((uint64_t(y) & 0x1FFFFF) << 21) |
           ((uint64_t(z) & 0x1FFFFF) << 42);
  }
  uint32_t bucket(uint64_t key) const {
    uint64_t h = key * 0x9E3779B185EBCA87ull;
    h ^= h >> 29;
    h *= 0xBF58476D1CE4E5B9ull;
    h ^= h >> 32;
    return uint32_t(h & mask_);
  }

  double cell_ = 1, inv_cell_ = 1, origin_ = 0;
  uint64_t mask_ = 0;
  int64_t lo_[3] = {0, 0, 0}, hi_[3] = {0, 0, 0};  // occupied cell range
  std::vector<uint32_t> start_;                    // mask_ + 2 entries
  std::vector<uint64_t> key_;                      // packed cell, bucket order
  std::vector<uint32_t> index_;                    // original index, bucket order
  std::vector<Vec3> pos_;                          // positions, bucket order
  std::vector<uint32_t> tmp_bucket_;               // build scratch, kept for its capacity
  std::vector<uint64_t> tmp_key_;
};

}  // namespace stipple
