#include "mesh/subdivision.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <functional>
#include <limits>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "errors/errors.h"
#include "hierarchy/parallel.h"

namespace stipple {
namespace {

using Tri = std::array<uint32_t, 3>;
using UV = std::array<double, 2>;
using CornerUV = std::array<UV, 3>;

constexpr uint32_t kNone = std::numeric_limits<uint32_t>::max();
constexpr uint32_t kMarked = kNone - 1;  // marked for splitting, midpoint not made yet
constexpr int kMaxRounds = 200;          // far beyond any real need: halving 200 times
constexpr int64_t kChunk = 16384;        // items per parallel chunk (fixed: not per thread count)

// An allocator whose resize leaves new elements uninitialised: the parallel loops that fill
// them are then the first to touch the pages (a serial zero fill was half of a round's time).
template <class T>
struct NoInit : std::allocator<T> {
  template <class U>
  struct rebind {
    using other = NoInit<U>;
  };
  NoInit() = default;
  template <class U>
  explicit NoInit(const NoInit<U>& /*other*/) {}
  template <class U, class... A>
  void construct(U* p, A&&... a) {
    if constexpr (sizeof...(A) == 0) {
      ::new (static_cast<void*>(p)) U;
    } else {
      ::new (static_cast<void*>(p)) U(std::forward<A>(a)...);
    }
  }
};
template <class T>
using Flat = std::vector<T, NoInit<T>>;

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
  uint32_t v0, v1;  // end points
  uint32_t mid;     // midpoint vertex once split, kMarked while marked, else kNone
  uint32_t half;    // halves: `half` is (v0, mid), `half + 1` is (mid, v1)
  uint32_t tri[2];  // the triangles on it (kNone where fewer)
};
Edge edge_between(uint32_t a, uint32_t b) { return Edge{a, b, kNone, kNone, {kNone, kNone}}; }

// The working state. A split triangle's first child takes its index and the others go to the
// end, so triangles that are not split cost nothing. Edges split in an earlier round stay in the
// array (no live triangle refers to them); the waste is bounded by the geometric growth.
struct Work {
  std::vector<Vec3> pos;
  Flat<Face> face;
  std::vector<CornerUV> uv;
  Flat<Edge> edge;
  Flat<uint32_t> rank;  // per triangle queued this round: its place in the split order
  ThreadPool* pool = nullptr;

  uint32_t new_edge(uint32_t a, uint32_t b) {
    edge.push_back(edge_between(a, b));
    return uint32_t(edge.size() - 1);
  }
  void parallel(size_t n, const std::function<void(int64_t, int64_t)>& fn) {
    pool->parallel_for(int64_t(n), kChunk, [&](int64_t b, int64_t e, int64_t) { fn(b, e); });
  }
  // The half of split edge e that ends at vertex x.
  uint32_t half(uint32_t e, uint32_t x) const {
    return edge[e].v0 == x ? edge[e].half : edge[e].half + 1;
  }
  // Records that triangle t lies on edge e in place of `old`. The split runs in parallel and the
  // other slot of a shared edge may be rewritten by the triangle across it meanwhile: relaxed
  // atomics make that well-defined (each slot has one writer, so the result is fixed).
  void attach(uint32_t e, uint32_t t, uint32_t old) {
    uint32_t* s = edge[e].tri;
    for (int k = 0; k < 2; ++k) {
      std::atomic_ref<uint32_t> slot(s[k]);
      if (slot.load(std::memory_order_relaxed) == old) {
        if (t != old) slot.store(t, std::memory_order_relaxed);
        return;
      }
    }
    throw Internal("subdivision: edge adjacency is inconsistent");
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
// takes index t, the others `face_at`, `face_at + 1`, ...; its new inner edges are `edge_at`, ...;
// the children's indices go to created[0..]. Everything it writes is its own, but for the slots of
// the edges it shares (see attach), so triangles split in parallel.
void split_triangle(Work& w, uint32_t t, uint32_t face_at, uint32_t edge_at, uint32_t* created) {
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
  int made = 0;
  auto emit = [&](const Tri& v, const Tri& e, const CornerUV& uv, const Vec3& p0, const Vec3& p1,
                  const Vec3& p2) {
    const uint32_t id = made == 0 ? t : face_at + uint32_t(made - 1);
    w.face[id] = Face{v, e, F.input, longest_edge(v, p0, p1, p2), 0};
    w.uv[id] = uv;
    // Parent edges and halves (preset to the parents, split_edges) change owner from t to the
    // child; inner edges gain one in a free slot.
    for (uint32_t ce : e) w.attach(ce, id, ce >= edge_at ? kNone : t);
    created[made++] = id;
  };
  uint32_t next_edge = edge_at;
  auto inner = [&](uint32_t v0, uint32_t v1) {
    w.edge[next_edge] = edge_between(v0, v1);
    return next_edge++;
  };
  const uint32_t am = w.half(eab, a), mb = w.half(eab, b);
  const uint32_t i1 = inner(c, m);
  if (q == kNone) {
    emit({a, m, c}, {am, i1, eca}, {ua, um, uc}, pa, pm, pc);
  } else {
    const UV uq = mid(uc, ua);
    const Vec3 pq = w.pos[q];
    const uint32_t i3 = inner(m, q);
    emit({a, m, q}, {am, i3, w.half(eca, a)}, {ua, um, uq}, pa, pm, pq);
    emit({q, m, c}, {i3, i1, w.half(eca, c)}, {uq, um, uc}, pq, pm, pc);
  }
  if (p == kNone) {
    emit({m, b, c}, {mb, ebc, i1}, {um, ub, uc}, pm, pb, pc);
  } else {
    const UV up = mid(ub, uc);
    const Vec3 pp = w.pos[p];
    const uint32_t i2 = inner(m, p);
    emit({m, b, p}, {mb, w.half(ebc, b), i2}, {um, ub, up}, pm, pb, pp);
    emit({m, p, c}, {i2, w.half(ebc, c), i1}, {um, up, uc}, pm, pp, pc);
  }
}

// Marks the longest edge of every candidate over a limit and closes the marking (a triangle with
// a marked edge gets its longest edge marked too), queueing the triangles on marked edges. The
// order of `marked` and `split` is the serial closure's, from the candidates on: it fixes every
// index the round creates. Returns the face count after the round.
int64_t mark_and_close(Work& w, const Limits& lim, const std::vector<uint32_t>& candidates,
                       std::vector<uint32_t>& marked, std::vector<uint32_t>& split) {
  std::vector<uint8_t> over(candidates.size());
  w.parallel(candidates.size(), [&](int64_t b, int64_t e) {
    for (int64_t i = b; i < e; ++i) over[i] = exceeds(w.pos, w.face[candidates[i]], lim);
  });
  auto mark = [&](uint32_t e) {
    if (w.edge[e].mid != kNone) return;
    w.edge[e].mid = kMarked;
    marked.push_back(e);
  };
  for (size_t i = 0; i < candidates.size(); ++i) {
    const Face& f = w.face[candidates[i]];
    if (over[i]) mark(f.e[f.longest]);
  }
  int64_t n_out = int64_t(w.face.size());
  for (size_t next = 0; next < marked.size(); ++next) {
    for (uint32_t u : w.edge[marked[next]].tri) {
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
  return n_out;
}

// Midpoints of the marked edges, in marking order, and their halves; each half starts out on the
// triangles of its edge, in split order (the order in which the serial split attached them).
void split_edges(Work& w, const std::vector<uint32_t>& marked) {
  const size_t pos0 = w.pos.size(), edge0 = w.edge.size();
  w.pos.resize(pos0 + marked.size());
  w.edge.resize(edge0 + 2 * marked.size());
  w.parallel(marked.size(), [&](int64_t b, int64_t end) {
    for (int64_t i = b; i < end; ++i) {
      Edge& e = w.edge[marked[i]];
      const uint32_t m = uint32_t(pos0 + i), h = uint32_t(edge0 + 2 * i);
      w.pos[m] = (w.pos[e.v0] + w.pos[e.v1]) * 0.5;
      e.mid = m;
      e.half = h;
      uint32_t on[2] = {e.tri[0], e.tri[1]};
      if (on[0] == kNone || (on[1] != kNone && w.rank[on[1]] < w.rank[on[0]]))
        std::swap(on[0], on[1]);
      w.edge[h] = Edge{e.v0, m, kNone, kNone, {on[0], on[1]}};
      w.edge[h + 1] = Edge{m, e.v1, kNone, kNone, {on[0], on[1]}};
    }
  });
}

// One round: mark, close, split. Only triangles made in the previous round can be over a limit
// (the others did not change), so they are the next candidates. Returns false when nothing was
// marked. The closure runs on one thread; midpoints and splits in parallel, each at the index the
// serial order gives it (prefix sums over the split order), so the bytes do not depend on threads.
bool refine_round(Work& w, const Limits& lim, std::vector<uint32_t>& candidates) {
  std::vector<uint32_t> marked, split;
  const int64_t n_out = mark_and_close(w, lim, candidates, marked, split);
  if (marked.empty()) return false;
  if (n_out > kMaxSubdivisionFaces) too_many(n_out);

  // Extra children (= new inner edges) of each split triangle: its marked edges but one.
  std::vector<uint32_t> extra(split.size() + 1, 0);
  if (w.rank.size() < w.face.size()) w.rank.resize(std::max(w.face.size(), 2 * w.rank.size()));
  w.parallel(split.size(), [&](int64_t b, int64_t e) {
    for (int64_t j = b; j < e; ++j) {
      const Face& f = w.face[split[j]];
      uint32_t n = 0;
      for (uint32_t fe : f.e) n += w.edge[fe].mid != kNone;
      extra[j + 1] = n;
      w.rank[split[j]] = uint32_t(j);
    }
  });
  for (size_t j = 0; j < split.size(); ++j) extra[j + 1] += extra[j];
  split_edges(w, marked);

  const size_t face0 = w.face.size(), edge0 = w.edge.size(), added = extra.back();
  w.reserve(face0 + added);
  w.face.resize(face0 + added);
  w.uv.resize(face0 + added);
  if (w.edge.capacity() < edge0 + added) w.edge.reserve(std::max(edge0 + added, 2 * edge0));
  w.edge.resize(edge0 + added);
  candidates.resize(split.size() + added);
  w.parallel(split.size(), [&](int64_t b, int64_t e) {
    for (int64_t j = b; j < e; ++j)
      split_triangle(w, split[j], uint32_t(face0 + extra[j]), uint32_t(edge0 + extra[j]),
                     candidates.data() + j + extra[j]);
  });
  return true;
}

// The input as working state (positions in double, one face per input triangle); returns the
// total area (summed per fixed chunk, then in chunk order) and whether anything is over the limit.
std::pair<double, bool> init_work(Work& w, const TriangleMesh& input, const Limits& lim) {
  const size_t nv = input.positions.size(), n = input.triangles.size();
  w.pos.resize(nv);
  w.parallel(nv, [&](int64_t b, int64_t e) {
    for (int64_t v = b; v < e; ++v) {
      const auto& p = input.positions[v];
      w.pos[v] = {p[0], p[1], p[2]};
    }
  });
  w.face.resize(n);
  std::vector<double> area(size_t(ThreadPool::num_chunks(int64_t(n), kChunk)), 0.0);
  std::vector<uint8_t> any(area.size(), 0);
  w.pool->parallel_for(int64_t(n), kChunk, [&](int64_t b, int64_t e, int64_t c) {
    for (int64_t t = b; t < e; ++t) {
      Face& f = w.face[t];
      f.v = input.triangles[t];
      f.input = uint32_t(t);
      f.longest = longest_edge(w.pos, f.v);
      f.queued = 0;
      any[c] = any[c] || exceeds(w.pos, f, lim);
      area[c] += 0.5 * norm(cross(w.pos[f.v[1]] - w.pos[f.v[0]], w.pos[f.v[2]] - w.pos[f.v[0]]));
    }
  });
  double total = 0;
  for (double a : area) total += a;
  return {total, std::find(any.begin(), any.end(), 1) != any.end()};
}

void to_surface_mesh(Work& w, SurfaceMesh& out) {
  out.positions = std::move(w.pos);
  out.triangles.resize(w.face.size());
  out.input_face.resize(w.face.size());
  w.parallel(w.face.size(), [&](int64_t b, int64_t e) {
    for (int64_t t = b; t < e; ++t) {
      out.triangles[t] = w.face[t].v;
      out.input_face[t] = w.face[t].input;
    }
  });
  out.corner_uv = std::move(w.uv);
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
  ThreadPool pool(params.threads);
  Work w;
  w.pool = &pool;
  const auto [area, any] = init_work(w, input, lim);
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
  // Bisection ends with faces of 1/2 to 1 limit mostly (1.4-1.6 x the bound on real meshes):
  // room for that up front spares the copies of the doubling (untouched room costs no memory).
  w.reserve(size_t(std::min(1.75 * needed, double(kMaxSubdivisionFaces))) + input.triangles.size());

  const size_t n = input.triangles.size();
  w.uv.assign(n, {{{0.0, 0.0}, {1.0, 0.0}, {0.0, 1.0}}});
  build_edges(w);

  std::vector<uint32_t> candidates(n);
  for (size_t t = 0; t < n; ++t) candidates[t] = uint32_t(t);
  while (refine_round(w, lim, candidates)) {
    if (++result.rounds > kMaxRounds)
      throw Internal("subdivision did not converge in " + std::to_string(kMaxRounds) + " rounds");
  }
  to_surface_mesh(w, result.mesh);
  result.faces_out = int64_t(result.mesh.triangles.size());
  return result;
}

}  // namespace stipple
