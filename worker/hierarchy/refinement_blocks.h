#pragma once
// Refinement blocks (issue 13, deep zoom in the browser): the finer levels on demand of
// refinement.h cut into addressable pieces that a server can compute one at a time and a viewer
// can fetch by visibility (proto/hierarchy-format.md, "Refinement blocks").
//
// A block is (level k, x, y, z): the box of the refinement octree at depth
// block_depth(k) = max(0, depth1 + k - 1 - kBlockDepthOffset) with integer coordinates x, y, z,
// holding the level-k points of the (up to 8^3) level-k cells inside it. Its points are exactly
// the level-k points that build_refinement gives there for any view (a point is a function of
// (seed, level, its cell's 3x3x3 block) only), so a viewer that merges blocks draws what
// `stipple render` draws.
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "format/hierarchy.h"
#include "format/triangle_mesh.h"
#include "hierarchy/refinement.h"

namespace stipple {

// Blocks are this many octree levels above their level's cells (8^3 cells: ~2K-16K points).
inline constexpr int kBlockDepthOffset = 3;

// The refinement's octree and levels for one hierarchy on its mesh.
struct RefinementGrid {
  std::array<double, 3> origin{};    // the octree cube's lowest corner
  double side = 0;                   // the cube's side
  int depth1 = 0;                    // octree depth of level-1 cells
  int max_levels = 0;                // levels a block may have: 1 .. max_levels
  std::vector<double> level_radius;  // rho_k, index k - 1
  // The level-1 blocks that meet the mesh (x, y, z at block_depth(1)), ascending.
  std::vector<std::array<int64_t, 3>> level1_blocks;
};

struct RefinementBlock {
  int level = 1;
  int64_t x = 0, y = 0, z = 0;
};

int block_depth(const RefinementGrid& grid, int level);
// The block's box [lo, hi).
void block_box(const RefinementGrid& grid, const RefinementBlock& b, std::array<double, 3>& lo,
               std::array<double, 3>& hi);
// "k-x-y-z" (decimal, no signs or leading zeros) -> block; false for anything else.
bool parse_block_id(const std::string& id, RefinementBlock& out);
std::string block_id(const RefinementBlock& b);
// Empty when the block lies in the grid, else the problem ("level 9 is beyond ...").
std::string block_problem(const RefinementGrid& grid, const RefinementBlock& b);

// Throws InvalidInput when the hierarchy or the mesh is empty.
RefinementGrid refinement_grid(const PointHierarchy& hierarchy, const TriangleMesh& mesh,
                               const RefinementParams& params = {});

struct RefinementBlockResult {
  PointHierarchy points;     // the block's level-k points (level -k), refinement order
  bool capped = false;       // params.max_points stopped the build: `points` is empty then
  int64_t built_points = 0;  // refinement points built for it (coarser levels included)
  double seconds = 0;
};

// The points of one block. `input.wanted` is ignored (the block decides). InvalidInput when the
// block is outside the grid (block_problem) or the inputs are empty.
RefinementBlockResult build_refinement_block(const RefinementInput& input,
                                             const RefinementBlock& block,
                                             const RefinementParams& params = {});

}  // namespace stipple
