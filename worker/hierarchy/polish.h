#pragma once
// The polish (our addition to the paper, the step that makes every prefix even): after the token
// relaxation, the new points of a level move continuously on the working mesh, repelled by each
// other and by the fixed points of coarser levels. See docs/ALGORITHM.md ("The polish").
#include <cstdint>
#include <vector>

#include "geometry/vec3.h"
#include "hierarchy/parallel.h"
#include "hierarchy/surface_walk.h"

namespace stipple {

struct PolishParams {
  int iterations = 12;    // per level (0 = no polish); coarse levels get coarse_factor times this
  double radius = 0.8;    // interaction radius, in units of d_hex of the level's prefix
  double step = 0.8;      // fraction of the summed overlap moved per iteration
  double wide_radius = 1.5;          // radius of the first, wide iterations (units of d_hex)
  double wide_fraction = 0.5;        // share of wide iterations on coarse levels
  double fine_wide_fraction = 0.25;  // ... on the other levels
  int coarse_factor = 4;  // iteration multiplier for levels of at most 1/16 of the points
};

// One level's polish.
struct PolishRequest {
  double d_hex = 0;       // spacing of the level's prefix (hex_spacing(area, prefix)), > 0
  bool coarse = false;    // the level holds at most 1/16 of all points
  int iteration_factor = 1;  // extra multiplier (tiny levels)
  uint64_t seed = 0;         // directions for coincident pairs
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
                           const std::vector<Vec3>& fixed, const PolishRequest& request,
                           const PolishParams& p, ThreadPool& pool);

}  // namespace stipple
