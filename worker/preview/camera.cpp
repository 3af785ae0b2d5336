#include "preview/camera.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "errors/errors.h"
#include "preview/render_math.h"

namespace stipple::preview {

namespace detail {

M4 multiply(const M4& a, const M4& b) {
  M4 r{};
  for (int c = 0; c < 4; ++c)
    for (int row = 0; row < 4; ++row) {
      double s = 0;
      for (int k = 0; k < 4; ++k) s += double(a[k * 4 + row]) * double(b[c * 4 + k]);
      r[c * 4 + row] = static_cast<float>(s);
    }
  return r;
}

std::array<std::array<double, 4>, 6> frustum_planes(const M4& m) {
  auto row = [&](int r) {
    return std::array<double, 4>{m[0 * 4 + r], m[1 * 4 + r], m[2 * 4 + r], m[3 * 4 + r]};
  };
  auto r0 = row(0), r1 = row(1), r2 = row(2), r3 = row(3);
  std::array<std::array<double, 4>, 6> planes{};
  for (int i = 0; i < 4; ++i) {
    planes[0][i] = r3[i] + r0[i];
    planes[1][i] = r3[i] - r0[i];
    planes[2][i] = r3[i] + r1[i];
    planes[3][i] = r3[i] - r1[i];
    planes[4][i] = r3[i] + r2[i];
    planes[5][i] = r3[i] - r2[i];
  }
  for (auto& p : planes) {
    double n = std::sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]);
    if (n > 0)
      for (double& v : p) v /= n;
  }
  return planes;
}

}  // namespace detail

using namespace detail;

namespace {

void check_params(const ViewParams& v) {
  if (v.width < 1 || v.width > kMaxViewSize || v.height < 1 || v.height > kMaxViewSize)
    throw InvalidInput("view size " + std::to_string(v.width) + "x" + std::to_string(v.height) +
                       " is out of range [1, " + std::to_string(kMaxViewSize) + "]");
  if (!(std::abs(v.elevation_deg) < 90.0))
    throw InvalidInput("elevation must be in (-90, 90) degrees");
  if (!(v.distance > 0.0) || !std::isfinite(v.distance))
    throw InvalidInput("distance must be > 0 bounding-sphere radii");
  if (!std::isfinite(v.azimuth_deg)) throw InvalidInput("azimuth must be a finite angle");
  if (!(v.fov_deg > 1.0 && v.fov_deg < 170.0))
    throw InvalidInput("fov must be in (1, 170) degrees");
}

}  // namespace

std::array<double, 3> Camera::project(const std::array<float, 3>& p) const {
  const M4 vp = multiply(projection, view);
  double c[4];
  for (int r = 0; r < 4; ++r)
    c[r] = vp[0 * 4 + r] * p[0] + vp[1 * 4 + r] * p[1] + vp[2 * 4 + r] * p[2] + vp[3 * 4 + r];
  double x = (c[0] / c[3] * 0.5 + 0.5) * width;
  double y = (1.0 - (c[1] / c[3] * 0.5 + 0.5)) * height;
  return {x, y, c[3]};
}

BoundingSphere bounding_sphere(const PointHierarchy& points, const TriangleMesh* mesh) {
  V3 lo{std::numeric_limits<double>::max(), std::numeric_limits<double>::max(),
        std::numeric_limits<double>::max()};
  V3 hi{-lo[0], -lo[1], -lo[2]};
  auto grow = [&](const std::array<float, 3>& p) {
    for (int i = 0; i < 3; ++i) {
      lo[i] = std::min(lo[i], double(p[i]));
      hi[i] = std::max(hi[i], double(p[i]));
    }
  };
  for (const auto& p : points.position) grow(p);
  if (mesh)
    for (const auto& p : mesh->positions) grow(p);
  BoundingSphere s;
  if (lo[0] > hi[0]) return s;
  V3 c{(lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, (lo[2] + hi[2]) / 2};
  double r2 = 0;
  auto farthest = [&](const std::array<float, 3>& p) {
    V3 d = sub(to_v3(p), c);
    r2 = std::max(r2, dot3(d, d));
  };
  for (const auto& p : points.position) farthest(p);
  if (mesh)
    for (const auto& p : mesh->positions) farthest(p);
  s.centre = {float(c[0]), float(c[1]), float(c[2])};
  s.radius = r2 > 0 ? float(std::sqrt(r2)) : 1.0f;
  return s;
}

Camera make_camera(const ViewParams& view, const BoundingSphere& sphere) {
  check_params(view);
  const double az = view.azimuth_deg * kPi / 180.0, el = view.elevation_deg * kPi / 180.0;
  const double R = sphere.radius, d = view.distance * R;
  const V3 c = to_v3(sphere.centre);
  const V3 dir{std::cos(el) * std::sin(az), std::sin(el), std::cos(el) * std::cos(az)};
  const V3 e{c[0] + d * dir[0], c[1] + d * dir[1], c[2] + d * dir[2]};
  const V3 f = unit3(sub(c, e));
  const V3 s = unit3(cross3(f, V3{0, 1, 0}));
  const V3 u = cross3(s, f);
  Camera cam;
  cam.width = view.width;
  cam.height = view.height;
  cam.eye = {float(e[0]), float(e[1]), float(e[2])};
  M4& m = cam.view;
  m = {};
  m[0] = float(s[0]), m[4] = float(s[1]), m[8] = float(s[2]), m[12] = float(-dot3(s, e));
  m[1] = float(u[0]), m[5] = float(u[1]), m[9] = float(u[2]), m[13] = float(-dot3(u, e));
  m[2] = float(-f[0]), m[6] = float(-f[1]), m[10] = float(-f[2]), m[14] = float(dot3(f, e));
  m[15] = 1;
  // Near plane just in front of the sphere (precision), far plane just behind it.
  cam.near_plane = std::max(0.9 * (d - R), 1e-3 * d);
  cam.far_plane = (d + R) * 1.01;
  const double t = 1.0 / std::tan(view.fov_deg * kPi / 360.0);
  const double aspect = double(view.width) / double(view.height);
  const double n = cam.near_plane, fa = cam.far_plane;
  M4& p = cam.projection;
  p = {};
  p[0] = float(t / aspect);
  p[5] = float(t);
  p[10] = float((fa + n) / (n - fa));
  p[11] = -1;
  p[14] = float(2 * fa * n / (n - fa));
  return cam;
}

Camera tile_camera(const Camera& full, int x0, int y0, int w, int h) {
  // Clip x' = sx x + tx w, y' = sy y + ty w: pixel x0 maps to -1 and x0 + w to +1 (y likewise,
  // flipped: GL's rows run bottom up).
  const double W = full.width, H = full.height;
  const double sx = W / w, tx = (W - 2.0 * x0 - w) / w;
  const double sy = H / h, ty = (2.0 * y0 + h - H) / h;
  M4 t{};
  t[0] = float(sx);
  t[5] = float(sy);
  t[10] = 1;
  t[15] = 1;
  t[12] = float(tx);
  t[13] = float(ty);
  Camera cam = full;
  cam.projection = multiply(t, full.projection);
  cam.width = w;
  cam.height = h;
  return cam;
}

}  // namespace stipple::preview
