#include "hierarchy/point_hierarchy.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <numeric>
#include <string>

#include "errors/errors.h"
#include "hierarchy/parallel.h"
#include "hierarchy/random.h"
#include "hierarchy/spatial_hash.h"
#include "hierarchy/surface_walk.h"
#include "hierarchy/token_relaxation.h"

namespace stipple {
namespace {

// Process CPU time per phase, summed over levels; printed to stderr when STIPPLE_HIERARCHY_TRACE
// is set (for tuning; never changes the output).
struct PhaseClock {
  bool on = std::getenv("STIPPLE_HIERARCHY_TRACE") != nullptr;
  double last = now();
  double t[6] = {0, 0, 0, 0, 0, 0};
  static double now() {
    timespec ts{};
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
  }
  void lap(int phase) {
    if (!on) return;
    const double n = now();
    t[phase] += n - last;
    last = n;
  }
  ~PhaseClock() {
    if (on)
      std::fprintf(stderr,
                   "hierarchy phases (CPU s): setup %.3f place %.3f relax %.3f polish %.3f "
                   "radius %.3f output %.3f\n",
                   t[0], t[1], t[2], t[3], t[4], t[5]);
  }
};

constexpr uint64_t kPurposePlace = 11, kPurposeOrder = 12, kPurposeJitter = 13, kPurposeSpread = 14;
constexpr int64_t kChunk = 2048;
// Working faces per requested point (see target_face_area and docs/ALGORITHM.md).
constexpr double kFacesPerPoint = 1.0;

double d_hex(double area, double n) { return std::sqrt(2.0 * area / (std::sqrt(3.0) * n)); }

void validate(const SurfaceMesh& mesh, const PatchHierarchy& patches, const TriangleMesh& input,
              const PointHierarchyParams& p) {
  if (p.target_points < 1) throw InvalidInput("points must be at least 1");
  const size_t nt = mesh.triangles.size();
  if (patches.levels.empty() || patches.levels[0].size() != nt)
    throw InvalidInput("patch hierarchy does not match the working mesh");
  if (mesh.input_face.size() != nt || mesh.corner_uv.size() != nt)
    throw InvalidInput("working mesh lacks its input-face mapping");
  for (size_t t = 0; t < nt; ++t)
    if (mesh.input_face[t] >= input.triangles.size())
      throw InvalidInput("working triangle " + std::to_string(t) + " maps to input face " +
                         std::to_string(mesh.input_face[t]) + " out of range");
  for (const auto& tr : input.triangles)
    for (uint32_t v : tr)
      if (v >= input.positions.size()) throw InvalidInput("input mesh vertex index out of range");
}

uint32_t ancestor(const PatchHierarchy& h, uint32_t tri, int level) {
  uint32_t x = tri;
  for (int l = 0; l < level; ++l) x = h.levels[l].parent[x];
  return x;
}

void descendants(const PatchHierarchy& h, uint32_t patch, int from, int to,
                 std::vector<uint32_t>& out, std::vector<uint32_t>& tmp) {
  out.assign(1, patch);
  for (int l = from; l > to; --l) {
    tmp.clear();
    const PatchLevel& L = h.levels[l];
    for (uint32_t q : out)
      for (uint32_t e = L.child_offset[q]; e < L.child_offset[q + 1]; ++e)
        tmp.push_back(L.child[e]);
    out.swap(tmp);
  }
}

Vec3 random_unit(uint64_t bits) {
  Rng r(bits);
  for (;;) {
    Vec3 v{2 * r.uniform() - 1, 2 * r.uniform() - 1, 2 * r.uniform() - 1};
    const double n2 = sqnorm(v);
    if (n2 > 1e-4 && n2 <= 1) return v / std::sqrt(n2);
  }
}

// Continuous repulsion of the new points against each other and the fixed points, moving on the
// surface. Synchronous (Jacobi) updates: the result does not depend on the thread count.
// Neighbours come from Verlet lists (radius R + skin, rebuilt every few iterations): a pair must
// approach by more than the skin between rebuilds to be missed.
void polish(const SurfaceWalker& walker, std::vector<SurfaceLocation>& loc,
            const std::vector<Vec3>& fixed, const SpatialHash& fixed_grid, double R, int iterations,
            double step, uint64_t seed, ThreadPool& pool) {
  const size_t n = loc.size();
  if (n == 0 || iterations <= 0) return;
  constexpr int kRebuildEvery = 4;
  constexpr uint32_t kFixedBit = 0x80000000u;
  const double skin = 0.5 * R, RL = R + skin;
  std::vector<Vec3> pos(n), next(n);
  for (size_t i = 0; i < n; ++i) pos[i] = walker.position(loc[i]);
  SpatialHash grid;
  const int64_t chunks = ThreadPool::num_chunks(int64_t(n), kChunk);
  // Per chunk: the neighbour lists of its points (CSR, offsets relative to the chunk). The
  // force loop uses the same chunks, so no global list is assembled.
  std::vector<std::vector<uint32_t>> chunk_list(static_cast<size_t>(chunks));
  std::vector<std::vector<uint32_t>> chunk_offset(static_cast<size_t>(chunks));
  const double cap = 0.5 * R;
  for (int it = 0; it < iterations; ++it) {
    if (it % kRebuildEvery == 0) {
      grid.build(pos, 2 * RL);  // cells of 2 RL: a query touches at most 8 cells
      pool.parallel_for(int64_t(n), kChunk, [&](int64_t b, int64_t e, int64_t c) {
        auto& l = chunk_list[size_t(c)];
        auto& off = chunk_offset[size_t(c)];
        l.clear();
        off.assign(1, 0);
        for (int64_t i = b; i < e; ++i) {
          grid.for_each_within(pos[i], RL, [&](uint32_t j, double) {
            if (j != uint32_t(i)) l.push_back(j);
          });
          fixed_grid.for_each_within(pos[i], RL,
                                     [&](uint32_t j, double) { l.push_back(j | kFixedBit); });
          off.push_back(uint32_t(l.size()));
        }
      });
    }
    pool.parallel_for(int64_t(n), kChunk, [&](int64_t b, int64_t e, int64_t c) {
      const auto& list = chunk_list[size_t(c)];
      const auto& off = chunk_offset[size_t(c)];
      for (int64_t i = b; i < e; ++i) {
        if (i + 16 < e) walker.prefetch(loc[size_t(i) + 16].tri);
        if (i + 8 < e) walker.prefetch_around(loc[size_t(i) + 8].tri);
        const Vec3 q = pos[i];
        Vec3 d;
        for (uint32_t k = off[size_t(i - b)]; k < off[size_t(i - b) + 1]; ++k) {
          const uint32_t e2 = list[k];
          const bool is_fixed = e2 & kFixedBit;
          const uint32_t j = e2 & ~kFixedBit;
          const Vec3 from = is_fixed ? fixed[j] : pos[j];
          const double d2 = sqnorm(q - from);
          if (d2 >= R * R) continue;
          // Two movable points share the overlap; a fixed one leaves it all to the movable one.
          const double share = is_fixed ? 1.0 : 0.5;
          if (d2 <= 1e-24 * R * R) {  // coincident: a fixed pseudo-random direction per pair
            const uint64_t key =
                is_fixed ? (uint64_t(j) << 32 | uint64_t(i)) ^ 0x5555
                         : (uint64_t(std::min<uint64_t>(j, i)) << 32 | std::max<uint64_t>(j, i));
            const double sign = is_fixed || uint64_t(i) < j ? 1.0 : -1.0;
            d += random_unit(hash64(seed, key)) * (share * R * sign);
            continue;
          }
          const double r = std::sqrt(d2);
          d += (q - from) * (share * (R - r) / r);
        }
        d *= step;
        const double len = norm(d);
        if (len > cap) d *= cap / len;
        if (len > 0) loc[i] = walker.move(loc[i], d);
        next[i] = walker.position(loc[i]);
      }
    });
    pos.swap(next);
  }
}

// The patches of level h that receive the level's `count` new tokens, stratified down the
// hierarchy: every patch above gets its share (by free level-h patches below it) rounded by
// systematic sampling with a random offset, so every region gets its share of new tokens +-1
// (a random subset of the free patches would leave Poisson-like clumps and holes for the polish).
std::vector<uint32_t> stratified_patches(const PatchHierarchy& ph, int h,
                                         const std::vector<uint8_t>& has_fixed, int64_t count,
                                         Rng& rng) {
  const int top = int(ph.levels.size()) - 1;
  // w[l][q]: area of the free level-h patches below patch q of level l (all patches if none is
  // free). Area, not count: working faces differ in size (subdivision splits only large ones).
  std::vector<std::vector<double>> w(size_t(top + 1));
  auto& wh = w[size_t(h)];
  const PatchLevel& H = ph.levels[size_t(h)];
  wh.resize(H.size());
  bool any_free = false;
  for (size_t q = 0; q < wh.size(); ++q) any_free |= !has_fixed[q];
  for (size_t q = 0; q < wh.size(); ++q) wh[q] = any_free && has_fixed[q] ? 0.0 : H.area[q];
  for (int l = h; l < top; ++l) {
    const PatchLevel& L = ph.levels[size_t(l)];
    w[size_t(l + 1)].assign(ph.levels[size_t(l + 1)].size(), 0.0);
    for (size_t q = 0; q < L.size(); ++q) w[size_t(l + 1)][L.parent[q]] += w[size_t(l)][q];
  }
  // Systematic split of the integer `total` over n items by weight (uniform if all are zero);
  // the parts sum to total exactly.
  auto split = [&](const double* wt, const uint32_t* idx, size_t n, int64_t total, int64_t* out) {
    double W = 0;
    for (size_t i = 0; i < n; ++i) W += wt[idx ? idx[i] : i];
    const bool uniform = !(W > 0);
    const double u = rng.uniform();
    double cum = 0;
    int64_t given = 0;
    for (size_t i = 0; i < n; ++i) {
      cum += uniform ? 1.0 : wt[idx ? idx[i] : i];
      const double share = double(total) * cum / (uniform ? double(n) : W);
      const int64_t upto =
          i + 1 == n ? total : std::clamp<int64_t>(int64_t(std::floor(share + u)), given, total);
      out[i] = upto - given;
      given = upto;
    }
  };
  std::vector<int64_t> quota(ph.levels[size_t(top)].size()), part;
  split(w[size_t(top)].data(), nullptr, quota.size(), count, quota.data());
  for (int l = top; l > h; --l) {
    const PatchLevel& L = ph.levels[size_t(l)];
    std::vector<int64_t> below(ph.levels[size_t(l - 1)].size(), 0);
    for (size_t q = 0; q < L.size(); ++q) {
      if (quota[q] == 0) continue;
      const uint32_t b = L.child_offset[q], e = L.child_offset[q + 1];
      part.resize(e - b);
      split(w[size_t(l - 1)].data(), L.child.data() + b, e - b, quota[q], part.data());
      for (uint32_t k = b; k < e; ++k) below[L.child[k]] += part[k - b];
    }
    quota.swap(below);
  }
  std::vector<uint32_t> out;
  out.reserve(size_t(count));
  for (size_t q = 0; q < quota.size(); ++q)
    for (int64_t c = 0; c < quota[q]; ++c) out.push_back(uint32_t(q));
  return out;
}

}  // namespace

double target_face_area(double surface_area, int64_t target_points) {
  if (!(surface_area > 0)) throw InvalidInput("mesh has zero surface area");
  if (target_points < 1) throw InvalidInput("points must be at least 1");
  return surface_area / (kFacesPerPoint * double(target_points));
}

PointHierarchyResult build_point_hierarchy(const SurfaceMesh& mesh, const PatchHierarchy& patches,
                                           const TriangleMesh& input, const PointHierarchyParams& p,
                                           const std::function<void(double)>& progress) {
  validate(mesh, patches, input, p);
  const PatchLevel& base = patches.levels[0];
  double area = 0;
  for (double a : base.area) area += a;
  if (!(area > 0)) throw InvalidInput("mesh has zero surface area");

  PhaseClock clock;
  ThreadPool pool(p.threads);
  const SurfaceWalker walker(mesh, &patches.edge_neighbour);
  const int top = int(patches.levels.size()) - 1;
  auto count = [&](int l) { return int64_t(patches.levels[l].size()); };

  // The finest point level stands for the finest patch level with at least target_points
  // patches; prefix sizes follow the patch counts scaled so that the total is target_points.
  int k = 0;
  for (int l = top; l >= 0; --l)
    if (count(l) >= p.target_points) {
      k = l;
      break;
    }
  const int J = top - k;
  const double scale = double(p.target_points) / double(count(k));
  std::vector<int64_t> prefix(J + 1);
  for (int j = 0; j <= J; ++j)
    prefix[j] = std::max<int64_t>(1, std::llround(scale * double(count(k + j))));
  prefix[0] = p.target_points;
  for (int j = J - 1; j >= 0; --j) prefix[j] = std::max(prefix[j], prefix[j + 1] + 1);

  std::vector<SurfaceLocation> floc;  // fixed points (walker triangles), coarse first
  std::vector<Vec3> fpos;
  std::vector<int32_t> flevel;
  std::vector<double> fradius;
  floc.reserve(size_t(prefix[0]));
  fpos.reserve(size_t(prefix[0]));

  PointHierarchyResult result;
  result.levels.resize(size_t(J + 1));
  double done_weight = 0;
  for (int j = J; j >= 0; --j) {
    const int h = k + j;
    const int g = std::max(0, h - std::max(0, p.descend_levels));
    const PatchLevel& graph = patches.levels[g];
    const int64_t new_count = prefix[j] - int64_t(fpos.size());
    const double R = 2.0 * std::sqrt(area / double(prefix[j]) / M_PI);  // 1.128 sqrt(a/n)

    clock.lap(0);
    // 4.1: one token per patch of level h that holds no fixed point yet (random order), placed
    // on a random free descendant of that patch on the graph level.
    std::vector<uint8_t> blocked(graph.size(), 0), has_fixed(size_t(count(h)), 0);
    for (const auto& l : floc) {
      const uint32_t t = walker.external(l.tri);
      blocked[ancestor(patches, t, g)] = 1;
      has_fixed[ancestor(patches, t, h)] = 1;
    }
    const double dh = d_hex(area, double(prefix[j]));
    // Attempt 0 uses the level's own seeds; restarts of tiny levels use derived ones.
    auto seed_for = [&](uint64_t purpose, int attempt) {
      return derive_seed(p.seed, uint64_t(j), purpose + 1000 * uint64_t(attempt));
    };
    const bool tiny = new_count <= p.tiny_points;
    auto run_attempt = [&](int attempt, TokenRelaxationResult& tr) {
      Rng order_rng(seed_for(kPurposeOrder, attempt));
      const std::vector<uint32_t> order =
          stratified_patches(patches, h, has_fixed, new_count, order_rng);
      // One token per entry of `order`; entries of one patch are consecutive (a run) and take
      // distinct random free descendants. Runs are independent (disjoint descendants), so they
      // are placed in parallel, each with its own random stream.
      std::vector<uint32_t> tokens(static_cast<size_t>(new_count));
      std::vector<uint32_t> run_start;
      for (int64_t i = 0; i < new_count; ++i)
        if (i == 0 || order[size_t(i)] != order[size_t(i) - 1]) run_start.push_back(uint32_t(i));
      run_start.push_back(uint32_t(new_count));
      const uint64_t place_seed = seed_for(kPurposePlace, attempt);
      pool.parallel_for(int64_t(run_start.size()) - 1, 1024, [&](int64_t b, int64_t e, int64_t) {
        std::vector<uint32_t> desc, tmp, free_desc;
        for (int64_t r = b; r < e; ++r) {
          const uint32_t first = run_start[size_t(r)], last = run_start[size_t(r) + 1];
          const uint32_t patch = order[first];
          if (h == g) {  // the patch is the node
            for (uint32_t t = first; t < last; ++t) tokens[t] = patch;
            continue;
          }
          descendants(patches, patch, h, g, desc, tmp);
          free_desc.clear();
          for (uint32_t v : desc)
            if (!blocked[v]) free_desc.push_back(v);
          Rng rng(hash64(place_seed, patch));
          for (uint32_t t = first; t < last; ++t) {
            const size_t k = t - first;
            if (k < free_desc.size()) {  // partial Fisher-Yates: distinct free nodes
              std::swap(free_desc[k], free_desc[k + rng.below(free_desc.size() - k)]);
              tokens[t] = free_desc[k];
            } else {
              tokens[t] = desc[rng.below(desc.size())];
            }
          }
        }
      });
      // Number the tokens along a space-filling curve: neighbour queries then stay in cache.
      {
        std::vector<Vec3> at(tokens.size());
        for (size_t i = 0; i < tokens.size(); ++i) at[i] = graph.centre[tokens[i]];
        const std::vector<uint32_t> perm = spatial_order(at, R);
        std::vector<uint32_t> sorted(tokens.size());
        for (size_t i = 0; i < perm.size(); ++i) sorted[i] = tokens[perm[i]];
        tokens.swap(sorted);
      }

      clock.lap(1);
      // 4.2-4.5 on the graph level.
      TokenRelaxationParams tp;
      tp.rep_radius = R;
      // The paper's rule needs free nodes to move to: with fewer than min_room free nodes per
      // token it only shuffles tokens between equally bad nodes (measured: no energy decrease),
      // so such levels skip it and rely on the polish. Likewise where the paper's graph n levels
      // down does not exist (h < n, the graph clamped to the working triangles): measured, the
      // relaxation there changes no prefix's spacing.
      const double free_nodes = double(graph.size()) - double(floc.size());
      const bool relax = p.relax_every_level || (h - p.descend_levels >= 0 &&
                                                 free_nodes >= p.min_room * double(new_count));
      if (relax) {
        tr = relax_tokens(graph, std::move(tokens), fpos, blocked, tp, pool);
      } else {
        tr = {};
        tr.token_node = std::move(tokens);  // energy stays empty: no relaxation on this level
      }

      // Tokens start at their node's centre; a token sharing its node with an earlier one (more
      // tokens than free nodes) starts at a random point of the centre's triangle instead, so
      // that no pile of coincident points reaches the polish.
      std::vector<SurfaceLocation> loc(static_cast<size_t>(new_count));
      std::vector<uint8_t> used(graph.size(), 0);
      const uint64_t spread_seed = seed_for(kPurposeSpread, attempt);
      for (int64_t i = 0; i < new_count; ++i) {
        const uint32_t v = tr.token_node[size_t(i)];
        const uint32_t t = walker.internal(graph.centre_triangle[v]);
        if (!used[v]) {
          used[v] = 1;
          loc[size_t(i)] = {t, graph.centre_bary[v][0], graph.centre_bary[v][1]};
        } else {
          Rng r(hash64(spread_seed, uint64_t(i)));
          const double a = std::sqrt(r.uniform()), c = r.uniform();
          loc[size_t(i)] = {t, a * (1 - c), a * c};
        }
      }

      clock.lap(2);
      // Continuous polish against the fixed points.
      if (p.polish_iterations > 0) {
        const bool coarse = new_count * 16 <= prefix[0];
        // Coarse levels are small: give them more iterations (their cost is negligible), the
        // first half with a wider radius.
        const int iters = (tiny ? p.tiny_factor : 1) *
                          (coarse ? p.coarse_factor * p.polish_iterations : p.polish_iterations);
        const int wide = int((coarse ? p.wide_fraction : p.fine_wide_fraction) * iters);
        SpatialHash fixed_grid;
        if (wide > 0) {
          const double Rw = p.wide_radius * dh;
          fixed_grid.build(fpos, 3 * Rw);  // lists reach 1.5 R
          polish(walker, loc, fpos, fixed_grid, Rw, wide, p.polish_step,
                 seed_for(kPurposeJitter, attempt), pool);
        }
        const double Rp = p.polish_radius * dh;
        fixed_grid.build(fpos, 3 * Rp);
        polish(walker, loc, fpos, fixed_grid, Rp, iters - wide, p.polish_step,
               seed_for(kPurposeJitter, attempt), pool);
      }
      clock.lap(3);
      return loc;
    };

    // Tiny levels (the coarse prefixes, where one close pair decides the prefix's minimum
    // distance) are built several times; the attempt with the largest minimum distance wins.
    const int attempts = tiny ? std::max(1, p.tiny_attempts) : 1;
    TokenRelaxationResult tr;
    std::vector<SurfaceLocation> loc = run_attempt(0, tr);
    if (attempts > 1) {
      auto min_distance = [&](const std::vector<SurfaceLocation>& cand) {
        std::vector<Vec3> all = fpos;
        for (const auto& l : cand) all.push_back(walker.position(l));
        SpatialHash grid;
        grid.build(all, 2 * dh);
        std::vector<std::pair<double, uint32_t>> nn;
        double best = INFINITY;
        for (size_t i = fpos.size(); i < all.size(); ++i) {
          grid.nearest_hint(all[i], uint32_t(i), 1, dh, nn);
          if (!nn.empty()) best = std::min(best, nn[0].first);
        }
        return best;
      };
      double best = min_distance(loc);
      for (int a = 1; a < attempts; ++a) {
        TokenRelaxationResult tr_a;
        std::vector<SurfaceLocation> loc_a = run_attempt(a, tr_a);
        const double score = min_distance(loc_a);
        if (score > best) {
          best = score;
          loc = std::move(loc_a);
          tr = std::move(tr_a);
        }
      }
    }

    clock.lap(3);
    // Fix the level and give its points radii: the mean distance to the nearest points of the
    // prefix (the paper's "distances to the points of the neighbouring patches").
    const size_t first_new = fpos.size();
    for (const auto& l : loc) {
      floc.push_back(l);
      fpos.push_back(walker.position(l));
      flevel.push_back(j);
    }
    {
      SpatialHash grid;
      grid.build(fpos, 3 * dh);
      fradius.resize(fpos.size());
      const int kn = std::max(1, p.radius_neighbours);
      pool.parallel_for(int64_t(fpos.size() - first_new), kChunk,
                        [&](int64_t b, int64_t e, int64_t) {
                          std::vector<std::pair<double, uint32_t>> nn;
                          for (int64_t i = b; i < e; ++i) {
                            const size_t id = first_new + size_t(i);
                            grid.nearest_hint(fpos[id], uint32_t(id), kn, 1.5 * dh, nn);
                            double s = 0;
                            for (const auto& [d2, q] : nn) s += std::sqrt(d2);
                            fradius[id] = nn.empty() ? 2 * dh : s / double(nn.size());
                          }
                        });
    }

    clock.lap(4);
    LevelStats& st = result.levels[size_t(j)];
    st.level = j;
    st.points = new_count;
    st.graph_level = g;
    st.iterations = tr.iterations;
    st.energy = std::move(tr.energy);
    st.patch_level = h;
    st.graph_nodes = int64_t(graph.size());
    done_weight += double(new_count);
    if (progress) progress(std::min(1.0, done_weight / double(prefix[0])));
  }

  clock.lap(0);
  // Output order: level descending (coarse first), then radius descending, then fixing order.
  // Points were fixed coarse level first, so each level is a contiguous run: sort inside runs.
  const size_t n = fpos.size();
  std::vector<uint32_t> order(n);
  {
    std::vector<std::pair<double, uint32_t>> key(n);
    for (size_t i = 0; i < n; ++i) key[i] = {-fradius[i], uint32_t(i)};
    for (size_t b = 0; b < n;) {
      size_t e = b;
      while (e < n && flevel[e] == flevel[b]) ++e;
      std::sort(key.begin() + long(b), key.begin() + long(e));
      b = e;
    }
    for (size_t i = 0; i < n; ++i) order[i] = key[i].second;
  }
  PointHierarchy& out = result.points;
  out.resize(n);
  // Map to the input mesh in fixing order (neighbouring points touch neighbouring memory), in
  // parallel, then gather into the output order.
  {
    std::vector<std::array<float, 3>> tpos(n), tnrm(n);
    std::vector<std::array<float, 2>> tuv(n);
    std::vector<int32_t> tface(n);
    pool.parallel_for(int64_t(n), kChunk, [&](int64_t b, int64_t e, int64_t) {
      for (int64_t s = b; s < e; ++s) {
        const SurfaceLocation& l = floc[size_t(s)];
        const uint32_t wt = walker.external(l.tri);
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
        tpos[size_t(s)] = {float(P.x), float(P.y), float(P.z)};
        tnrm[size_t(s)] = {float(nrm.x), float(nrm.y), float(nrm.z)};
        float uf = float(u), vf = float(v);
        if (uf + vf > 1.0f) vf = std::max(0.0f, 1.0f - uf);
        tuv[size_t(s)] = {uf, vf};
        tface[size_t(s)] = int32_t(f);
      }
    });
    float prev_radius = INFINITY;
    int64_t clamped = 0;
    for (size_t i = 0; i < n; ++i) {
      const uint32_t s = order[i];
      out.position[i] = tpos[s];
      out.normal[i] = tnrm[s];
      out.uv[i] = tuv[s];
      out.face[i] = tface[s];
      out.level[i] = flevel[s];
      // The paper's radius, clamped so radii never increase along the array (a finer level's
      // point never gets a larger radius than a coarser one's).
      const float r = std::min(prev_radius, float(fradius[s]));
      clamped += r < float(fradius[s]);
      out.radius[i] = r;
      prev_radius = r;
    }
    if (clock.on) std::fprintf(stderr, "hierarchy: %lld radii clamped\n", (long long)clamped);
  }
  clock.lap(5);
  return result;
}

}  // namespace stipple
