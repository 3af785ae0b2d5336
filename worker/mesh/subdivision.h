#pragma once
// Refinement of the input mesh into the engine's working mesh: conforming longest-edge bisection,
// with the surface kept exactly where it is (every new vertex is the midpoint of an edge).
#include <cstdint>

#include "format/triangle_mesh.h"
#include "mesh/surface_mesh.h"

namespace stipple {

struct SubdivisionParams {
  // Split every working triangle whose area exceeds this; 0 = no subdivision.
  double max_face_area = 0.0;
  // Threads for the per-face and per-edge loops (0 = all cores); never changes the output.
  int threads = 1;
};

struct SubdivisionResult {
  SurfaceMesh mesh;  // see worker/mesh/surface_mesh.h (input_face, corner_uv per triangle)
  int64_t faces_in = 0, faces_out = 0;
  int rounds = 0;
};

// Refines `input` until no triangle is larger than max_face_area.
//
// Each round marks the longest edge of every triangle over a limit, closes the marking so that
// every triangle with a marked edge also has its longest edge marked (this keeps the mesh
// conforming: an edge is split for all the triangles that share it, so a watertight input stays
// watertight), then splits every marked edge at its midpoint; a triangle splits into 2, 3 or 4.
// Bisecting the longest edge keeps the angles bounded away from 0 (Rivara). Triangles within the
// limits and not touched by the closure are kept as they are; an input within the limits comes back
// unchanged (make_surface_mesh). Ties between equally long edges go to the edge with the smaller
// (lower, higher) vertex pair, so the result depends on the input alone: same bytes every run.
//
// Every output triangle records its input triangle and the (u, v) of its corners on it; working
// positions are doubles, each new vertex the exact midpoint of its edge's end points. Order: the
// input vertices come first, unchanged; a split triangle's first child keeps its index and the
// other children are appended, so an unsplit triangle keeps its input index.
//
// Threads: each round's closure runs on one thread; the limit tests, the midpoints and the splits
// run on `threads`, every item at the index the serial order gives it (prefix sums over the
// closure's order), so the bytes are the same for any thread count (and the same as before the
// loops were parallel).
//
// Preconditions: triangle indices are in range, and no edge has more than two triangles (what
// load_mesh returns); else InvalidInput. Limits must be >= 0 and finite (else InvalidInput).
// Throws InvalidInput("...needs more than 50000000 faces...") when the limits would need more
// output faces than that (checked before the work from the area, and again each round).
SubdivisionResult subdivide(const TriangleMesh& input, const SubdivisionParams& params = {});

// Largest number of output faces subdivide() produces before refusing.
inline constexpr int64_t kMaxSubdivisionFaces = 50'000'000;

}  // namespace stipple
