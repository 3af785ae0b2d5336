#include "baseline/uniform_sampling.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "baseline/baseline_support.h"
#include "errors/errors.h"
#include "hierarchy/random.h"

namespace stipple {

PointHierarchy build_uniform_sampling(const TriangleMesh& input, const UniformSamplingParams& p) {
  if (p.points < 1) throw InvalidInput("uniform sampling: points must be >= 1");
  if (input.triangles.empty()) throw InvalidInput("uniform sampling: the mesh has no triangles");
  const size_t nt = input.triangles.size();
  // Cumulative areas: a face is drawn with probability proportional to its area.
  std::vector<double> cumulative(nt);
  double total = 0;
  for (size_t t = 0; t < nt; ++t) {
    for (uint32_t v : input.triangles[t])
      if (v >= input.positions.size())
        throw InvalidInput("uniform sampling: triangle index " + std::to_string(v) +
                           " out of range");
    const Vec3 a = baseline::corner(input, uint32_t(t), 0);
    const Vec3 b = baseline::corner(input, uint32_t(t), 1);
    const Vec3 c = baseline::corner(input, uint32_t(t), 2);
    total += 0.5 * norm(cross(b - a, c - a));
    cumulative[t] = total;
  }
  if (!(total > 0) || !std::isfinite(total))
    throw InvalidInput("uniform sampling: the mesh has no area");

  const size_t n = size_t(p.points);
  const std::vector<int32_t> level = baseline::halving_levels(n);
  PointHierarchy h;
  h.position.resize(n);
  h.normal.resize(n);
  h.radius.resize(n);
  h.level = level;
  h.face.resize(n);
  h.uv.resize(n);
  Rng rng(p.seed);
  for (size_t i = 0; i < n; ++i) {
    const double target = rng.uniform() * total;
    size_t t =
        size_t(std::upper_bound(cumulative.begin(), cumulative.end(), target) - cumulative.begin());
    t = std::min(t, nt - 1);
    // Uniform on the triangle: weights (1 - sqrt(r1), sqrt(r1) (1 - r2), sqrt(r1) r2).
    const double s = std::sqrt(rng.uniform()), r2 = rng.uniform();
    const auto uv = baseline::float_uv(s * (1.0 - r2), s * r2);
    const Vec3 q = baseline::point_on_face(input, uint32_t(t), uv[0], uv[1]);
    h.position[i] = {float(q.x), float(q.y), float(q.z)};
    h.normal[i] = baseline::face_normal(input, uint32_t(t));
    h.face[i] = int32_t(t);
    h.uv[i] = uv;
  }
  // Radius per level: the expected spacing of the prefix that ends with that level.
  for (size_t i = 0; i < n;) {
    size_t end = i;
    while (end < n && level[end] == level[i]) ++end;
    const float r = float(baseline::hex_spacing(total, double(end)));
    std::fill(h.radius.begin() + std::ptrdiff_t(i), h.radius.begin() + std::ptrdiff_t(end), r);
    i = end;
  }
  return h;
}

}  // namespace stipple
