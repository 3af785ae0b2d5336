#pragma once
// Small helpers shared by the baseline samplers (simplification, uniform): the "halving" level
// layout and points on input faces. Header-only, internal to worker/baseline. Random numbers come
// from hierarchy/random.h (portable, unlike std::uniform_*_distribution).
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

#include "format/triangle_mesh.h"
#include "geometry/vec3.h"
#include "hierarchy/spacing.h"

namespace stipple::baseline {

// Levels for n points in prefix order by halving: the prefix sizes are ceil(n / 2^k) for
// k = 0..K, K the largest with ceil(n / 2^K) >= min_top (or 0). Point i gets the largest k whose
// prefix still contains it, so the finest level (0) is the second half and the top level holds
// the first ceil(n / 2^K) points. Returns the level per point (non-increasing along the array).
inline std::vector<int32_t> halving_levels(size_t n, size_t min_top = 10) {
  std::vector<size_t> sizes{n};  // sizes[k] = ceil(n / 2^k)
  while (sizes.back() > 1 && (sizes.back() + 1) / 2 >= min_top) {
    sizes.push_back((sizes.back() + 1) / 2);
  }
  std::vector<int32_t> level(n, 0);
  for (size_t k = sizes.size(); k-- > 1;) {
    for (size_t i = sizes[k]; i < sizes[k - 1]; ++i) level[i] = int32_t(k - 1);
  }
  for (size_t i = 0; i < sizes.back() && i < n; ++i) level[i] = int32_t(sizes.size() - 1);
  return level;
}

using stipple::hex_spacing;  // d_hex (hierarchy/spacing.h)

inline Vec3 corner(const TriangleMesh& m, uint32_t face, int c) {
  const auto& p = m.positions[m.triangles[face][c]];
  return {p[0], p[1], p[2]};
}

// Point (1 - u - v) A + u B + v C on input face `face`.
inline Vec3 point_on_face(const TriangleMesh& m, uint32_t face, double u, double v) {
  const Vec3 a = corner(m, face, 0), b = corner(m, face, 1), c = corner(m, face, 2);
  return a * (1.0 - u - v) + b * u + c * v;
}

// Unit normal of an input face; (0, 0, 0) for a degenerate one.
inline std::array<float, 3> face_normal(const TriangleMesh& m, uint32_t face) {
  const Vec3 a = corner(m, face, 0), b = corner(m, face, 1), c = corner(m, face, 2);
  const Vec3 n = normalized(cross(b - a, c - a));
  return {float(n.x), float(n.y), float(n.z)};
}

// Barycentrics rounded to float so that u, v >= 0 and u + v <= 1 still hold after rounding.
inline std::array<float, 2> float_uv(double u, double v) {
  float fu = float(std::clamp(u, 0.0, 1.0)), fv = float(std::clamp(v, 0.0, 1.0));
  while (double(fu) + double(fv) > 1.0) fv = std::nextafter(fv, 0.0f);
  return {fu, fv};
}

}  // namespace stipple::baseline
