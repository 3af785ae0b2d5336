#include "hierarchy/radix_sort.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <numeric>
#include <vector>

#include "hierarchy/random.h"

namespace stipple {
namespace {

// The reference: indices stably sorted by key (ties keep index order).
std::vector<uint32_t> stable_reference(const std::vector<uint64_t>& keys) {
  std::vector<uint32_t> idx(keys.size());
  std::iota(idx.begin(), idx.end(), 0u);
  std::stable_sort(idx.begin(), idx.end(),
                   [&](uint32_t a, uint32_t b) { return keys[a] < keys[b]; });
  return idx;
}

TEST(RadixOrder, MatchesAStableSortWithTiesInIndexOrder) {
  Rng rng(7);
  for (size_t n : {size_t(0), size_t(1), size_t(5), size_t(3000)}) {
    std::vector<uint64_t> wide(n), narrow(n), same_high(n);
    for (size_t i = 0; i < n; ++i) {
      wide[i] = rng.next();                                      // every digit varies
      narrow[i] = rng.below(17);                                 // many ties
      same_high[i] = (uint64_t(0xABC) << 40) | rng.below(5000);  // constant digits are skipped
    }
    for (const auto* keys : {&wide, &narrow, &same_high}) {
      const std::vector<uint32_t> want = stable_reference(*keys);
      EXPECT_EQ(radix_order(*keys), want) << n;
      std::vector<uint64_t> moved = *keys;
      EXPECT_EQ(radix_order(std::move(moved)), want) << n;
    }
  }
}

}  // namespace
}  // namespace stipple
