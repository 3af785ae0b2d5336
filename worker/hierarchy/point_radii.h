#pragma once
// Section 4.6 of the paper: the radius of every point and the order of the output array.
// See docs/ALGORITHM.md ("4.6 Radii and the order of the array").
#include <cstdint>
#include <vector>

#include "format/hierarchy.h"
#include "geometry/vec3.h"
#include "hierarchy/parallel.h"

namespace stipple {

struct RadiusParams {
  int neighbours = 6;  // a point's radius = mean distance to this many nearest points of its prefix
};

// Radii of the points positions[first, end): the mean distance to their nearest points among
// positions[0, end) (the prefix they belong to: their level and every coarser one), searched
// within 1.5 d_hex; 2 d_hex for a point with no neighbour there. Writes radius[first, end)
// (radius is resized to positions.size()). d_hex > 0. Deterministic for any pool size.
void assign_radii(const std::vector<Vec3>& positions, size_t first, double d_hex,
                  const RadiusParams& p, std::vector<double>& radius, ThreadPool& pool);

struct OrderResult {
  std::vector<uint32_t> order;  // output slot -> point (fixing order)
  std::vector<float> radius;    // per output slot, clamped: never increases along the array
  int64_t clamped = 0;          // radii the clamp lowered
};

// The output order: level descending (coarse first), then radius descending, then fixing order.
// level: per point in fixing order, non-increasing (points are fixed coarse level first).
// The radius of each slot is clamped to the one before it, so radii never increase along the
// array while every prefix down to a level is exactly the points of levels >= that level.
OrderResult order_points(const std::vector<int32_t>& level, const std::vector<double>& radius);

// Gathers `mapped` (fixing order, position/normal/uv/face filled) into the output order, with
// the levels and clamped radii of `order`.
PointHierarchy gather_in_order(const PointHierarchy& mapped, const std::vector<int32_t>& level,
                               const OrderResult& order);

}  // namespace stipple
