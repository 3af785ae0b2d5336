#pragma once
// Internal to stipple_preview: the small vector and matrix helpers of the renderer (double
// 3-vectors as arrays, column-major float 4x4 matrices as GL takes them).
#include <array>
#include <cmath>

namespace stipple::preview::detail {

using V3 = std::array<double, 3>;
using M4 = std::array<float, 16>;  // column-major

constexpr double kPi = 3.14159265358979323846;
constexpr double kHexCell = 0.86602540378443864676;  // sqrt(3)/2, as in stipple.vert
constexpr int kMaxLights = 4;

inline V3 sub(const V3& a, const V3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
inline double dot3(const V3& a, const V3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
inline V3 cross3(const V3& a, const V3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
inline double len3(const V3& a) { return std::sqrt(dot3(a, a)); }
inline V3 unit3(const V3& a) {
  double n = len3(a);
  return n > 0 ? V3{a[0] / n, a[1] / n, a[2] / n} : V3{0, 0, 0};
}
inline V3 to_v3(const std::array<float, 3>& a) { return {a[0], a[1], a[2]}; }

// a * b (column-major), accumulated in double.
M4 multiply(const M4& a, const M4& b);
// Gribb-Hartmann planes of a view-projection matrix, normalised: (a, b, c, d), inside >= 0.
std::array<std::array<double, 4>, 6> frustum_planes(const M4& m);

}  // namespace stipple::preview::detail
