#include "hierarchy/coverage.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>

#include "errors/errors.h"
#include "geometry/vec3.h"
#include "hierarchy/parallel.h"
#include "hierarchy/random.h"
#include "hierarchy/spacing.h"
#include "hierarchy/spatial_hash.h"

namespace stipple {
namespace {

constexpr int64_t kChunk = 4096;

Vec3 corner(const TriangleMesh& m, uint32_t t, int c) {
  const auto& p = m.positions[m.triangles[t][size_t(c)]];
  return {p[0], p[1], p[2]};
}

// m area-uniform probes, stratified: probe k sits in the triangle holding cumulative area
// (k + u) A / m, at a random point of it.
std::vector<Vec3> make_probes(const TriangleMesh& mesh, const std::vector<double>& cum, int64_t m,
                              uint64_t seed) {
  std::vector<Vec3> probes(static_cast<size_t>(m));
  Rng rng(seed);
  const double u = rng.uniform(), A = cum.back();
  size_t t = 0;
  for (int64_t k = 0; k < m; ++k) {
    const double at = (double(k) + u) * A / double(m);
    while (t + 1 < mesh.triangles.size() && cum[t + 1] <= at) ++t;
    Rng r(hash64(seed, uint64_t(k)));
    double a = r.uniform(), b = r.uniform();
    if (a + b > 1) a = 1 - a, b = 1 - b;
    const Vec3 p0 = corner(mesh, uint32_t(t), 0);
    probes[size_t(k)] =
        p0 + (corner(mesh, uint32_t(t), 1) - p0) * a + (corner(mesh, uint32_t(t), 2) - p0) * b;
  }
  return probes;
}

struct Segment {
  Vec3 a, b;
};

// Edges used by one triangle, or by more than two (the loader splits those into boundaries).
std::vector<Segment> boundary_segments(const TriangleMesh& mesh) {
  std::vector<std::pair<uint32_t, uint32_t>> e;
  e.reserve(mesh.triangles.size() * 3);
  for (const auto& t : mesh.triangles)
    for (int k = 0; k < 3; ++k) e.push_back(std::minmax(t[size_t(k)], t[size_t((k + 1) % 3)]));
  std::sort(e.begin(), e.end());
  std::vector<Segment> out;
  for (size_t i = 0; i < e.size();) {
    size_t j = i;
    while (j < e.size() && e[j] == e[i]) ++j;
    if (j - i != 2) {
      const auto& a = mesh.positions[e[i].first];
      const auto& b = mesh.positions[e[i].second];
      out.push_back({{a[0], a[1], a[2]}, {b[0], b[1], b[2]}});
    }
    i = j;
  }
  return out;
}

double segment_distance(const Vec3& q, const Segment& s) {
  const Vec3 d = s.b - s.a;
  const double l2 = sqnorm(d);
  const double t = l2 > 0 ? std::clamp(dot(q - s.a, d) / l2, 0.0, 1.0) : 0.0;
  return norm(q - (s.a + d * t));
}

// Whether points lie within w of a boundary segment: samples every w/2 along each segment, and an
// exact distance to the segments of the samples within w + w/2.
class BoundaryBand {
 public:
  BoundaryBand(const std::vector<Segment>& seg, double w) : seg_(seg), w_(w) {
    const double h = 0.5 * w;
    std::vector<Vec3> pts;
    for (uint32_t i = 0; i < seg.size(); ++i) {
      const int n = 1 + int(std::ceil(norm(seg[i].b - seg[i].a) / h));
      for (int k = 0; k <= n; ++k) {
        pts.push_back(seg[i].a + (seg[i].b - seg[i].a) * (double(k) / n));
        owner_.push_back(i);
      }
    }
    grid_.build(pts, 2 * (w + h));
  }
  bool contains(const Vec3& q) const {
    bool in = false;
    grid_.for_each_within(q, 1.5 * w_, [&](uint32_t j, double) {
      in = in || segment_distance(q, seg_[owner_[j]]) <= w_;
    });
    return in;
  }

 private:
  const std::vector<Segment>& seg_;
  double w_;
  std::vector<uint32_t> owner_;
  SpatialHash grid_;
};

void validate(const std::vector<std::array<float, 3>>& positions,
              const std::vector<int32_t>& level) {
  if (positions.size() != level.size())
    throw InvalidInput("measure_coverage: positions and levels differ in size");
  for (size_t i = 1; i < level.size(); ++i)
    if (level[i] > level[i - 1])
      throw InvalidInput("measure_coverage: levels increase along the array at point " +
                         std::to_string(i));
}

// Hole and band figures of the prefix pts[0, n).
PrefixCoverage measure_prefix(const std::vector<Vec3>& pts, size_t n, const TriangleMesh& mesh,
                              const std::vector<double>& cum, const std::vector<Segment>& seg,
                              const CoverageParams& p, ThreadPool& pool) {
  PrefixCoverage c;
  c.points = int64_t(n);
  const double A = cum.back(), dh = hex_spacing(A, double(n));
  const int64_t m = std::min<int64_t>(p.max_probes, int64_t(p.probes_per_point) * int64_t(n));
  const std::vector<Vec3> probes = make_probes(mesh, cum, m, derive_seed(p.seed, n, 1));
  SpatialHash grid;
  grid.build(pts.data(), n, 2 * dh);
  const bool band = !seg.empty() && int64_t(n) >= p.min_points;
  static const std::vector<Segment> kNone;
  const BoundaryBand bb(band ? seg : kNone, p.band * dh);
  const int64_t chunks = ThreadPool::num_chunks(m, kChunk);
  std::vector<double> worst(size_t(chunks), 0.0);
  std::vector<int64_t> in_band(size_t(chunks), 0);
  pool.parallel_for(m, kChunk, [&](int64_t b, int64_t e, int64_t ch) {
    std::vector<std::pair<double, uint32_t>> nn;
    for (int64_t k = b; k < e; ++k) {
      grid.nearest_hint(probes[size_t(k)], UINT32_MAX, 1, dh, nn);
      worst[size_t(ch)] = std::max(worst[size_t(ch)], nn[0].first);
      if (band) in_band[size_t(ch)] += bb.contains(probes[size_t(k)]);
    }
  });
  c.hole = std::sqrt(*std::max_element(worst.begin(), worst.end())) / dh;
  if (!band) return c;
  int64_t band_probes = 0;
  for (int64_t v : in_band) band_probes += v;
  for (size_t i = 0; i < n; ++i) c.band_points += bb.contains(pts[i]);
  c.band_area_fraction = double(band_probes) / double(m);
  const double f = c.band_area_fraction;
  if (band_probes > 0 && band_probes < m && c.band_points < int64_t(n))
    c.band_density = (double(c.band_points) / f) / (double(int64_t(n) - c.band_points) / (1 - f));
  return c;
}

}  // namespace

CoverageReport measure_coverage(const std::vector<std::array<float, 3>>& positions,
                                const std::vector<int32_t>& level, const TriangleMesh& mesh,
                                const CoverageParams& p) {
  validate(positions, level);
  std::vector<double> cum(mesh.triangles.size() + 1, 0.0);
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    const Vec3 a = corner(mesh, uint32_t(t), 0);
    cum[t + 1] = cum[t] + 0.5 * norm(cross(corner(mesh, uint32_t(t), 1) - a,
                                           corner(mesh, uint32_t(t), 2) - a));
  }
  if (!(cum.back() > 0)) throw InvalidInput("measure_coverage: the mesh has no area");
  std::vector<Vec3> pts(positions.size());
  for (size_t i = 0; i < pts.size(); ++i)
    pts[i] = {positions[i][0], positions[i][1], positions[i][2]};
  const std::vector<Segment> seg = boundary_segments(p.boundary_mesh ? *p.boundary_mesh : mesh);
  ThreadPool pool(p.threads);
  CoverageReport report;
  report.boundary_edges = int64_t(seg.size());
  for (size_t end = 0; end < pts.size();) {
    const int32_t L = level[end];
    while (end < pts.size() && level[end] == L) ++end;
    PrefixCoverage c = measure_prefix(pts, end, mesh, cum, seg, p, pool);
    c.level = L;
    report.probes = std::max(
        report.probes, int64_t(std::min<int64_t>(p.max_probes, p.probes_per_point * int64_t(end))));
    report.prefixes.push_back(c);
  }
  return report;
}

}  // namespace stipple
