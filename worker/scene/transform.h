#pragma once
// Small double-precision affine helpers for scene graphs: 4x4 matrices in glTF's column-major
// order and unit quaternions (x, y, z, w). Header-only; the reader and the evaluation share them.
#include <array>
#include <cmath>

namespace stipple {

using Mat4 = std::array<double, 16>;  // column-major: element (row r, column c) at [c * 4 + r]
using Quat = std::array<double, 4>;   // (x, y, z, w), unit length

constexpr Mat4 identity_mat4() { return {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1}; }

inline Mat4 operator*(const Mat4& a, const Mat4& b) {
  Mat4 m{};
  for (int c = 0; c < 4; ++c) {
    for (int r = 0; r < 4; ++r) {
      double s = 0;
      for (int k = 0; k < 4; ++k) s += a[k * 4 + r] * b[c * 4 + k];
      m[c * 4 + r] = s;
    }
  }
  return m;
}

// m * (p, 1): the affine image of a point.
inline std::array<double, 3> transform_point(const Mat4& m, const std::array<double, 3>& p) {
  return {m[0] * p[0] + m[4] * p[1] + m[8] * p[2] + m[12],
          m[1] * p[0] + m[5] * p[1] + m[9] * p[2] + m[13],
          m[2] * p[0] + m[6] * p[1] + m[10] * p[2] + m[14]};
}

// T * R * S, as glTF composes a node's local transform.
inline Mat4 compose_trs(const std::array<double, 3>& t, const Quat& q,
                        const std::array<double, 3>& s) {
  const double x = q[0], y = q[1], z = q[2], w = q[3];
  Mat4 m = identity_mat4();
  m[0] = (1 - 2 * (y * y + z * z)) * s[0];
  m[1] = (2 * (x * y + z * w)) * s[0];
  m[2] = (2 * (x * z - y * w)) * s[0];
  m[4] = (2 * (x * y - z * w)) * s[1];
  m[5] = (1 - 2 * (x * x + z * z)) * s[1];
  m[6] = (2 * (y * z + x * w)) * s[1];
  m[8] = (2 * (x * z + y * w)) * s[2];
  m[9] = (2 * (y * z - x * w)) * s[2];
  m[10] = (1 - 2 * (x * x + y * y)) * s[2];
  m[12] = t[0];
  m[13] = t[1];
  m[14] = t[2];
  return m;
}

inline Quat normalized_quat(const Quat& q) {
  const double n = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  if (!(n > 0)) return {0, 0, 0, 1};
  return {q[0] / n, q[1] / n, q[2] / n, q[3] / n};
}

// Spherical linear interpolation along the shorter arc (glTF's LINEAR for rotations).
inline Quat slerp(const Quat& a, Quat b, double t) {
  double d = a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3];
  if (d < 0) {
    d = -d;
    for (double& c : b) c = -c;
  }
  double wa = 1 - t, wb = t;
  if (d < 0.9995) {  // far enough apart for sin() to be well conditioned
    const double theta = std::acos(d), sin_theta = std::sin(theta);
    wa = std::sin((1 - t) * theta) / sin_theta;
    wb = std::sin(t * theta) / sin_theta;
  }
  return normalized_quat({wa * a[0] + wb * b[0], wa * a[1] + wb * b[1], wa * a[2] + wb * b[2],
                          wa * a[3] + wb * b[3]});
}

}  // namespace stipple
