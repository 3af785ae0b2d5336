#include "hierarchy/spatial_hash.h"

#include <array>
#include <utility>

#include "hierarchy/parallel.h"
#include "hierarchy/radix_sort.h"

namespace stipple {
namespace {

uint64_t spread3(uint64_t v) {  // 21 bits -> every third bit
  v &= 0x1FFFFF;
  v = (v | v << 32) & 0x1F00000000FFFFull;
  v = (v | v << 16) & 0x1F0000FF0000FFull;
  v = (v | v << 8) & 0x100F00F00F00F00Full;
  v = (v | v << 4) & 0x10C30C30C30C30C3ull;
  v = (v | v << 2) & 0x1249249249249249ull;
  return v;
}

}  // namespace

std::vector<uint32_t> spatial_order(const std::vector<Vec3>& points, double cell) {
  const size_t n = points.size();
  Vec3 lo{1e300, 1e300, 1e300}, hi{-1e300, -1e300, -1e300};
  for (const Vec3& p : points) {
    lo = {std::min(lo.x, p.x), std::min(lo.y, p.y), std::min(lo.z, p.z)};
    hi = {std::max(hi.x, p.x), std::max(hi.y, p.y), std::max(hi.z, p.z)};
  }
  const double extent = n ? std::max({hi.x - lo.x, hi.y - lo.y, hi.z - lo.z}) : 0.0;
  double c = std::max(cell, extent / double(1 << 20));
  if (!(c > 0)) c = 1;
  std::vector<uint64_t> key(n);
  for (size_t i = 0; i < n; ++i) {
    const Vec3 d = (points[i] - lo) / c;
    key[i] = spread3(uint64_t(d.x)) | spread3(uint64_t(d.y)) << 1 | spread3(uint64_t(d.z)) << 2;
  }
  return radix_order(std::move(key));
}

namespace {

constexpr int64_t kBuildChunk = 16384;  // points per parallel chunk (fixed: not per thread count)

// f(begin, end, chunk) over [0, n) in fixed chunks: on the pool when there is one.
template <class F>
void chunks(ThreadPool* pool, size_t n, F&& f) {
  if (pool) {
    pool->parallel_for(int64_t(n), kBuildChunk, f);
  } else {
    for (int64_t c = 0; c < ThreadPool::num_chunks(int64_t(n), kBuildChunk); ++c)
      f(c * kBuildChunk, std::min(int64_t(n), (c + 1) * kBuildChunk), c);
  }
}

}  // namespace

void SpatialHash::build(const Vec3* points, size_t n, double cell, ThreadPool* pool) {
  // Centre the grid on the points and keep cell coordinates within +-2^20. Min and max are exact,
  // so per-chunk boxes joined in any order give the serial box.
  const size_t nc = size_t(ThreadPool::num_chunks(int64_t(n), kBuildChunk));
  std::vector<std::array<Vec3, 2>> box(nc,
                                       {Vec3{1e300, 1e300, 1e300}, Vec3{-1e300, -1e300, -1e300}});
  chunks(pool, n, [&](int64_t b, int64_t e, int64_t c) {
    Vec3 &lo = box[size_t(c)][0], &hi = box[size_t(c)][1];
    for (int64_t i = b; i < e; ++i) {
      lo = {std::min(lo.x, points[i].x), std::min(lo.y, points[i].y), std::min(lo.z, points[i].z)};
      hi = {std::max(hi.x, points[i].x), std::max(hi.y, points[i].y), std::max(hi.z, points[i].z)};
    }
  });
  Vec3 lo{1e300, 1e300, 1e300}, hi{-1e300, -1e300, -1e300};
  for (const auto& [l, h] : box) {
    lo = {std::min(lo.x, l.x), std::min(lo.y, l.y), std::min(lo.z, l.z)};
    hi = {std::max(hi.x, h.x), std::max(hi.y, h.y), std::max(hi.z, h.z)};
  }
  const double extent = n ? std::max({hi.x - lo.x, hi.y - lo.y, hi.z - lo.z}) : 0.0;
  cell_ = std::max(cell, extent / double(1 << 19));
  if (!(cell_ > 0)) cell_ = 1;
  inv_cell_ = 1.0 / cell_;
  origin_ = n ? std::min({lo.x, lo.y, lo.z}) : 0.0;
  size_t m = 64;
  while (m < 2 * n) m <<= 1;
  mask_ = m - 1;
  start_.assign(m + 1, 0);
  index_.resize(n);
  pos_.resize(n);
  key_.resize(n);
  auto& b = tmp_bucket_;
  auto& keys = tmp_key_;
  b.resize(n);
  keys.resize(n);
  std::vector<std::array<int64_t, 6>> range(
      nc, {INT64_MAX, INT64_MAX, INT64_MAX, INT64_MIN, INT64_MIN, INT64_MIN});
  chunks(pool, n, [&](int64_t b0, int64_t e0, int64_t ch) {
    auto& r = range[size_t(ch)];
    for (int64_t i = b0; i < e0; ++i) {
      const int64_t c[3] = {coord(points[i].x), coord(points[i].y), coord(points[i].z)};
      for (int a = 0; a < 3; ++a) {
        r[a] = std::min(r[a], c[a]);
        r[3 + a] = std::max(r[3 + a], c[a]);
      }
      keys[i] = pack(c[0], c[1], c[2]);
      b[i] = bucket(keys[i]);
    }
  });
  for (int a = 0; a < 3; ++a) {
    lo_[a] = INT64_MAX;
    hi_[a] = INT64_MIN;
    for (const auto& r : range) {
      lo_[a] = std::min(lo_[a], r[a]);
      hi_[a] = std::max(hi_[a], r[3 + a]);
    }
  }
  for (size_t i = 0; i < n; ++i) ++start_[b[i] + 1];
  for (size_t i = 0; i < m; ++i) start_[i + 1] += start_[i];
  for (size_t i = 0; i < n; ++i) {
    const uint32_t at = start_[b[i]]++;
    index_[at] = uint32_t(i);
    pos_[at] = points[i];
    key_[at] = keys[i];
  }
  // start_[b] now holds the end of bucket b; shift back.
  for (size_t i = m; i > 0; --i) start_[i] = start_[i - 1];
  start_[0] = 0;
}

void SpatialHash::nearest(const Vec3& q, uint32_t exclude, int k,
                          std::vector<std::pair<double, uint32_t>>& out) const {
  out.clear();
  if (index_.empty() || k <= 0) return;
  const int64_t c[3] = {coord(q.x), coord(q.y), coord(q.z)};
  // Largest shell that can still hold points.
  int64_t max_shell = 0;
  for (int a = 0; a < 3; ++a)
    max_shell = std::max({max_shell, std::abs(c[a] - lo_[a]), std::abs(hi_[a] - c[a])});
  auto consider = [&](uint32_t i) {
    const uint32_t id = index_[i];
    if (id == exclude) return;
    const double d2 = sqnorm(pos_[i] - q);
    std::pair<double, uint32_t> e{d2, id};
    if (int(out.size()) == k && !(e < out.back())) return;
    auto it = std::lower_bound(out.begin(), out.end(), e);
    out.insert(it, e);
    if (int(out.size()) > k) out.pop_back();
  };
  auto visit = [&](int64_t x, int64_t y, int64_t z) {
    const uint64_t key = pack(x, y, z);
    const uint32_t b = bucket(key);
    for (uint32_t i = start_[b]; i < start_[b + 1]; ++i)
      if (key_[i] == key) consider(i);
  };
  for (int64_t s = 0; s <= max_shell; ++s) {
    for (int64_t x = c[0] - s; x <= c[0] + s; ++x)
      for (int64_t y = c[1] - s; y <= c[1] + s; ++y) {
        const bool side = x == c[0] - s || x == c[0] + s || y == c[1] - s || y == c[1] + s;
        if (side || s == 0) {
          for (int64_t z = c[2] - s; z <= c[2] + s; ++z) visit(x, y, z);
        } else {  // inside the shell's x-y square only the two z faces belong to it
          visit(x, y, c[2] - s);
          visit(x, y, c[2] + s);
        }
      }
    if (int(out.size()) == k) {
      const double bound = double(s) * cell_;
      if (out.back().first <= bound * bound) break;
    }
  }
}

}  // namespace stipple
