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

// Indices 0..n-1 ordered by keys[i] (ties by index). Keys and indices sort as separate arrays
// (24 bytes per element in all, with the caller's keys moved in; issue 14, memory).
inline std::vector<uint32_t> radix_order(std::vector<uint64_t> keys) {
  const size_t n = keys.size();
  std::vector<uint32_t> idx(n), idx2;
  std::vector<uint64_t> keys2;
  uint64_t any = 0, all = ~uint64_t(0);
  for (size_t i = 0; i < n; ++i) {
    idx[i] = uint32_t(i);
    any |= keys[i];
    all &= keys[i];
  }
  const uint64_t varying = any & ~all;  // bits that differ somewhere
  constexpr int kBits = 11;
  constexpr size_t kBuckets = size_t(1) << kBits;
  std::vector<uint32_t> count(kBuckets);
  for (int shift = 0; shift < 64; shift += kBits) {
    if (((varying >> shift) & (kBuckets - 1)) == 0) continue;  // this digit is the same for all
    idx2.resize(n);
    keys2.resize(n);
    std::fill(count.begin(), count.end(), 0u);
    for (uint64_t k : keys) ++count[(k >> shift) & (kBuckets - 1)];
    uint32_t sum = 0;
    for (auto& c : count) {
      const uint32_t t = c;
      c = sum;
      sum += t;
    }
    for (size_t i = 0; i < n; ++i) {
      const uint32_t at = count[(keys[i] >> shift) & (kBuckets - 1)]++;
      keys2[at] = keys[i];
      idx2[at] = idx[i];
    }
    keys.swap(keys2);
    idx.swap(idx2);
  }
  return idx;
}

// Non-negative doubles compare like their bit patterns.
inline uint64_t double_key(double v) {
  uint64_t k;
  std::memcpy(&k, &v, sizeof k);
  return v > 0 ? k : 0;
}

}  // namespace stipple
