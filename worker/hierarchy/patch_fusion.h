#pragma once
// Section 3 of the paper: the patch hierarchy, built bottom-up by greedy fusion of the smallest
// patch with free neighbours of the same level.
#include <array>
#include <cstdint>
#include <vector>

#include "geometry/vec3.h"
#include "mesh/surface_mesh.h"

namespace stipple {

struct PatchHierarchyParams {
  uint64_t seed = 1;        // of the random patch centres
  int fuse_count = 4;       // neighbours fused with the smallest patch (the paper's four)
  int64_t stop_below = 10;  // stop once a level has fewer patches than this
  // ... or when a round would shrink the level by less than this factor (the round is dropped):
  // a mesh of many components cannot fuse below one patch per component, and rounds that only
  // fuse a few leftovers would become point levels of a handful of points.
  double min_shrink = 1.5;
  // Candidates for fusion: false = only the free neighbours of the seed patch (the paper's
  // wording); true = free neighbours of the whole growing group (fewer lone patches, so levels
  // shrink by about the fusion factor; see docs/ALGORITHM.md).
  bool grow_group = true;
  // Threads (0 = all cores); never changes the output (docs/ALGORITHM.md "Parallel fusion").
  int threads = 1;
  // The greedy in parallel rounds (same output) on levels of at least parallel_from patches. Off
  // by default: on the loaded 2-core machine its ~8 barriers per round doubled the stage's wall
  // time at 10M points (docs/BENCHMARKS.md); turn on after a measurement on idle cores.
  bool greedy_rounds = false;
  int64_t parallel_from = 50000;
};

// One level: flat arrays, one entry per patch.
struct PatchLevel {
  std::vector<double> area;
  std::vector<Vec3> centre;                        // a random point of the surface inside the patch
  std::vector<uint32_t> centre_triangle;           // working triangle that centre lies on
  std::vector<std::array<double, 2>> centre_bary;  // its barycentrics (corners 1, 2) on it
  std::vector<uint32_t> parent;                    // index in the next level (empty on the top)
  std::vector<uint32_t> child_offset, child;       // CSR into the level below (level 0: empty)
  std::vector<uint32_t> neighbour_offset, neighbour;  // CSR adjacency (the patch graph)

  size_t size() const { return area.size(); }
};

struct PatchHierarchy {
  std::vector<PatchLevel> levels;  // levels[0] = working triangles, back() = top
  // Per working triangle t and edge i (opposite corner i): the triangle across it, or UINT32_MAX
  // on a boundary or non-manifold edge. Kept for the point hierarchy's surface walk.
  std::vector<uint32_t> edge_neighbour;
};

// Preconditions: mesh has at least one triangle; triangles index valid positions.
// Level 0 has one patch per working triangle, neighbours = triangles sharing a manifold edge.
// Fusion stops when a level has fewer than stop_below patches or when a round would shrink the
// level by less than min_shrink (e.g. when most connected components are one patch already), so a
// mesh with many components may end with a top level of stop_below or more patches.
// Throws InvalidInput for an empty mesh or out-of-range indices.
PatchHierarchy build_patch_hierarchy(const SurfaceMesh& mesh, const PatchHierarchyParams& p = {});

}  // namespace stipple
