#pragma once
// The centroidal pass (our addition, issue 14 "holes"): after the polish, a few Lloyd steps move
// each new point of a level to the centroid of its Voronoi cell among all points of the prefix
// (new and fixed), the cell taken in the point's tangent plane. The polish only pushes points
// closer than its radius apart, so a gap ringed by points at that radius stays open; a cell
// bordering a gap is elongated into it and its centroid lies inside it, which closes the gap.
// See docs/ALGORITHM.md ("Closing holes").
#include <cstdint>
#include <vector>

#include "geometry/vec3.h"
#include "hierarchy/parallel.h"
#include "hierarchy/polish.h"
#include "hierarchy/surface_walk.h"

namespace stipple {

struct CentroidalParams {
  int iterations = 4;        // Lloyd steps per level after the polish (0 = none)
  double cell_radius = 1.0;  // cells are clipped to a disc of this radius (units of d_hex)
  double step = 1.0;         // fraction of the way to the centroid moved per step
  // Used by build_point_hierarchy around centroidal_points (not by it):
  int polish_after = 4;   // local-radius polish iterations after the Lloyd steps (0 = none)
  int coarse_factor = 4;  // both counts times this on levels of at most 1/16 of the points
  // On the fine levels (more than 1/16 of all points: the two finest, ~95% of the points and of
  // the work; PolishRequest::finest): fewer, over-relaxed Lloyd steps and more of the cheap
  // polish after them (a Lloyd step costs ~5 local polish iterations). Same p1 / CV of the finest
  // prefix (+-0.004), its largest hole within -0.06..+0.08 d_hex; measured in docs/ALGORITHM.md
  // ("Fewer iterations on the fine levels"). finest_iterations < 0: the counts of the other
  // levels (with PolishParams::finest_local = -1: the previous output bit for bit).
  int finest_iterations = 3;
  double finest_step = 1.4;
  int finest_polish_after = 6;
};

struct CentroidalRequest {
  double d_hex = 0;                      // spacing of the level's prefix, > 0
  const BoundaryWalls* walls = nullptr;  // open boundaries clip the cells (null or empty: none)
};

struct CentroidalResult {
  int iterations = 0;  // steps run
};

// Moves the points `loc` (walker locations) towards the centroids of their cells, synchronously
// (every step reads the previous step's positions). A cell is the part of the disc of radius
// cell_radius x d_hex in the point's tangent plane that is nearer (in 3D) to the point than to
// any other point of `loc` or `fixed`, and on the inner side of the nearest wall within that
// radius. A neighbour p enters by its 3D distance: its bisector lies at |p - q| / 2 along the
// direction of p's tangential offset (the neighbourhood unfolded into the plane, so a point across
// a crease counts as near as it is); neighbours more than 60 degrees out of the plane (the other
// face of a thin sheet) are left out.
// The move is walked tangentially across the working triangles. Deterministic for any pool size.
CentroidalResult centroidal_points(const SurfaceWalker& walker, std::vector<SurfaceLocation>& loc,
                                   const std::vector<Vec3>& fixed, const CentroidalRequest& rq,
                                   const CentroidalParams& p, ThreadPool& pool);

}  // namespace stipple
