#pragma once
// Section 4.6 of the paper: the point hierarchy, top-down. For each point level, new tokens are
// placed on the patch graph a few levels below, relaxed against each other and against the points
// already fixed (token_relaxation.h), polished continuously on the working mesh, fixed, and given
// radii. See docs/ALGORITHM.md for every departure from the paper and the measurements behind it.
#include <cstdint>
#include <functional>
#include <vector>

#include "format/hierarchy.h"
#include "format/triangle_mesh.h"
#include "hierarchy/patch_fusion.h"
#include "mesh/surface_mesh.h"

namespace stipple {

struct PointHierarchyParams {
  int64_t target_points = 100000;  // total points, >= 1 (exact unless below the level count)
  uint64_t seed = 1;
  int threads = 0;  // 0 = all cores; never changes the output
  // The paper's n: tokens of a level relax on the graph this many patch levels below it.
  int descend_levels = 3;
  // Levels whose graph has fewer free nodes per new token than this skip the token relaxation.
  double min_room = 4.0;
  // Relax every level regardless (the paper as written; for measurements, see ALGORITHM.md).
  bool relax_every_level = false;
  // Continuous polish of each new level against the fixed points (our addition; 0 = off).
  int polish_iterations = 12;  // per level; levels of at most 1/16 of the points get 4x
  double polish_radius = 0.8;  // interaction radius, in units of d_hex of the level's prefix
  double polish_step = 0.8;    // fraction of the summed overlap moved per iteration
  double wide_radius = 1.5;    // coarse levels: radius of the first wide_fraction of iterations
  double wide_fraction = 0.5;
  double fine_wide_fraction = 0.25;  // the same for the other levels
  int tiny_attempts = 8;             // builds of each tiny level, the best kept
  int64_t tiny_points = 256;         // levels with at most this many new points are tiny
  int tiny_factor = 1;               // extra iteration multiplier for tiny levels
  int coarse_factor = 4;      // iteration multiplier for levels of at most 1/16 of the points
  int radius_neighbours = 6;  // a point's radius = mean distance to this many nearest points
};

struct LevelStats {
  int level = 0;               // point level, 0 = finest
  int64_t points = 0;          // points of this level (not of the prefix)
  int graph_level = 0;         // patch level whose graph the tokens relaxed on
  int iterations = 0;          // token relaxation iterations (0: the level skipped it)
  std::vector<double> energy;  // after each iteration, [0] = initial; empty if skipped
  int patch_level = 0;         // patch level this point level stands for
  int64_t graph_nodes = 0;     // nodes of that graph
};

struct PointHierarchyResult {
  PointHierarchy points;
  std::vector<LevelStats> levels;  // finest first (index = level)
};

// Preconditions: `patches` was built from `mesh`, and `mesh` is a working mesh of `input`
// (input_face indices valid, corner_uv on the input triangles). Throws InvalidInput when they do
// not match or the surface has zero area, or when target_points < 1.
// progress(f), f in [0, 1], is called after each level from the calling thread.
PointHierarchyResult build_point_hierarchy(const SurfaceMesh& mesh, const PatchHierarchy& patches,
                                           const TriangleMesh& input,
                                           const PointHierarchyParams& p = {},
                                           const std::function<void(double)>& progress = {});

// The subdivision policy: the largest working face area for a target point count (passed to
// subdivide() as max_face_area). Throws InvalidInput if surface_area <= 0 or target_points < 1.
double target_face_area(double surface_area, int64_t target_points);

}  // namespace stipple
