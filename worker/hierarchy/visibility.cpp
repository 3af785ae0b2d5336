#include "hierarchy/visibility.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "geometry/vec3.h"
#include "hierarchy/spatial_hash.h"
#include "hierarchy/surface_walk.h"

namespace stipple {
namespace {

Vec3 vec(const std::array<float, 3>& p) { return {p[0], p[1], p[2]}; }

uint32_t find(std::vector<uint32_t>& up, uint32_t x) {
  while (up[x] != x) x = up[x] = up[up[x]];
  return x;
}

// Part of every triangle (numbered by first triangle) and whether each part is closed.
struct Parts {
  std::vector<uint32_t> of_triangle;
  std::vector<uint8_t> closed;
};

Parts find_parts(const TriangleMesh& m) {
  std::vector<uint32_t> up(m.positions.size());
  std::iota(up.begin(), up.end(), 0u);
  for (const auto& t : m.triangles) {
    const uint32_t a = find(up, t[0]);
    up[find(up, t[1])] = a;
    up[find(up, t[2])] = a;
  }
  Parts parts;
  std::vector<uint32_t> id(m.positions.size(), UINT32_MAX);
  parts.of_triangle.resize(m.triangles.size());
  for (size_t t = 0; t < m.triangles.size(); ++t) {
    uint32_t& k = id[find(up, m.triangles[t][0])];
    if (k == UINT32_MAX) {
      k = uint32_t(parts.closed.size());
      parts.closed.push_back(1);
    }
    parts.of_triangle[t] = k;
  }
  // Closed: every edge of the part used by exactly two of its triangles.
  std::vector<uint64_t> edges;
  edges.reserve(3 * m.triangles.size());
  for (const auto& t : m.triangles)
    for (int i = 0; i < 3; ++i) {
      const uint32_t a = t[size_t(i)], b = t[size_t((i + 1) % 3)];
      edges.push_back(uint64_t(std::min(a, b)) << 32 | std::max(a, b));
    }
  std::sort(edges.begin(), edges.end());
  for (size_t i = 0; i < edges.size();) {
    size_t j = i;
    while (j < edges.size() && edges[j] == edges[i]) ++j;
    if (j - i != 2) parts.closed[id[find(up, uint32_t(edges[i] >> 32))]] = 0;
    i = j;
  }
  return parts;
}

// Ray-parity inside test against one closed part: its triangles binned on a grid in the plane
// normal to a fixed, generic ray direction (no axis or diagonal of generated meshes).
class PartRays {
 public:
  static constexpr double kDir[3] = {0.2357022603955158, 0.4714045207910317, 0.8498365855987975};

  PartRays(const TriangleMesh& m, std::vector<uint32_t> tris) : m_(m), tri_(std::move(tris)) {
    d_ = normalized(Vec3{kDir[0], kDir[1], kDir[2]});
    e1_ = normalized(cross(d_, Vec3{1, 0, 0}));
    e2_ = cross(d_, e1_);
    lo_[0] = lo_[1] = INFINITY;
    hi_[0] = hi_[1] = -INFINITY;
    for (uint32_t t : tri_)
      for (uint32_t v : m_.triangles[t]) {
        const Vec3 p = vec(m_.positions[v]);
        const double u[2] = {dot(p, e1_), dot(p, e2_)};
        for (int k = 0; k < 2; ++k) {
          lo_[k] = std::min(lo_[k], u[k]);
          hi_[k] = std::max(hi_[k], u[k]);
        }
        lo3_ = {std::min(lo3_.x, p.x), std::min(lo3_.y, p.y), std::min(lo3_.z, p.z)};
        hi3_ = {std::max(hi3_.x, p.x), std::max(hi3_.y, p.y), std::max(hi3_.z, p.z)};
      }
    g_ = std::clamp(int(std::ceil(std::sqrt(double(tri_.size())))), 1, 512);
    start_.assign(size_t(g_) * size_t(g_) + 1, 0);
    for (int pass = 0; pass < 2; ++pass) {
      std::vector<uint32_t> fill(start_.begin(), start_.end() - 1);
      if (pass == 1) bin_.resize(start_.back());
      for (uint32_t t : tri_) {
        int c0[2], c1[2];
        cell_range(t, c0, c1);
        for (int x = c0[0]; x <= c1[0]; ++x)
          for (int y = c0[1]; y <= c1[1]; ++y) {
            const size_t c = size_t(x) * size_t(g_) + size_t(y);
            if (pass == 0)
              ++start_[c + 1];
            else
              bin_[fill[c]++] = t;
          }
      }
      if (pass == 0)
        for (size_t c = 1; c < start_.size(); ++c) start_[c] += start_[c - 1];
    }
  }
  Vec3 lo() const { return lo3_; }
  Vec3 hi() const { return hi3_; }

  bool inside(const Vec3& q) const {
    if (q.x < lo3_.x || q.y < lo3_.y || q.z < lo3_.z || q.x > hi3_.x || q.y > hi3_.y ||
        q.z > hi3_.z)
      return false;
    const double u = dot(q, e1_), v = dot(q, e2_);
    const size_t c = size_t(cell(u, 0)) * size_t(g_) + size_t(cell(v, 1));
    int crossings = 0;
    for (uint32_t k = start_[c]; k < start_[c + 1]; ++k) {
      const auto& t = m_.triangles[bin_[k]];
      const Vec3 a = vec(m_.positions[t[0]]), b = vec(m_.positions[t[1]]),
                 cc = vec(m_.positions[t[2]]);
      const double au = dot(a, e1_) - u, av = dot(a, e2_) - v, bu = dot(b, e1_) - u,
                   bv = dot(b, e2_) - v, cu = dot(cc, e1_) - u, cv = dot(cc, e2_) - v;
      const double w0 = au * bv - av * bu, w1 = bu * cv - bv * cu, w2 = cu * av - cv * au;
      if (!((w0 > 0 && w1 > 0 && w2 > 0) || (w0 < 0 && w1 < 0 && w2 < 0))) continue;
      const Vec3 n = cross(b - a, cc - a);
      const double dn = dot(d_, n);
      if (dn == 0) continue;
      if (dot(a - q, n) / dn > 0) ++crossings;
    }
    return crossings % 2 == 1;
  }

 private:
  int cell(double x, int k) const {
    const double span = hi_[k] - lo_[k];
    if (!(span > 0)) return 0;
    return std::clamp(int((x - lo_[k]) / span * g_), 0, g_ - 1);
  }
  void cell_range(uint32_t t, int* c0, int* c1) const {
    double lo[2] = {INFINITY, INFINITY}, hi[2] = {-INFINITY, -INFINITY};
    for (uint32_t v : m_.triangles[t]) {
      const Vec3 p = vec(m_.positions[v]);
      const double u[2] = {dot(p, e1_), dot(p, e2_)};
      for (int k = 0; k < 2; ++k) {
        lo[k] = std::min(lo[k], u[k]);
        hi[k] = std::max(hi[k], u[k]);
      }
    }
    for (int k = 0; k < 2; ++k) {
      c0[k] = cell(lo[k], k);
      c1[k] = cell(hi[k], k);
    }
  }

  const TriangleMesh& m_;
  std::vector<uint32_t> tri_;
  Vec3 d_, e1_, e2_;
  double lo_[2], hi_[2];
  Vec3 lo3_{INFINITY, INFINITY, INFINITY}, hi3_{-INFINITY, -INFINITY, -INFINITY};
  int g_ = 1;
  std::vector<uint32_t> start_, bin_;
};

double triangle_area(const TriangleMesh& m, size_t t) {
  const auto& tr = m.triangles[t];
  const Vec3 a = vec(m.positions[tr[0]]), b = vec(m.positions[tr[1]]), c = vec(m.positions[tr[2]]);
  return 0.5 * norm(cross(b - a, c - a));
}

}  // namespace

VisibilityResult find_hidden_faces(const TriangleMesh& mesh, const VisibilityParams& p) {
  VisibilityResult r;
  const size_t nt = mesh.triangles.size();
  for (size_t t = 0; t < nt; ++t) r.area += triangle_area(mesh, t);
  r.visible_area = r.area;
  if (nt == 0) return r;
  const Parts parts = find_parts(mesh);
  r.parts = int64_t(parts.closed.size());
  for (uint8_t c : parts.closed) r.closed_parts += c;
  if (r.parts < 2 || r.closed_parts == 0) return r;

  // Probes: centroids moved off the surface along the unit normal.
  Vec3 lo{INFINITY, INFINITY, INFINITY}, hi = -lo;
  for (const auto& q : mesh.positions) {
    lo = {std::min<double>(lo.x, q[0]), std::min<double>(lo.y, q[1]), std::min<double>(lo.z, q[2])};
    hi = {std::max<double>(hi.x, q[0]), std::max<double>(hi.y, q[1]), std::max<double>(hi.z, q[2])};
  }
  const double diag = norm(hi - lo), off = p.offset * diag;
  std::vector<Vec3> probe(nt);
  for (size_t t = 0; t < nt; ++t) {
    const auto& tr = mesh.triangles[t];
    const Vec3 a = vec(mesh.positions[tr[0]]), b = vec(mesh.positions[tr[1]]),
               c = vec(mesh.positions[tr[2]]);
    probe[t] = (a + b + c) / 3.0 + normalized(cross(b - a, c - a)) * off;
  }
  SpatialHash grid;
  grid.build(probe, std::max(diag / 64, 1e-30));
  std::vector<std::vector<uint32_t>> members(parts.closed.size());
  for (size_t t = 0; t < nt; ++t)
    if (parts.closed[parts.of_triangle[t]]) members[parts.of_triangle[t]].push_back(uint32_t(t));

  std::vector<uint8_t> hidden(nt, 0);
  for (size_t b = 0; b < members.size(); ++b) {
    if (members[b].empty()) continue;
    const PartRays rays(mesh, std::move(members[b]));
    const Vec3 centre = (rays.lo() + rays.hi()) * 0.5;
    grid.for_each_within(centre, 0.5 * norm(rays.hi() - rays.lo()), [&](uint32_t t, double) {
      if (!hidden[t] && parts.of_triangle[t] != b && rays.inside(probe[t])) hidden[t] = 1;
    });
  }
  for (size_t t = 0; t < nt; ++t) r.hidden_faces += hidden[t];
  if (r.hidden_faces == 0 || r.hidden_faces == int64_t(nt)) {
    r.hidden_faces = 0;
    return r;
  }
  for (size_t t = 0; t < nt; ++t)
    if (hidden[t]) r.visible_area -= triangle_area(mesh, t);
  r.hidden = std::move(hidden);
  return r;
}

SurfaceMesh visible_part(const SurfaceMesh& working, const std::vector<uint8_t>& hidden) {
  if (hidden.empty()) return working;
  SurfaceMesh out;
  out.positions = working.positions;
  for (size_t t = 0; t < working.triangles.size(); ++t) {
    if (hidden[working.input_face[t]]) continue;
    out.triangles.push_back(working.triangles[t]);
    out.input_face.push_back(working.input_face[t]);
    out.corner_uv.push_back(working.corner_uv[t]);
  }
  return out;
}

std::vector<uint8_t> seams_of_hidden_faces(const SurfaceMesh& working, const TriangleMesh& input,
                                           const std::vector<uint32_t>& edge_nb) {
  std::vector<uint8_t> present(input.triangles.size(), 0);
  for (uint32_t f : working.input_face) present[f] = 1;
  if (std::all_of(present.begin(), present.end(), [](uint8_t x) { return x != 0; })) return {};
  // Input edges (vertex pair, triangle), sorted: the triangles on each edge are adjacent entries.
  std::vector<std::pair<uint64_t, uint32_t>> edges;
  edges.reserve(3 * input.triangles.size());
  for (size_t f = 0; f < input.triangles.size(); ++f)
    for (int i = 0; i < 3; ++i) {
      const uint32_t a = input.triangles[f][size_t(i)], b = input.triangles[f][size_t((i + 1) % 3)];
      edges.push_back({uint64_t(std::min(a, b)) << 32 | std::max(a, b), uint32_t(f)});
    }
  std::sort(edges.begin(), edges.end());
  // The other triangle across input edge (a, b) of face f, or UINT32_MAX (boundary, complex).
  auto across = [&](uint32_t f, uint32_t a, uint32_t b) {
    const uint64_t key = uint64_t(std::min(a, b)) << 32 | std::max(a, b);
    auto it = std::lower_bound(edges.begin(), edges.end(), std::make_pair(key, uint32_t(0)));
    auto end = it;
    while (end != edges.end() && end->first == key) ++end;
    if (end - it != 2) return UINT32_MAX;
    return it->second == f ? (it + 1)->second : it->second;
  };
  constexpr double kEps = 1e-9;
  std::vector<uint8_t> seam(edge_nb.size(), 0);
  for (size_t t = 0; t < working.triangles.size(); ++t)
    for (int i = 0; i < 3; ++i) {
      if (edge_nb[3 * t + size_t(i)] != kNoTriangle) continue;
      const auto& p = working.corner_uv[t][size_t((i + 1) % 3)];
      const auto& q = working.corner_uv[t][size_t((i + 2) % 3)];
      int c0 = -1, c1 = -1;  // the input triangle's corners (A = 0, B = 1, C = 2) of the edge
      if (std::fabs(p[1]) < kEps && std::fabs(q[1]) < kEps)
        c0 = 0, c1 = 1;
      else if (std::fabs(p[0]) < kEps && std::fabs(q[0]) < kEps)
        c0 = 0, c1 = 2;
      else if (std::fabs(p[0] + p[1] - 1) < kEps && std::fabs(q[0] + q[1] - 1) < kEps)
        c0 = 1, c1 = 2;
      if (c0 < 0) continue;
      const uint32_t f = working.input_face[t];
      const uint32_t g = across(f, input.triangles[f][size_t(c0)], input.triangles[f][size_t(c1)]);
      if (g != UINT32_MAX && !present[g]) seam[3 * t + size_t(i)] = 1;
    }
  return seam;
}

TriangleMesh visible_part(const TriangleMesh& mesh, const std::vector<uint8_t>& hidden) {
  if (hidden.empty()) return mesh;
  TriangleMesh out;
  out.positions = mesh.positions;
  for (size_t t = 0; t < mesh.triangles.size(); ++t)
    if (!hidden[t]) out.triangles.push_back(mesh.triangles[t]);
  return out;
}

}  // namespace stipple
