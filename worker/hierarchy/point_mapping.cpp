#include "hierarchy/point_mapping.h"

#include <algorithm>
#include <cmath>

namespace stipple {
namespace {

constexpr int64_t kChunk = 2048;

// True if every corner coordinate is k / 2^shift with 0 <= k <= max_k (then exact in that form).
bool fits(const std::vector<InputMapping::CornerUV>& uv, int shift, double max_k) {
  const double scale = std::ldexp(1.0, shift);
  for (const auto& c : uv)
    for (const auto& p : c)
      for (double x : p) {
        const double k = x * scale;  // exact: a power-of-two scale
        if (!(k >= 0 && k <= max_k) || std::signbit(x) || std::floor(k) != k) return false;
      }
  return true;
}

template <class Q>
void quantise(const std::vector<InputMapping::CornerUV>& uv, int shift, std::vector<Q>& out) {
  const double scale = std::ldexp(1.0, shift);
  out.resize(6 * uv.size());
  for (size_t t = 0; t < uv.size(); ++t)
    for (size_t i = 0; i < 6; ++i) out[6 * t + i] = Q(uv[t][i / 2][i % 2] * scale);
}

template <class Q>
InputMapping::CornerUV dequantise(const Q* q, int shift) {
  const double inv = std::ldexp(1.0, -shift);
  InputMapping::CornerUV c{};
  for (size_t i = 0; i < 6; ++i) c[i / 2][i % 2] = double(q[i]) * inv;
  return c;
}

// (u, v) of location l on its input face, clamped into the triangle.
std::array<double, 2> input_uv(const InputMapping::CornerUV& cuv, const SurfaceLocation& l) {
  const double b0 = 1 - l.b1 - l.b2;
  double u = b0 * cuv[0][0] + l.b1 * cuv[1][0] + l.b2 * cuv[2][0];
  double v = b0 * cuv[0][1] + l.b1 * cuv[1][1] + l.b2 * cuv[2][1];
  u = std::clamp(u, 0.0, 1.0);
  v = std::clamp(v, 0.0, 1.0);
  if (u + v > 1) {
    const double t = u + v;
    u /= t;
    v /= t;
  }
  return {u, v};
}

// The unit normal of input face f (zero if it is degenerate).
Vec3 input_face_normal(const TriangleMesh& input, uint32_t f) {
  const auto& tri = input.triangles[f];
  const auto& pa = input.positions[tri[0]];
  const auto& pb = input.positions[tri[1]];
  const auto& pc = input.positions[tri[2]];
  const Vec3 A{pa[0], pa[1], pa[2]}, B{pb[0], pb[1], pb[2]}, C{pc[0], pc[1], pc[2]};
  return normalized(cross(B - A, C - A));
}

}  // namespace

InputMapping::InputMapping(const SurfaceMesh& mesh) : face_(mesh.input_face) {
  store(mesh.corner_uv);
}

InputMapping InputMapping::take(SurfaceMesh& mesh) {
  InputMapping m;
  m.face_ = std::move(mesh.input_face);
  mesh.input_face = {};
  m.store(mesh.corner_uv);
  std::vector<CornerUV>().swap(mesh.corner_uv);
  return m;
}

void InputMapping::store(const std::vector<CornerUV>& uv) {
  if (fits(uv, 15, 65535.0)) {
    bits_ = 16;
    quantise(uv, 15, q16_);
  } else if (fits(uv, 31, 4294967295.0)) {
    bits_ = 32;
    quantise(uv, 31, q32_);
  } else {
    bits_ = 64;
    exact_ = uv;
  }
}

InputMapping::CornerUV InputMapping::corner_uv(size_t t) const {
  if (bits_ == 16) return dequantise(q16_.data() + 6 * t, 15);
  if (bits_ == 32) return dequantise(q32_.data() + 6 * t, 31);
  return exact_[t];
}

WorkingLocations detach_from_walker(const SurfaceWalker& walker, const InputMapping& map,
                                    const TriangleMesh& input, std::vector<SurfaceLocation>&& loc,
                                    ThreadPool& pool) {
  WorkingLocations w;
  w.loc = std::move(loc);
  pool.parallel_for(int64_t(w.loc.size()), kChunk, [&](int64_t b, int64_t e, int64_t) {
    for (int64_t s = b; s < e; ++s) w.loc[size_t(s)].tri = walker.external(w.loc[size_t(s)].tri);
  });
  for (size_t s = 0; s < w.loc.size(); ++s) {
    const uint32_t wt = w.loc[s].tri;
    if (sqnorm(input_face_normal(input, map.face(wt))) == 0)
      w.fallback_normal.emplace_back(uint32_t(s), walker.normal(walker.internal(wt)));
  }
  return w;
}

PointHierarchy map_to_input(const WorkingLocations& w, const InputMapping& map,
                            const TriangleMesh& input, ThreadPool& pool) {
  const size_t n = w.loc.size();
  PointHierarchy out;
  out.resize(n);
  // In fixing order: neighbouring points touch neighbouring memory.
  pool.parallel_for(int64_t(n), kChunk, [&](int64_t b, int64_t e, int64_t) {
    for (int64_t s = b; s < e; ++s) {
      const SurfaceLocation& l = w.loc[size_t(s)];
      const uint32_t wt = l.tri;
      const auto [u, v] = input_uv(map.corner_uv(wt), l);
      const uint32_t f = map.face(wt);
      const auto& tri = input.triangles[f];
      const auto& pa = input.positions[tri[0]];
      const auto& pb = input.positions[tri[1]];
      const auto& pc = input.positions[tri[2]];
      const Vec3 A{pa[0], pa[1], pa[2]}, B{pb[0], pb[1], pb[2]}, C{pc[0], pc[1], pc[2]};
      const Vec3 P = A + (B - A) * u + (C - A) * v;
      Vec3 nrm = input_face_normal(input, f);
      if (sqnorm(nrm) == 0) {
        const auto it = std::lower_bound(
            w.fallback_normal.begin(), w.fallback_normal.end(), uint32_t(s),
            [](const std::pair<uint32_t, Vec3>& x, uint32_t i) { return x.first < i; });
        if (it != w.fallback_normal.end() && it->first == uint32_t(s)) nrm = it->second;
      }
      if (sqnorm(nrm) == 0) nrm = {0, 0, 1};
      out.position[size_t(s)] = {float(P.x), float(P.y), float(P.z)};
      out.normal[size_t(s)] = {float(nrm.x), float(nrm.y), float(nrm.z)};
      float uf = float(u), vf = float(v);
      if (uf + vf > 1.0f) vf = std::max(0.0f, 1.0f - uf);
      out.uv[size_t(s)] = {uf, vf};
      out.face[size_t(s)] = int32_t(f);
    }
  });
  return out;
}

PointHierarchy map_to_input(const SurfaceWalker& walker, const InputMapping& map,
                            const TriangleMesh& input, const std::vector<SurfaceLocation>& loc,
                            ThreadPool& pool) {
  std::vector<SurfaceLocation> copy = loc;
  return map_to_input(detach_from_walker(walker, map, input, std::move(copy), pool), map, input,
                      pool);
}

}  // namespace stipple
