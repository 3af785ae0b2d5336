#pragma once
// Section 4.1 of the paper: where a point level's new tokens start. The tokens are shared out
// top-down through the patch hierarchy by free area (every region gets its share +-1), each on a
// random free descendant of its patch on the graph level (the paper's n levels down), never on a
// node holding a fixed point. See docs/ALGORITHM.md ("4.1 Token distribution").
#include <cstdint>
#include <vector>

#include "hierarchy/parallel.h"
#include "hierarchy/patch_fusion.h"

namespace stipple {

struct PlacementParams {
  // The paper's n: tokens of patch level h start (and relax) on patch level max(0, h - n).
  int descend_levels = 3;
};

// The patch level whose graph the tokens of patch level h use (h - n, clamped to 0).
inline int graph_level_for(int patch_level, const PlacementParams& p) {
  const int n = p.descend_levels > 0 ? p.descend_levels : 0;
  return patch_level - n > 0 ? patch_level - n : 0;
}

// The patches that already hold a fixed point, on the level being placed and on its graph level.
struct OccupiedPatches {
  std::vector<uint8_t> patch;  // per patch of level h
  std::vector<uint8_t> node;   // per node (patch) of graph level g
};

// fixed_triangles: the working-mesh triangle (level-0 patch) of every fixed point.
// Preconditions: 0 <= g <= h < patches.levels.size(), triangle indices in range.
OccupiedPatches occupied_patches(const PatchHierarchy& patches,
                                 const std::vector<uint32_t>& fixed_triangles, int h, int g);

// One level's placement request.
struct PlacementRequest {
  int patch_level = 0;      // h: the patch level the point level stands for
  int graph_level = 0;      // g = graph_level_for(h)
  int64_t tokens = 0;       // new tokens of the level, >= 0
  uint64_t order_seed = 0;  // stratification offsets
  uint64_t place_seed = 0;  // choice of descendants
  double order_cell = 0;    // cell of the space-filling curve that numbers the tokens, > 0
  // Top-level patches that get no token (parts whose share of the prefix is below one point;
  // null or empty: none). Ignored when it would exclude every top-level patch.
  const std::vector<uint8_t>* excluded_top = nullptr;
};

struct PlacementResult {
  std::vector<uint32_t> token_node;  // node on the graph level of each token, along a Morton curve
};

// Shares the tokens out by the area of the free level-h patches (systematic sampling with a random
// offset at every level, so the shares sum exactly), one token per selected patch (more only where
// a region has fewer free patches than its share), each on a distinct random free descendant on
// the graph level (any descendant when none is free). Parallel over patches, each with its own
// random stream: the result does not depend on the pool size.
PlacementResult place_tokens(const PatchHierarchy& patches, const OccupiedPatches& occupied,
                             const PlacementRequest& rq, ThreadPool& pool);

}  // namespace stipple
