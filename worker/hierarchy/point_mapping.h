#pragma once
// Output mapping (where the paper says nothing): a point's working triangle and barycentrics map
// to its input face, and the position is recomputed from the input triangle's float corners, so
// every point lies on its input face. See docs/ALGORITHM.md ("Output mapping").
#include <vector>

#include "format/hierarchy.h"
#include "format/triangle_mesh.h"
#include "hierarchy/parallel.h"
#include "hierarchy/surface_walk.h"
#include "mesh/surface_mesh.h"

namespace stipple {

// Maps walker locations to the input mesh: position, normal (unit normal of the input face; the
// working triangle's if the input face is degenerate), uv (clamped to the triangle) and face, in
// the order of `loc`; level and radius are left for the caller. Preconditions: `mesh` is the
// walker's working mesh of `input` (input_face and corner_uv valid). Parallel; the result does
// not depend on the pool size.
PointHierarchy map_to_input(const SurfaceWalker& walker, const SurfaceMesh& mesh,
                            const TriangleMesh& input, const std::vector<SurfaceLocation>& loc,
                            ThreadPool& pool);

}  // namespace stipple
