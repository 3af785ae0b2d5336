#include "hierarchy/point_mapping.h"

#include <algorithm>

namespace stipple {
namespace {

constexpr int64_t kChunk = 2048;

// (u, v) of location l on its input face, clamped into the triangle.
std::array<double, 2> input_uv(const SurfaceMesh& mesh, uint32_t wt, const SurfaceLocation& l) {
  const auto& cuv = mesh.corner_uv[wt];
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

}  // namespace

PointHierarchy map_to_input(const SurfaceWalker& walker, const SurfaceMesh& mesh,
                            const TriangleMesh& input, const std::vector<SurfaceLocation>& loc,
                            ThreadPool& pool) {
  const size_t n = loc.size();
  PointHierarchy out;
  out.resize(n);
  // In fixing order: neighbouring points touch neighbouring memory.
  pool.parallel_for(int64_t(n), kChunk, [&](int64_t b, int64_t e, int64_t) {
    for (int64_t s = b; s < e; ++s) {
      const SurfaceLocation& l = loc[size_t(s)];
      const uint32_t wt = walker.external(l.tri);
      const auto [u, v] = input_uv(mesh, wt, l);
      const uint32_t f = mesh.input_face[wt];
      const auto& tri = input.triangles[f];
      const auto& pa = input.positions[tri[0]];
      const auto& pb = input.positions[tri[1]];
      const auto& pc = input.positions[tri[2]];
      const Vec3 A{pa[0], pa[1], pa[2]}, B{pb[0], pb[1], pb[2]}, C{pc[0], pc[1], pc[2]};
      const Vec3 P = A + (B - A) * u + (C - A) * v;
      Vec3 nrm = normalized(cross(B - A, C - A));
      if (sqnorm(nrm) == 0) nrm = walker.normal(l.tri);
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

}  // namespace stipple
