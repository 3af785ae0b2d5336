#include "hierarchy/polish.h"

#include <algorithm>
#include <cmath>

#include "hierarchy/random.h"
#include "hierarchy/spatial_hash.h"

namespace stipple {
namespace {

constexpr int64_t kChunk = 2048;
constexpr int kRebuildEvery = 4;
constexpr uint32_t kFixedBit = 0x80000000u;
// Strength of the mirror push (1 = like a fixed point at the mirror image). Measured in
// docs/ALGORITHM.md ("Boundaries").
constexpr double kWallShare = 0.5;

Vec3 random_unit(uint64_t bits) {
  Rng r(bits);
  for (;;) {
    Vec3 v{2 * r.uniform() - 1, 2 * r.uniform() - 1, 2 * r.uniform() - 1};
    const double n2 = sqnorm(v);
    if (n2 > 1e-4 && n2 <= 1) return v / std::sqrt(n2);
  }
}

// Verlet lists, one CSR block per chunk of points (offsets relative to the chunk): the force loop
// uses the same chunks, so no global list is assembled. Fixed neighbours carry kFixedBit.
struct NeighbourLists {
  std::vector<std::vector<uint32_t>> list, offset;
};

// grid: scratch, kept by the caller across rebuilds (no fresh pages to fault in every time).
void build_lists(const std::vector<Vec3>& pos, const SpatialHash& fixed_grid, double RL,
                 SpatialHash& grid, NeighbourLists& nl, ThreadPool& pool) {
  grid.build(pos, 2 * RL, &pool);  // cells of 2 RL: a query touches at most 8 cells
  pool.parallel_for(int64_t(pos.size()), kChunk, [&](int64_t b, int64_t e, int64_t c) {
    auto& l = nl.list[size_t(c)];
    auto& off = nl.offset[size_t(c)];
    l.clear();
    off.assign(1, 0);
    for (int64_t i = b; i < e; ++i) {
      grid.for_each_within(pos[size_t(i)], RL, [&](uint32_t j, double) {
        if (j != uint32_t(i)) l.push_back(j);
      });
      fixed_grid.for_each_within(pos[size_t(i)], RL,
                                 [&](uint32_t j, double) { l.push_back(j | kFixedBit); });
      off.push_back(uint32_t(l.size()));
    }
    l.shrink_to_fit();  // the growth slack of every chunk would add up to ~40% of the lists
  });
}

// The summed push on point i from its listed neighbours closer than R.
Vec3 push_on(size_t i, const uint32_t* list, uint32_t begin, uint32_t end,
             const std::vector<Vec3>& pos, const std::vector<Vec3>& fixed, double R,
             uint64_t seed) {
  const Vec3 q = pos[i];
  Vec3 d;
  for (uint32_t k = begin; k < end; ++k) {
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
  return d;
}

// `iterations` synchronous steps of radius R. Neighbours come from Verlet lists (radius R + skin,
// rebuilt every few iterations): a pair must approach by more than the skin between rebuilds to
// be missed.
void repel(const SurfaceWalker& walker, std::vector<SurfaceLocation>& loc,
           const std::vector<Vec3>& fixed, const SpatialHash& fixed_grid, double R, int iterations,
           double step, uint64_t seed, const BoundaryWalls* walls, double wall_radius,
           ThreadPool& pool) {
  if (walls && walls->empty()) walls = nullptr;
  const size_t n = loc.size();
  if (n == 0 || iterations <= 0) return;
  const double RL = R + 0.5 * R, cap = 0.5 * R;
  std::vector<Vec3> pos(n), next(n);
  pool.parallel_for(int64_t(n), kChunk, [&](int64_t b, int64_t e, int64_t) {
    for (int64_t i = b; i < e; ++i) pos[size_t(i)] = walker.position(loc[size_t(i)]);
  });
  const int64_t chunks = ThreadPool::num_chunks(int64_t(n), kChunk);
  NeighbourLists nl{std::vector<std::vector<uint32_t>>(size_t(chunks)),
                    std::vector<std::vector<uint32_t>>(size_t(chunks))};
  SpatialHash grid;
  for (int it = 0; it < iterations; ++it) {
    if (it % kRebuildEvery == 0) build_lists(pos, fixed_grid, RL, grid, nl, pool);
    pool.parallel_for(int64_t(n), kChunk, [&](int64_t b, int64_t e, int64_t c) {
      const auto& list = nl.list[size_t(c)];
      const auto& off = nl.offset[size_t(c)];
      for (int64_t i = b; i < e; ++i) {
        if (i + 16 < e) walker.prefetch(loc[size_t(i) + 16].tri);
        if (i + 8 < e) walker.prefetch_around(loc[size_t(i) + 8].tri);
        Vec3 d = push_on(size_t(i), list.data(), off[size_t(i - b)], off[size_t(i - b) + 1], pos,
                         fixed, R, seed);
        if (walls) {
          const Vec3 n = walker.normal(loc[size_t(i)].tri);
          d += walls->push(pos[size_t(i)], wall_radius, &n);
        }
        d *= step;
        const double len = norm(d);
        if (len > cap) d *= cap / len;
        if (len > 0) loc[size_t(i)] = walker.move(loc[size_t(i)], d);
        next[size_t(i)] = walker.position(loc[size_t(i)]);
      }
    });
    pos.swap(next);
  }
}

}  // namespace

BoundaryWalls::BoundaryWalls(const SurfaceMesh& mesh, const std::vector<uint32_t>& edge_nb,
                             const std::vector<uint8_t>* skip) {
  if (skip && skip->size() != edge_nb.size()) skip = nullptr;
  for (size_t t = 0; t < mesh.triangles.size(); ++t)
    for (int i = 0; i < 3; ++i) {
      if (edge_nb[3 * t + size_t(i)] != kNoTriangle) continue;
      if (skip && (*skip)[3 * t + size_t(i)]) continue;
      const auto& tr = mesh.triangles[t];
      const Vec3 a = mesh.positions[tr[size_t((i + 1) % 3)]],
                 b = mesh.positions[tr[size_t((i + 2) % 3)]];
      const Vec3 c = mesh.positions[tr[size_t(i)]], e = b - a;
      const double l2 = sqnorm(e);
      if (!(l2 > 0)) continue;
      const Vec3 in = normalized((c - a) - e * (dot(c - a, e) / l2));
      if (sqnorm(in) == 0) continue;
      seg_.push_back({a, b, in});
    }
  if (!seg_.empty()) index_walls();
}

void BoundaryWalls::index_walls() {
  // Pieces of at most 4 median wall lengths (longer while that would make over 2 pieces a wall):
  // a query reaches out by the longest piece's half, so one long wall (the seam of a split fan)
  // no longer widens every query.
  std::vector<double> len(seg_.size());
  for (size_t k = 0; k < seg_.size(); ++k) len[k] = norm(seg_[k].b - seg_[k].a);
  std::vector<double> sorted = len;
  std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
  double piece = 4 * sorted[sorted.size() / 2];
  auto pieces_of = [&](double l) { return std::max(1.0, std::ceil(l / piece)); };
  for (;; piece *= 2) {
    double total = 0;
    for (double l : len) total += pieces_of(l);
    if (total <= 2.0 * double(seg_.size())) break;
  }
  std::vector<Vec3> mid;
  for (size_t k = 0; k < seg_.size(); ++k) {
    const double n = pieces_of(len[k]);
    const Vec3 e = seg_[k].b - seg_[k].a;
    for (double j = 0; j < n; ++j) {
      mid.push_back(seg_[k].a + e * ((j + 0.5) / n));
      piece_wall_.push_back(uint32_t(k));
    }
    half_length_ = std::max(half_length_, 0.5 * len[k] / n);
  }
  Vec3 lo = mid[0], hi = mid[0];
  for (const Vec3& m : mid) {
    lo = {std::min(lo.x, m.x), std::min(lo.y, m.y), std::min(lo.z, m.z)};
    hi = {std::max(hi.x, m.x), std::max(hi.y, m.y), std::max(hi.z, m.z)};
  }
  const double extent = norm(hi - lo);
  for (double cell = std::max(4 * half_length_, 1e-12);; cell *= 2) {
    mid_.emplace_back().build(mid, cell);
    if (cell > extent) break;  // one cell holds every wall: no coarser grid is needed
  }
}

bool BoundaryWalls::nearest(const Vec3& q, double r, Vec3& foot, Vec3& inward,
                            const Vec3* normal) const {
  if (seg_.empty()) return false;
  double best = r * r;  // squared
  const Wall* near = nullptr;
  Vec3 near_foot;
  const double reach = r + half_length_;
  const SpatialHash* grid = &mid_.back();
  for (const SpatialHash& g : mid_)
    if (g.cell() >= reach) {
      grid = &g;
      break;
    }
  grid->for_each_within(q, reach, [&](uint32_t k, double) {
    const Wall& w = seg_[piece_wall_[k]];
    if (normal && std::fabs(dot(w.inward, *normal)) > 0.5) return;
    const Vec3 e = w.b - w.a;
    const double t = std::clamp(dot(q - w.a, e) / sqnorm(e), 0.0, 1.0);
    const Vec3 f = w.a + e * t;
    const double d2 = sqnorm(q - f);
    if (d2 < best || (d2 == best && near && &w < near)) {
      best = d2;
      near = &w;
      near_foot = f;
    }
  });
  if (!near) return false;
  foot = near_foot;
  inward = near->inward;
  return true;
}

Vec3 BoundaryWalls::push(const Vec3& q, double R, const Vec3* normal) const {
  Vec3 foot, inward;
  if (!nearest(q, 0.5 * R, foot, inward, normal)) return {};
  return inward * (kWallShare * (R - 2 * norm(q - foot)));
}

PolishResult polish_points(const SurfaceWalker& walker, std::vector<SurfaceLocation>& loc,
                           const std::vector<Vec3>& fixed, const PolishRequest& rq,
                           const PolishParams& p, ThreadPool& pool) {
  PolishResult result;
  if (p.iterations <= 0) return result;
  // Coarse levels are small: more iterations (their cost is negligible), the first half wide.
  const int iters =
      rq.iteration_factor * (rq.coarse ? p.coarse_factor * p.iterations : p.iterations);
  const int wide = int((rq.coarse ? p.wide_fraction : p.fine_wide_fraction) * iters);
  const int local = rq.finest && !rq.coarse && p.finest_local >= 0
                        ? std::min(p.finest_local, iters - wide)
                        : iters - wide;
  SpatialHash fixed_grid;
  // Walls act at the radius of each phase (measured: the local radius in the wide phase as well
  // gave hemisphere min p1 0.638 instead of 0.729; docs/ALGORITHM.md).
  const double Rp = p.radius * rq.d_hex;
  if (wide > 0) {
    const double Rw = p.wide_radius * rq.d_hex;
    fixed_grid.build(fixed, 3 * Rw);  // lists reach 1.5 R
    repel(walker, loc, fixed, fixed_grid, Rw, wide, p.step, rq.seed, rq.walls, Rw, pool);
  }
  fixed_grid.build(fixed, 3 * Rp);
  repel(walker, loc, fixed, fixed_grid, Rp, local, p.step, rq.seed, rq.walls, Rp, pool);
  result.iterations = std::max(0, wide + local);
  return result;
}

}  // namespace stipple
