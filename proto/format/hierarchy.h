#pragma once
// The point hierarchy, the product of the engine and the content of `hierarchy.ply` and
// `hierarchy.drc`. Structure of arrays; every array has one entry per point.
//
// Order guarantee: points are sorted by radius, largest first (ties keep level order, coarse
// first), so the prefix of the arrays down to any radius, or down to any level, is a complete
// coarser hierarchy. Point i lies on input face `face[i]` at barycentrics uv[i]:
//   p = (1 - u - v) * A + u * B + v * C   with (A, B, C) the corners of that input triangle.
#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace stipple {

struct PointHierarchy {
  std::vector<std::array<float, 3>> position;
  // Unit normal of the input face, pointing outwards: flipped for every point when the input mesh
  // winds clockwise (negative signed volume), so renderers can cull back-facing stipples.
  std::vector<std::array<float, 3>> normal;
  std::vector<float> radius;             // world units, non-increasing along the array
  std::vector<int32_t> level;            // 0 = finest point level
  std::vector<int32_t> face;             // index of the input mesh triangle
  std::vector<std::array<float, 2>> uv;  // barycentrics on that triangle, u, v >= 0, u + v <= 1
  // Optional surface colour (issue 11): each either empty (the mesh has no colour) or one entry
  // per point, sampled at the point's surface position. Not touched by resize().
  std::vector<uint8_t> albedo;                 // linear luminance of the albedo, x 255, rounded
  std::vector<std::array<uint8_t, 3>> colour;  // the albedo as sRGB-encoded RGB

  size_t size() const { return radius.size(); }
  // Gives every array n entries (new entries value-initialised).
  void resize(size_t n) {
    position.resize(n);
    normal.resize(n);
    radius.resize(n);
    level.resize(n);
    face.resize(n);
    uv.resize(n);
  }
};

// Calls f(a_array, b_array) for every per-point array of two hierarchies, the same field of each,
// in declaration order (position, normal, radius, level, face, uv, albedo, colour): the one list of
// the fields for code that slices, joins or compares hierarchies whole. A and B are PointHierarchy,
// const or not.
template <class A, class B, class F>
void for_each_point_array(A& a, B& b, F&& f) {
  f(a.position, b.position);
  f(a.normal, b.normal);
  f(a.radius, b.radius);
  f(a.level, b.level);
  f(a.face, b.face);
  f(a.uv, b.uv);
  f(a.albedo, b.albedo);
  f(a.colour, b.colour);
}

// What a client needs besides the points (Draco file metadata, stats).
struct HierarchyInfo {
  std::vector<int64_t> level_counts;  // level_counts[l] = number of points with level l
  double surface_area = 0.0;          // of the input mesh
  std::array<float, 3> bbox_min{};
  std::array<float, 3> bbox_max{};
  std::string options_json;  // the build options as JSON, seed included
  uint64_t seed = 0;
};

}  // namespace stipple
