#include "mesh/subdivision.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "errors/errors.h"

namespace stipple {
namespace {

using Tri = std::array<uint32_t, 3>;
using UV = std::array<double, 2>;
using CornerUV = std::array<UV, 3>;

constexpr uint32_t kNone = std::numeric_limits<uint32_t>::max();
constexpr uint32_t kMarked = kNone - 1;  // marked for splitting, midpoint not made yet
constexpr int kMaxRounds = 200;          // far beyond any real need: halving 200 times

UV mid(const UV& a, const UV& b) { return {0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1])}; }

// One record per working triangle and per edge, so that the random accesses of the closure and
// the split touch one cache line each rather than one per array.
struct Face {
  Tri v;            // corners
  Tri e;            // e[k]: the edge between corners k and k + 1
  uint32_t input;   // input triangle it lies on
  uint8_t longest;  // index k of its longest edge
  uint8_t queued;   // to be split this round
};
struct Edge {
  uint32_t v0, v1;                   // end points
  uint32_t mid = kNone;              // midpoint vertex once split, kMarked while marked
  uint32_t half = kNone;             // halves: `half` is (v0, mid), `half + 1` is (mid, v1)
  uint32_t tri[2] = {kNone, kNone};  // the triangles on it (kNone where fewer)
};

// The working state. A split triangle's first child takes its index and the others go to the
// end, so triangles that are not split cost nothing. Edges split in an earlier round stay in the
// array (no live triangle refers to them); the waste is bounded by the geometric growth.
struct Work {
  std::vector<Vec3> pos;
  std::vector<Face> face;
  std::vector<CornerUV> uv;
  std::vector<Edge> edge;

  uint32_t new_edge(uint32_t a, uint32_t b) {
    edge.push_back(Edge{a, b});
    return uint32_t(edge.size() - 1);
  }
  // The half of split edge e that ends at vertex x.
  uint32_t half(uint32_t e, uint32_t x) const {
    return edge[e].v0 == x ? edge[e].half : edge[e].half + 1;
  }
  // Records that triangle t lies on edge e, in place of `old` (kNone: in a free slot).
  void attach(uint32_t e, uint32_t t, uint32_t old) {
    uint32_t* s = edge[e].tri;
    if (s[0] == old) {
      s[0] = t;
    } else if (s[1] == old) {
      s[1] = t;
    } else {
      throw Internal("subdivision: edge adjacency is inconsistent");
    }
  }
  // Room for n triangles, growing geometrically (one copy per doubling, not per round).
  void reserve(size_t n) {
    if (face.capacity() >= n) return;
    n = std::max(n, 2 * face.capacity());
    face.reserve(n);
    uv.reserve(n);
  }
};

struct Limits {
  double area = 0;  // 0 = off
};

// Index (0..2) of the longest edge of the triangle with corners p (edge k joins corners k and
// k + 1); ties go to the edge with the smaller sorted vertex pair so the choice depends on the
// mesh alone.
uint8_t longest_edge(const Tri& t, const Vec3& a, const Vec3& b, const Vec3& c) {
  const double l[3] = {sqnorm(b - a), sqnorm(c - b), sqnorm(a - c)};
  int k = 0;
  for (int i = 1; i < 3; ++i) {
    if (l[i] > l[k]) {
      k = i;
    } else if (l[i] == l[k]) {
      auto pi = std::minmax(t[i], t[(i + 1) % 3]);
      auto pk = std::minmax(t[k], t[(k + 1) % 3]);
      if (pi < pk) k = i;
    }
  }
  return uint8_t(k);
}

uint8_t longest_edge(const std::vector<Vec3>& pos, const Tri& t) {
  return longest_edge(t, pos[t[0]], pos[t[1]], pos[t[2]]);
}

// Whether triangle f is over a limit.
bool exceeds(const std::vector<Vec3>& pos, const Face& f, const Limits& lim) {
  const Vec3& a = pos[f.v[0]];
  const Vec3& b = pos[f.v[1]];
  const Vec3& c = pos[f.v[2]];
  return lim.area > 0 && 0.25 * sqnorm(cross(b - a, c - a)) > lim.area * lim.area;
}

[[noreturn]] void too_many(int64_t n) {
  throw InvalidInput("subdivision needs more than " + std::to_string(kMaxSubdivisionFaces) +
                     " faces (at least " + std::to_string(n) +
                     "); raise the face area or edge length limit");
}

void build_edges(Work& w) {
  const size_t n = w.face.size();
  std::vector<std::pair<uint64_t, uint32_t>> keys(3 * n);  // (sorted vertex pair, slot 3t + k)
  for (size_t t = 0; t < n; ++t)
    for (int k = 0; k < 3; ++k) {
      auto [lo, hi] = std::minmax(w.face[t].v[k], w.face[t].v[(k + 1) % 3]);
      keys[3 * t + k] = {(uint64_t(lo) << 32) | hi, uint32_t(3 * t + k)};
    }
  std::sort(keys.begin(), keys.end());
  for (size_t i = 0; i < keys.size(); ++i) {
    if (i == 0 || keys[i].first != keys[i - 1].first)
      w.new_edge(uint32_t(keys[i].first >> 32), uint32_t(keys[i].first));
    const uint32_t e = uint32_t(w.edge.size() - 1), t = keys[i].second / 3;
    w.face[t].e[keys[i].second % 3] = e;
    uint32_t* on = w.edge[e].tri;
    if (on[0] == kNone) {
      on[0] = t;
    } else if (on[1] == kNone) {
      on[1] = t;
    } else {
      throw InvalidInput("subdivision: the edge between vertices " + std::to_string(w.edge[e].v0) +
                         " and " + std::to_string(w.edge[e].v1) + " has more than two triangles");
    }
  }
}

// Splits triangle t along its marked edges (its longest edge is one of them). The first child
// takes index t; the children's indices go to `created`.
void split_triangle(Work& w, uint32_t t, std::vector<uint32_t>& created) {
  const Face F = w.face[t];
  const CornerUV U = w.uv[t];
  const int k = F.longest, k1 = (k + 1) % 3, k2 = (k + 2) % 3;
  const uint32_t eab = F.e[k], ebc = F.e[k1], eca = F.e[k2];
  const uint32_t m = w.edge[eab].mid, p = w.edge[ebc].mid, q = w.edge[eca].mid;
  if (m == kNone) throw Internal("subdivision: marking is not closed");
  // Longest edge ab split at m; bc at p and ca at q when marked too.
  const uint32_t a = F.v[k], b = F.v[k1], c = F.v[k2];
  const Vec3 pa = w.pos[a], pb = w.pos[b], pc = w.pos[c];
  const Vec3 pm = w.pos[m];
  const UV &ua = U[k], &ub = U[k1], &uc = U[k2];
  const UV um = mid(ua, ub);
  bool first = true;
  auto emit = [&](const Tri& v, const Tri& e, const CornerUV& uv, const Vec3& p0, const Vec3& p1,
                  const Vec3& p2) {
    uint32_t id = t;
    const Face child{v, e, F.input, longest_edge(v, p0, p1, p2), 0};
    if (first) {
      w.face[t] = child;
      w.uv[t] = uv;
      first = false;
    } else {
      id = uint32_t(w.face.size());
      w.face.push_back(child);
      w.uv.push_back(uv);
    }
    for (uint32_t ce : e) {
      // A parent edge that was not split changes owner; halves and inner edges gain one.
      const bool parent_edge = ce == F.e[0] || ce == F.e[1] || ce == F.e[2];
      w.attach(ce, id, parent_edge ? t : kNone);
    }
    created.push_back(id);
  };
  const uint32_t am = w.half(eab, a), mb = w.half(eab, b);
  const uint32_t i1 = w.new_edge(c, m);
  if (q == kNone) {
    emit({a, m, c}, {am, i1, eca}, {ua, um, uc}, pa, pm, pc);
  } else {
    const UV uq = mid(uc, ua);
    const Vec3 pq = w.pos[q];
    const uint32_t i3 = w.new_edge(m, q);
    emit({a, m, q}, {am, i3, w.half(eca, a)}, {ua, um, uq}, pa, pm, pq);
    emit({q, m, c}, {i3, i1, w.half(eca, c)}, {uq, um, uc}, pq, pm, pc);
  }
  if (p == kNone) {
    emit({m, b, c}, {mb, ebc, i1}, {um, ub, uc}, pm, pb, pc);
  } else {
    const UV up = mid(ub, uc);
    const Vec3 pp = w.pos[p];
    const uint32_t i2 = w.new_edge(m, p);
    emit({m, b, p}, {mb, w.half(ebc, b), i2}, {um, ub, up}, pm, pb, pp);
    emit({m, p, c}, {i2, w.half(ebc, c), i1}, {um, up, uc}, pm, pp, pc);
  }
}

// One round: mark the longest edge of every candidate over a limit, close the marking, split.
// Only triangles made in the previous round can be over a limit (the others did not change), so
// they are the next candidates. Returns false when nothing was marked.
bool refine_round(Work& w, const Limits& lim, std::vector<uint32_t>& candidates) {
  std::vector<uint32_t> marked, split;  // in marking order, which is deterministic
  size_t next = 0;                      // marked[next..] still to close
  auto mark = [&](uint32_t e) {
    if (w.edge[e].mid != kNone) return;
    w.edge[e].mid = kMarked;
    marked.push_back(e);
  };
  for (uint32_t t : candidates) {
    const Face& f = w.face[t];
    if (exceeds(w.pos, f, lim)) mark(f.e[f.longest]);
  }
  if (marked.empty()) return false;
  // Closure: a triangle with a marked edge gets its longest edge marked too. Queue the triangles
  // on marked edges for splitting on the way.
  int64_t n_out = int64_t(w.face.size());
  while (next < marked.size()) {
    const uint32_t e = marked[next++];
    for (uint32_t u : w.edge[e].tri) {
      if (u == kNone) continue;
      ++n_out;  // a triangle with j marked edges becomes j + 1 triangles
      Face& f = w.face[u];
      if (!f.queued) {
        f.queued = 1;
        split.push_back(u);
      }
      mark(f.e[f.longest]);
    }
  }
  if (n_out > kMaxSubdivisionFaces) too_many(n_out);

  // Midpoints in marking order (the closure visits the mesh locally, from the candidates on).
  const size_t pos_needed = w.pos.size() + marked.size();
  if (w.pos.capacity() < pos_needed) w.pos.reserve(std::max(pos_needed, 2 * w.pos.capacity()));
  const size_t edges_needed = w.edge.size() + 2 * marked.size() + 3 * split.size();
  if (w.edge.capacity() < edges_needed)
    w.edge.reserve(std::max(edges_needed, 2 * w.edge.capacity()));
  for (uint32_t e : marked) {
    const uint32_t v0 = w.edge[e].v0, v1 = w.edge[e].v1;
    const uint32_t m = uint32_t(w.pos.size());
    w.pos.push_back((w.pos[v0] + w.pos[v1]) * 0.5);
    w.edge[e].mid = m;
    w.edge[e].half = w.new_edge(v0, m);
    w.new_edge(m, v1);
  }

  w.reserve(size_t(n_out));
  candidates.clear();
  for (uint32_t t : split) split_triangle(w, t, candidates);
  return true;
}

}  // namespace

SubdivisionResult subdivide(const TriangleMesh& input, const SubdivisionParams& params) {
  auto valid_limit = [](double x) { return std::isfinite(x) && x >= 0; };
  if (!valid_limit(params.max_face_area))
    throw InvalidInput("subdivision: max_face_area must be a finite number >= 0");
  const size_t nv = input.positions.size();
  for (size_t t = 0; t < input.triangles.size(); ++t)
    for (uint32_t v : input.triangles[t])
      if (v >= nv)
        throw InvalidInput("subdivision: triangle " + std::to_string(t) + " refers to vertex " +
                           std::to_string(v) + " of " + std::to_string(nv));

  SubdivisionResult result;
  result.faces_in = int64_t(input.triangles.size());
  Limits lim{params.max_face_area};

  Work w;
  w.pos.reserve(nv);
  for (const auto& p : input.positions) w.pos.push_back({p[0], p[1], p[2]});
  const size_t n = input.triangles.size();
  w.face.resize(n);
  bool any = false;
  double area = 0;
  for (size_t t = 0; t < n; ++t) {
    Face& f = w.face[t];
    f.v = input.triangles[t];
    f.input = uint32_t(t);
    f.longest = longest_edge(w.pos, f.v);
    f.queued = 0;
    any = any || exceeds(w.pos, f, lim);
    area += 0.5 * norm(cross(w.pos[f.v[1]] - w.pos[f.v[0]], w.pos[f.v[2]] - w.pos[f.v[0]]));
  }
  // Nothing over the limits: the working mesh is the input mesh.
  if (!any) {
    result.mesh = make_surface_mesh(input);
    result.faces_out = result.faces_in;
    return result;
  }
  // A lower bound on the output count, to refuse before the work: each output face holds at most
  // max_face_area.
  double needed = 0;
  if (lim.area > 0) needed = area / lim.area;
  if (needed > double(kMaxSubdivisionFaces)) too_many(int64_t(std::min(needed, 9e18)));

  w.uv.assign(n, {{{0.0, 0.0}, {1.0, 0.0}, {0.0, 1.0}}});
  build_edges(w);

  std::vector<uint32_t> candidates(n);
  for (size_t t = 0; t < n; ++t) candidates[t] = uint32_t(t);
  while (refine_round(w, lim, candidates)) {
    if (++result.rounds > kMaxRounds)
      throw Internal("subdivision did not converge in " + std::to_string(kMaxRounds) + " rounds");
  }

  SurfaceMesh& out = result.mesh;
  out.positions = std::move(w.pos);
  out.triangles.resize(w.face.size());
  out.input_face.resize(w.face.size());
  for (size_t t = 0; t < w.face.size(); ++t) {
    out.triangles[t] = w.face[t].v;
    out.input_face[t] = w.face[t].input;
  }
  out.corner_uv = std::move(w.uv);
  result.faces_out = int64_t(out.triangles.size());
  return result;
}

}  // namespace stipple
