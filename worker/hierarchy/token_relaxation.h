#pragma once
// Sections 4.1-4.5 of the paper: tokens on the nodes of one patch graph, pushed apart by the
// repulsion of their neighbours (tokens and the points of coarser levels, which are fixed), moved
// synchronously to the free neighbour node that best follows the force, until the energy stops
// decreasing.
#include <cstdint>
#include <vector>

#include "geometry/vec3.h"
#include "hierarchy/parallel.h"
#include "hierarchy/patch_fusion.h"

namespace stipple {

struct TokenRelaxationParams {
  double rep_radius = 0;      // repRadius = 1.128 sqrt(a / n); must be > 0
  int max_iterations = 15;    // the paper's cap
  int patience = 5;           // stop after this many iterations without a significant decrease
  double significant = 0.01;  // ... of at least this fraction of the initial energy
};

// Where the token rule runs (our policy; docs/ALGORITHM.md, "Where it runs"): the rule needs free
// nodes to move to, and the paper's graph n levels down.
struct RelaxationParams {
  double min_room = 4.0;     // levels with fewer free graph nodes per new token skip the rule
  bool every_level = false;  // relax every level regardless (the paper as written)
};

// True when a level of `tokens` new tokens at patch level h, whose graph (descend_levels below)
// has `free_nodes` nodes without a fixed point, runs the token rule.
inline bool relaxation_applies(const RelaxationParams& p, int patch_level, int descend_levels,
                               double free_nodes, int64_t tokens) {
  return p.every_level ||
         (patch_level - descend_levels >= 0 && free_nodes >= p.min_room * double(tokens));
}

struct TokenRelaxationResult {
  std::vector<uint32_t> token_node;  // final node of each token on the graph level
  std::vector<double> energy;        // total energy, [0] before the first iteration; size
                                     // iterations + 1 (energy = sum of |averaged force|)
  int iterations = 0;                // stops early when no token moved
  int64_t moves = 0;                 // displacements over all iterations
};

// Relaxes tokens on `graph` (nodes = patch centres, edges = patch adjacency).
// token_node: initial node of each token (several tokens may share a node; they are never moved
// onto an occupied node). fixed: positions of the already fixed points (they repel and never
// move); node_blocked[i] != 0 marks nodes holding a fixed point (no token may move there).
// The force on a token is the paper's (repRadius - |d|) d/|d| averaged over all tokens and fixed
// points within repRadius (found with a grid, not by the ascendant walk; the set is the same
// "neighbourhood", found exactly). Deterministic for any pool size.
TokenRelaxationResult relax_tokens(const PatchLevel& graph, std::vector<uint32_t> token_node,
                                   const std::vector<Vec3>& fixed,
                                   const std::vector<uint8_t>& node_blocked,
                                   const TokenRelaxationParams& p, ThreadPool& pool);

}  // namespace stipple
