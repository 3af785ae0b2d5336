#pragma once
// The greedy fusion of one patch level (patch_fusion.cpp), serial and in parallel rounds that give
// the serial result bit for bit. Internal to patch_fusion.cpp and its tests.
#include <algorithm>
#include <cstdint>
#include <vector>

#include "hierarchy/parallel.h"
#include "hierarchy/patch_fusion.h"

namespace stipple::fusion {

// Bounding box of a patch, in float: only compared, and half the memory of the random accesses
// that dominate fusion.
struct Box {
  float lo[3], hi[3];
  void add(const Box& o) {
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::min(lo[a], o.lo[a]);
      hi[a] = std::max(hi[a], o.hi[a]);
    }
  }
};

inline constexpr uint32_t kFree = UINT32_MAX;

// The greedy fusion of `cur` in the order `order` (area, ties by index): each free patch in turn
// seeds a group and takes up to fuse_count free neighbours (of the group, or of the seed alone
// unless grow_group), each the one whose box fused with the group's spans least (ties by index).
// Returns claim[p] = the seed of p's group (a seed is its own), the same for every thread count
// and for fuse_parallel and fuse_serial.
std::vector<uint32_t> fuse_serial(const PatchLevel& cur, const std::vector<Box>& box,
                                  const std::vector<uint32_t>& order,
                                  const PatchHierarchyParams& p);
// The same by rounds over windows of the order (deterministic reservations): every seed of a
// window computes its group on the state before the window, in parallel; a seed keeps its group
// unless an earlier seed of the window may have changed what it read, and then waits for the next
// round. docs/ALGORITHM.md "Parallel fusion" has the proof that this is the serial result.
std::vector<uint32_t> fuse_parallel(const PatchLevel& cur, const std::vector<Box>& box,
                                    const std::vector<uint32_t>& order,
                                    const PatchHierarchyParams& p, ThreadPool& pool);

}  // namespace stipple::fusion
