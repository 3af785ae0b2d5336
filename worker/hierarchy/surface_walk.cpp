#include "hierarchy/surface_walk.h"

#include <algorithm>
#include <cmath>

#include "hierarchy/memory_trace.h"
#include "hierarchy/spatial_hash.h"

namespace stipple {
namespace {
// Folds sharper than this turn the rest of a move into the next plane (SurfaceWalker::move).
// Measured in docs/ALGORITHM.md ("Creases and thin sheets").
constexpr double kUnfoldCos = 0.08715574274765817;  // cos 85 degrees
}  // namespace

std::vector<uint32_t> edge_neighbours(const SurfaceMesh& mesh) {
  const size_t nt = mesh.triangles.size(), nv = mesh.positions.size();
  // Half-edges bucketed by their smaller vertex; matched by the larger one inside the bucket.
  std::vector<uint32_t> start(nv + 1, 0);
  for (const auto& t : mesh.triangles)
    for (int i = 0; i < 3; ++i) ++start[std::min(t[(i + 1) % 3], t[(i + 2) % 3]) + 1];
  for (size_t v = 0; v < nv; ++v) start[v + 1] += start[v];
  std::vector<uint32_t> fill(start.begin(), start.end() - 1), half(3 * nt);
  for (size_t t = 0; t < nt; ++t)
    for (int i = 0; i < 3; ++i) {
      const auto& tr = mesh.triangles[t];
      half[fill[std::min(tr[(i + 1) % 3], tr[(i + 2) % 3])]++] = uint32_t(3 * t + i);
    }
  std::vector<uint32_t> nb(3 * nt, kNoTriangle);
  auto other = [&](uint32_t h) {
    const auto& tr = mesh.triangles[h / 3];
    const int i = int(h % 3);
    return std::max(tr[(i + 1) % 3], tr[(i + 2) % 3]);
  };
  // Sorted by the larger vertex, a bucket's half-edges of one edge stand together: an edge of
  // exactly two (of different triangles) is manifold. (Comparing all pairs of a bucket was
  // quadratic in a vertex's valence: minutes for a fan of 100,000 triangles.)
  for (size_t v = 0; v < nv; ++v) {
    const auto first = half.begin() + start[v], last = half.begin() + start[v + 1];
    std::sort(first, last, [&](uint32_t a, uint32_t b) {
      const uint32_t wa = other(a), wb = other(b);
      return wa != wb ? wa < wb : a < b;
    });
    for (auto run = first; run != last;) {
      auto end = run + 1;
      while (end != last && other(*end) == other(*run)) ++end;
      if (end - run == 2 && run[0] / 3 != run[1] / 3) {
        nb[run[0]] = run[1] / 3;
        nb[run[1]] = run[0] / 3;
      }
      run = end;
    }
  }
  return nb;
}

SurfaceWalker::SurfaceWalker(const SurfaceMesh& mesh, const std::vector<uint32_t>* edge_nb) {
  order_triangles(mesh);
  fill_triangles(mesh);
  std::vector<uint32_t> own;
  if (!edge_nb || edge_nb->size() != 3 * mesh.triangles.size()) {
    own = edge_neighbours(mesh);
    edge_nb = &own;
  }
  fill_adjacency(mesh, *edge_nb);
}

SurfaceWalker::SurfaceWalker(SurfaceMesh&& mesh, std::vector<uint32_t>&& edge_nb) {
  order_triangles(mesh);
  return_free_memory();  // the ordering's sort buffers, before the walker's own arrays
  if (edge_nb.size() != 3 * mesh.triangles.size()) edge_nb = edge_neighbours(mesh);
  fill_adjacency(mesh, edge_nb);
  std::vector<uint32_t>().swap(edge_nb);
  return_free_memory();
  fill_triangles(mesh);
  std::vector<Vec3>().swap(mesh.positions);
  std::vector<std::array<uint32_t, 3>>().swap(mesh.triangles);
}

void SurfaceWalker::order_triangles(const SurfaceMesh& mesh) {
  const size_t n = mesh.triangles.size();
  std::vector<Vec3> centroid(n);
  double mean_edge = 0;
  for (size_t t = 0; t < n; ++t) {
    const auto& tr = mesh.triangles[t];
    centroid[t] = (mesh.positions[tr[0]] + mesh.positions[tr[1]] + mesh.positions[tr[2]]) / 3.0;
    mean_edge += distance(mesh.positions[tr[0]], mesh.positions[tr[1]]);
  }
  mean_edge = n ? mean_edge / double(n) : 1.0;
  ext_of_int_ = spatial_order(centroid, 4 * mean_edge);
  std::vector<Vec3>().swap(centroid);  // 24 B per triangle less at the peak of the walker's build
  int_of_ext_.resize(n);
  for (size_t i = 0; i < n; ++i) int_of_ext_[ext_of_int_[i]] = uint32_t(i);
}

void SurfaceWalker::fill_triangles(const SurfaceMesh& mesh) {
  const size_t n = mesh.triangles.size();
  tri_.resize(n);
  for (size_t i = 0; i < n; ++i) {
    const auto& tr = mesh.triangles[ext_of_int_[i]];
    Tri& o = tri_[i];
    const Vec3 a = mesh.positions[tr[0]];
    const Vec3 e1 = mesh.positions[tr[1]] - a, e2 = mesh.positions[tr[2]] - a;
    for (int k = 0; k < 3; ++k) {
      o.a[k] = a[k];
      o.e1[k] = float(e1[k]);
      o.e2[k] = float(e2[k]);
    }
    const double g11 = dot(e1, e1), g12 = dot(e1, e2), g22 = dot(e2, e2);
    const double det = sqnorm(cross(e1, e2));  // = g11 g22 - g12^2 without the cancellation
    o.g11 = float(g11);
    o.g12 = float(g12);
    o.g22 = float(g22);
    o.inv_det = det > 1e-24 * (g11 * g22) && det > 0 ? float(1.0 / det) : 0.0f;
    if (!std::isfinite(o.inv_det)) o.inv_det = 0.0f;
  }
}

void SurfaceWalker::fill_adjacency(const SurfaceMesh& mesh, const std::vector<uint32_t>& nb) {
  const size_t n = mesh.triangles.size();
  adj_.resize(n);
  for (size_t i = 0; i < n; ++i) {
    const uint32_t t = ext_of_int_[i];
    const auto& cur = mesh.triangles[t];
    Adjacent& A = adj_[i];
    for (int e = 0; e < 3; ++e) {
      A.tri[e] = kNoTriangle;
      A.corner[e] = 0;
      const uint32_t o = nb[3 * t + e];
      if (o == kNoTriangle) continue;
      const auto& nxt = mesh.triangles[o];
      int j1 = -1, j2 = -1;
      for (int j = 0; j < 3; ++j) {
        if (nxt[j] == cur[(e + 1) % 3]) j1 = j;
        if (nxt[j] == cur[(e + 2) % 3]) j2 = j;
      }
      if (j1 < 0 || j2 < 0) continue;
      A.tri[e] = int_of_ext_[o];
      A.corner[e] = uint8_t(j1 | (j2 << 2));
    }
  }
}

Vec3 SurfaceWalker::normal(uint32_t tri) const {
  const Tri& t = tri_[tri];
  const Vec3 e1{t.e1[0], t.e1[1], t.e1[2]}, e2{t.e2[0], t.e2[1], t.e2[2]};
  return normalized(cross(e1, e2));
}

Vec3 SurfaceWalker::corner_of(const Tri& t, int i) {
  if (i == 0) return {};
  const float* e = i == 1 ? t.e1 : t.e2;
  return {e[0], e[1], e[2]};
}

// The rest d of a move leaving a triangle over its edge p -> q (corners relative to its corner 0)
// into `next` (code: which of next's corners hold p and q): across a fold sharper than
// 85 degrees the part of d across the edge is turned into next's plane at full length, as a
// geodesic would go on. Projected, it shrinks by the fold's cosine: at a 90-degree crease (the
// rim of a thin plate, a CAD edge) it vanished and pushed points stopped on the crease, which
// collected rows of them (docs/ALGORITHM.md, "Creases and thin sheets"). Gentler folds keep the
// projection (smooth meshes: the same moves as before).
Vec3 SurfaceWalker::unfold_across(const Vec3& d, const Vec3& p, const Vec3& q, const Tri& next,
                                  uint8_t code) {
  const Vec3 a = q - p;
  const double a2 = sqnorm(a);
  if (!(a2 > 0)) return d;
  const int np = code & 3, nq = (code >> 2) & 3, nr = 3 - np - nq;
  const Vec3 w_raw = corner_of(next, nr) - corner_of(next, np);
  const Vec3 w = w_raw - a * (dot(w_raw, a) / a2);  // in next's plane, across the edge, inwards
  const double wl = norm(w);
  const Vec3 along = a * (dot(d, a) / a2), across = d - along;
  const double cl = norm(across);
  if (!(wl > 0) || !(cl > 0) || dot(across, w) >= kUnfoldCos * cl * wl) return d;
  return along + w * (cl / wl);
}

SurfaceLocation SurfaceWalker::move(SurfaceLocation l, Vec3 d) const {
  int slide = -1;  // boundary edge of the current triangle the point slides along, if any
  for (int step = 0; step < 64; ++step) {
    const Tri& t = tri_[l.tri];
    if (t.inv_det == 0) return l;
    const Vec3 e1{t.e1[0], t.e1[1], t.e1[2]}, e2{t.e2[0], t.e2[1], t.e2[2]};
    double db[3];
    Vec3 moved;  // the 3D displacement db stands for
    if (slide < 0) {
      // Tangential part: solve d ~ x e1 + y e2 in the plane (least squares = projection).
      const double r1 = dot(d, e1), r2 = dot(d, e2);
      const double x = (double(t.g22) * r1 - double(t.g12) * r2) * double(t.inv_det);
      const double y = (double(t.g11) * r2 - double(t.g12) * r1) * double(t.inv_det);
      db[0] = -(x + y);
      db[1] = x;
      db[2] = y;
      moved = e1 * x + e2 * y;
    } else {
      // Along the boundary edge from corner p to corner q: b_p -= u, b_q += u.
      const int p = (slide + 1) % 3, q = (slide + 2) % 3;
      const Vec3 corner[3] = {Vec3{}, e1, e2};
      const Vec3 E = corner[q] - corner[p];
      const double u = sqnorm(E) > 0 ? dot(d, E) / sqnorm(E) : 0.0;
      db[slide] = 0;
      db[p] = -u;
      db[q] = u;
      moved = E * u;
    }
    const double b[3] = {1 - l.b1 - l.b2, l.b1, l.b2};
    double s = 1;
    int exit = -1;
    for (int i = 0; i < 3; ++i)
      if (db[i] < 0) {
        const double si = std::max(0.0, b[i]) / -db[i];
        if (si < s) {
          s = si;
          exit = i;
        }
      }
    double nb[3] = {b[0] + s * db[0], b[1] + s * db[1], b[2] + s * db[2]};
    if (exit < 0) {
      l.b1 = nb[1];
      l.b2 = nb[2];
      return l;
    }
    nb[exit] = 0;
    for (double& v : nb) v = std::max(0.0, v);
    const double sum = nb[0] + nb[1] + nb[2];
    for (double& v : nb) v /= sum;
    l.b1 = nb[1];
    l.b2 = nb[2];
    d = moved * (1 - s);  // the rest of the displacement
    if (sqnorm(d) == 0) return l;
    const Adjacent& A = adj_[l.tri];
    const uint32_t next = A.tri[exit];
    if (next == kNoTriangle) {
      // Boundary: slide along it with the tangential rest (a point pushed outward spreads along
      // the border instead of piling up at a corner). A second boundary edge at once: stop.
      if (slide >= 0 && s == 0) return l;
      slide = exit;
      continue;
    }
    // Re-express the point (on the shared edge) in the next triangle's corners.
    const uint8_t code = A.corner[exit];
    double w[3] = {0, 0, 0};
    w[code & 3] = nb[(exit + 1) % 3];
    w[(code >> 2) & 3] = nb[(exit + 2) % 3];
    d = unfold_across(d, corner_of(t, (exit + 1) % 3), corner_of(t, (exit + 2) % 3), tri_[next],
                      code);
    l.tri = next;
    l.b1 = w[1];
    l.b2 = w[2];
    slide = -1;
  }
  return l;
}

}  // namespace stipple
