#pragma once
// Section 4.6 of the paper: the point hierarchy, top-down. For each point level, new tokens are
// placed on the patch graph a few levels below (point_placement.h, 4.1), relaxed against each
// other and against the points already fixed (token_relaxation.h, 4.2-4.5), polished continuously
// on the working mesh (polish.h, our addition), fixed and given radii (point_radii.h, 4.6), and
// finally mapped to the input mesh (point_mapping.h). See docs/ALGORITHM.md for every departure
// from the paper and the measurements behind it.
#include <cstdint>
#include <functional>
#include <vector>

#include "format/hierarchy.h"
#include "format/triangle_mesh.h"
#include "hierarchy/centroidal.h"
#include "hierarchy/patch_fusion.h"
#include "hierarchy/point_mapping.h"
#include "hierarchy/point_placement.h"
#include "hierarchy/point_radii.h"
#include "hierarchy/polish.h"
#include "hierarchy/token_relaxation.h"
#include "mesh/surface_mesh.h"

namespace stipple {

// Tiny levels (the coarse prefixes, where one close pair decides the prefix's minimum distance)
// are built several times and the attempt with the largest minimum distance kept (our addition).
struct TinyLevelParams {
  int attempts = 8;       // builds of each tiny level, the best kept
  int64_t points = 256;   // levels with at most this many new points are tiny
  int polish_factor = 1;  // extra polish-iteration multiplier for tiny levels
};

struct PointHierarchyParams {
  int64_t target_points = 100000;  // total points, >= 1 (exact unless below the level count)
  uint64_t seed = 1;
  int threads = 0;              // 0 = all cores; never changes the output
  PlacementParams placement;    // 4.1 (the paper's n)
  RelaxationParams relaxation;  // 4.2-4.5: where the token rule runs
  PolishParams polish;          // our addition
  CentroidalParams centroidal;  // our addition (closes holes after the polish)
  TinyLevelParams tiny;         // our addition
  // Our addition (issue 14): a part (edge-connected piece of the surface) whose share of a
  // prefix is below one point gets no point in it; it appears at the level where its share
  // reaches one.
  bool part_share_rule = true;
  RadiusParams radii;  // 4.6
};

struct LevelStats {
  int level = 0;               // point level, 0 = finest
  int64_t points = 0;          // points of this level (not of the prefix)
  int graph_level = 0;         // patch level whose graph the tokens relaxed on
  int iterations = 0;          // token relaxation iterations (0: the level skipped it)
  std::vector<double> energy;  // after each iteration, [0] = initial; empty if skipped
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

// The same build and the same bytes, for a caller done with `mesh` and `patches` (the pipeline):
// they are consumed to lower the peak memory (issue 14). input_face and corner_uv move at once
// into a compact InputMapping (point_mapping.h); the working mesh's positions and triangles and
// the patch edge adjacency are freed once the surface walker and the boundary walls hold their
// own copies (before the first point level), and the patch levels before the finest level's
// polish; `mesh` and `patches` are left empty.
PointHierarchyResult build_point_hierarchy(SurfaceMesh&& mesh, PatchHierarchy&& patches,
                                           const TriangleMesh& input,
                                           const PointHierarchyParams& p = {},
                                           const std::function<void(double)>& progress = {});

// The same, with the mapping already taken from `mesh` (InputMapping::take), so that a caller
// can free corner_uv before it builds the patch hierarchy (the pipeline does).
PointHierarchyResult build_point_hierarchy(SurfaceMesh&& mesh, InputMapping&& map,
                                           PatchHierarchy&& patches, const TriangleMesh& input,
                                           const PointHierarchyParams& p = {},
                                           const std::function<void(double)>& progress = {});

// The subdivision policy: the largest working face area for a target point count (passed to
// subdivide() as max_face_area): one working face per point, or faces_per_point (> 0) of them.
// Throws InvalidInput if surface_area <= 0, target_points < 1 or faces_per_point <= 0.
double target_face_area(double surface_area, int64_t target_points, double faces_per_point = 1.0);

// The paper as written (`--relaxation paper`): the token rule on every level, no polish, one
// build per level, and enough working faces for n = 3 levels of nodes below the finest point
// level (kPaperFacesPerPoint = 4^3: the paper's fusion factor of 4, three levels down).
inline constexpr double kPaperFacesPerPoint = 64.0;
PointHierarchyParams paper_point_hierarchy_params(PointHierarchyParams p);

}  // namespace stipple
