#pragma once
// The paper's baseline: the point hierarchy of "Real-time animated stippling" (Meruvia Pastor et
// al.), made by mesh subdivision, randomisation and simplification.
//   1. Subdivide (1-to-4 splits) while the mesh has fewer vertices than target_points.
//   2. Jitter every vertex within the surface: it moves along one random incident face by up to
//      `jitter` of that face's edges, so it stays on an input face at known barycentrics.
//   3. Simplify with OpenMesh's Decimater (quadric error, half-edge collapses, one at a time) down
//      to about ten vertices, recording the removed vertex and its mean incident edge length.
//   4. The hierarchy is the reverse removal order (the vertices that survive first), cut to the
//      first target_points; levels halve the prefix (as for uniform sampling) and each level's
//      radius is the median edge length at removal of its points, clamped so radii never grow.
#include <cstdint>

#include "format/hierarchy.h"
#include "format/triangle_mesh.h"

namespace stipple {

struct SimplificationParams {
  // Points in the hierarchy (exactly this many when the mesh can be subdivided to reach it).
  int64_t target_points = 100000;
  // Seed of the jitter; same seed and input give the same bytes.
  uint64_t seed = 1;
  // Largest jitter step, as a fraction of the local edge length, in [0, 1).
  double jitter = 0.25;
};

struct SimplificationResult {
  PointHierarchy points;  // face/uv on the input mesh, radius largest first
  int64_t collapses = 0;  // half-edge collapses the decimater performed
  int subdivision_rounds = 0;
  int64_t working_vertices = 0;  // vertices after subdivision (before simplification)
};

// Preconditions: input has at least one non-degenerate triangle with valid indices.
// Throws InvalidInput for an empty mesh, an index out of range, or target_points < 1 or jitter
// outside [0, 1).
SimplificationResult build_simplification_hierarchy(const TriangleMesh& input,
                                                    const SimplificationParams& p = {});

}  // namespace stipple
