#pragma once
// The floor of every spacing table: independent, area-weighted uniform random points on the
// surface. Levels halve the prefix (the first ceil(n / 2^k) points form level >= k), so the spacing
// table has the same shape as the other contestants'; each level's radius is the expected spacing
// of its prefix, d_hex = sqrt(2 A / (sqrt(3) n_prefix)).
#include <cstdint>

#include "format/hierarchy.h"
#include "format/triangle_mesh.h"

namespace stipple {

struct UniformSamplingParams {
  int64_t points = 100000;  // exactly this many points, >= 1
  uint64_t seed = 1;        // same seed and input give the same bytes
};

// Preconditions: input has at least one triangle of positive area with valid indices.
// Throws InvalidInput for points < 1, an empty or all-degenerate mesh, an index out of range.
PointHierarchy build_uniform_sampling(const TriangleMesh& input,
                                      const UniformSamplingParams& p = {});

}  // namespace stipple
