#pragma once
// The polish (our addition to the paper, the step that makes every prefix even): after the token
// relaxation, the new points of a level move continuously on the working mesh, repelled by each
// other and by the fixed points of coarser levels. See docs/ALGORITHM.md ("The polish").
#include <cstdint>
#include <vector>

#include "geometry/vec3.h"
#include "hierarchy/parallel.h"
#include "hierarchy/spatial_hash.h"
#include "hierarchy/surface_walk.h"
#include "mesh/surface_mesh.h"

namespace stipple {

struct PolishParams {
  int iterations = 12;  // per level (0 = no polish); coarse levels get coarse_factor times this
  double radius = 0.8;  // interaction radius, in units of d_hex of the level's prefix
  double step = 0.8;    // fraction of the summed overlap moved per iteration
  double wide_radius = 1.5;          // radius of the first, wide iterations (units of d_hex)
  double wide_fraction = 0.5;        // share of wide iterations on coarse levels
  double fine_wide_fraction = 0.25;  // ... on the other levels
  int coarse_factor = 4;  // iteration multiplier for levels of at most 1/16 of the points
  // Local iterations (after the wide ones) on the fine levels (more than 1/16 of all points: the
  // two finest, ~95% of the points and of the work): the local phase has converged (mean move
  // < 1% of R) by then and the centroidal pass moves the points ~6% of d_hex after it anyway. -1:
  // iterations - wide as on the other levels. Measured in docs/ALGORITHM.md
  // ("Fewer iterations on the fine levels").
  int finest_local = 4;
  bool walls = true;  // open boundaries repel like mirrors (BoundaryWalls)
};

// The open boundary of the working mesh as reflecting walls: a point at distance delta < R/2 from
// a boundary edge is pushed inwards by its mirror image (distance 2 delta) like by a fixed point,
// so points keep about R/2 off the edge instead of piling on it (issue 14; docs/ALGORITHM.md).
class BoundaryWalls {
 public:
  // edge_nb: edge_neighbours(mesh) (kNoTriangle marks a boundary or non-manifold edge).
  // skip (3 per triangle, optional): boundary edges that are no walls (seams_of_hidden_faces()).
  BoundaryWalls(const SurfaceMesh& mesh, const std::vector<uint32_t>& edge_nb,
                const std::vector<uint8_t>* skip = nullptr);
  bool empty() const { return seg_.empty(); }
  // The mirror push on a point at q for interaction radius R (zero far from every wall): from the
  // nearest wall within R/2, (R - 2 delta) along its inward normal.
  // normal: the unit normal of q's triangle; walls whose inward normal leaves that plane by more
  // than 30 degrees (|inward . normal| > 0.5) are ignored: the rim of another part on the same
  // line (where a touching part's hidden face was cut away) pushes out of the plane, i.e. not at
  // all, and hid the point's own rim. Null: no filter.
  Vec3 push(const Vec3& q, double R, const Vec3* normal = nullptr) const;
  // The nearest wall closer than r to q (filtered by normal as in push): its nearest point
  // `foot` and its inward unit normal. False (outputs untouched) if there is none. Ties by wall
  // order.
  bool nearest(const Vec3& q, double r, Vec3& foot, Vec3& inward,
               const Vec3* normal = nullptr) const;

 private:
  struct Wall {
    Vec3 a, b, inward;  // end points; unit normal in the triangle's plane, pointing inside
  };
  void index_walls();

  std::vector<Wall> seg_;
  std::vector<uint32_t> piece_wall_;  // per piece of a wall: the wall
  double half_length_ = 0;            // of the longest piece
  // Piece midpoints in grids of cell 4 x half_length_ x 2^k: a query takes the finest grid whose
  // cell covers its radius, so it visits at most 27 cells. One grid sized by the walls alone made
  // a coarse level's query on a finely cut rim visit ~(r / wall)^3 cells (a 5,000-corner disk:
  // minutes). Which grid answers does not change the result (candidates are filtered by distance).
  std::vector<SpatialHash> mid_;
};

// One level's polish.
struct PolishRequest {
  double d_hex = 0;          // spacing of the level's prefix (hex_spacing(area, prefix)), > 0
  bool coarse = false;       // the level holds at most 1/16 of all points
  bool finest = false;       // not coarse: finest_local applies (set by build_point_hierarchy)
  int iteration_factor = 1;  // extra multiplier (tiny levels)
  uint64_t seed = 0;         // directions for coincident pairs
  const BoundaryWalls* walls = nullptr;  // reflecting walls (null or empty: none)
};

struct PolishResult {
  int iterations = 0;  // iterations run (wide + local)
};

// Moves the points `loc` (walker locations) by synchronous (Jacobi) repulsion steps: each point is
// pushed by every point closer than R by share x (R - r) along the separation (share 1/2 against
// a new point, 1 against a fixed one), the sum scaled by `step` and capped at R/2, walked
// tangentially across the working triangles. The first wide iterations use R = wide_radius d_hex,
// the rest R = radius d_hex. Deterministic for any pool size.
PolishResult polish_points(const SurfaceWalker& walker, std::vector<SurfaceLocation>& loc,
                           const std::vector<Vec3>& fixed, const PolishRequest& rq,
                           const PolishParams& p, ThreadPool& pool);

}  // namespace stipple
