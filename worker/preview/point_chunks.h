#pragma once
// Internal to stipple_preview: the hierarchy split into spatial chunks for culling (README of
// proto/shaders, "The visible prefix"): grid cell x dominant normal direction, each chunk in
// hierarchy order, so every chunk's needed points are a prefix found by binary search on radius.
#include <array>
#include <cstdint>
#include <vector>

#include "format/hierarchy.h"
#include "preview/render_math.h"
#include "preview/stipple_renderer.h"

namespace stipple::preview::detail {

// Floats per point: position, normal, radius, then albedo (1 without colour) and the sRGB colour
// in [0, 1] (white without colour), issue 11.
constexpr int kStride = 11;

// A run of points that share a grid cell and a dominant normal direction, in hierarchy order.
struct Chunk {
  int64_t offset = 0;
  int64_t count = 0;
  V3 centre{};
  double radius = 0;        // bounding sphere of the positions
  V3 axis{};                // normal cone
  double cone_angle = kPi;  // half angle, radians
};

struct ChunkedPoints {
  std::vector<float> data;    // kStride floats per point, chunk order (what the GPU gets)
  std::vector<float> radius;  // radius per point, chunk order
  std::vector<Chunk> chunks;
  bool flip_normals = false;  // the points' normals faced inwards and were flipped in `data`
};

// Precondition: points non-empty with position, normal and radius of one length.
ChunkedPoints chunk_points(const PointHierarchy& points, const std::array<float, 3>& centre);

// One draw: the first `count` points of the chunk starting at `offset` (chunk order).
struct PrefixDraw {
  int64_t offset = 0;
  int64_t count = 0;
};

// The chunks `cam` may see with the prefix of each that can reach a stipple size > 0 (frustum and
// normal-cone culling, prefix by radius; README "The visible prefix"). With cpu_culling off every
// chunk whole. q = the fade range in use. The one selection both the PNG and the vector output
// draw from.
std::vector<PrefixDraw> visible_prefixes(const std::vector<Chunk>& chunks,
                                         const std::vector<float>& chunk_radius, const Camera& cam,
                                         const StippleParams& params, double q);

}  // namespace stipple::preview::detail
