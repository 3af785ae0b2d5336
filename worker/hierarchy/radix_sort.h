#pragma once
// Stable LSD radix sort of 64-bit keys, for the engine's big orderings (patch areas, Morton
// codes): linear time, and equal keys keep their index order, so the result is the same as
// sorting (key, index) pairs.
#include <algorithm>
#include <cstdint>
#include <cstring>
#include <utility>
#include <vector>

namespace stipple {

// Indices 0..n-1 ordered by keys[i] (ties by index).
inline std::vector<uint32_t> radix_order(const std::vector<uint64_t>& keys) {
  const size_t n = keys.size();
  std::vector<std::pair<uint64_t, uint32_t>> a(n), b(n);
  uint64_t any = 0, all = ~uint64_t(0);
  for (size_t i = 0; i < n; ++i) {
    a[i] = {keys[i], uint32_t(i)};
    any |= keys[i];
    all &= keys[i];
  }
  const uint64_t varying = any & ~all;  // bits that differ somewhere
  constexpr int kBits = 11;
  constexpr size_t kBuckets = size_t(1) << kBits;
  std::vector<uint32_t> count(kBuckets);
  for (int shift = 0; shift < 64; shift += kBits) {
    if (((varying >> shift) & (kBuckets - 1)) == 0) continue;  // this digit is the same for all
    std::fill(count.begin(), count.end(), 0u);
    for (const auto& k : a) ++count[(k.first >> shift) & (kBuckets - 1)];
    uint32_t sum = 0;
    for (auto& c : count) {
      const uint32_t t = c;
      c = sum;
      sum += t;
    }
    for (const auto& k : a) b[count[(k.first >> shift) & (kBuckets - 1)]++] = k;
    a.swap(b);
  }
  std::vector<uint32_t> order(n);
  for (size_t i = 0; i < n; ++i) order[i] = a[i].second;
  return order;
}

// Non-negative doubles compare like their bit patterns.
inline uint64_t double_key(double v) {
  uint64_t k;
  std::memcpy(&k, &v, sizeof k);
  return v > 0 ? k : 0;
}

}  // namespace stipple
