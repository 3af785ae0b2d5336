#include "hierarchy/token_relaxation.h"

#include <algorithm>
#include <cmath>

#include "errors/errors.h"
#include "hierarchy/spatial_hash.h"

namespace stipple {
namespace {

constexpr int64_t kChunk = 2048;

// The state of one relaxation: token positions (their nodes' centres), forces, occupancy.
struct Tokens {
  std::vector<uint32_t> node;
  std::vector<uint32_t> occupancy;  // tokens per graph node
  std::vector<Vec3> pos, force;
};

// The paper's force on every token (averaged over the tokens and fixed points within R); returns
// the energy, the sum of |force|, summed per chunk and then in chunk order.
double compute_forces(const PatchLevel& graph, const std::vector<Vec3>& fixed,
                      const SpatialHash& fixed_grid, double R, Tokens& tk, ThreadPool& pool) {
  const size_t nt = tk.node.size();
  for (size_t t = 0; t < nt; ++t) tk.pos[t] = graph.centre[tk.node[t]];
  SpatialHash token_grid;
  token_grid.build(tk.pos, 2 * R);
  const int64_t chunks = ThreadPool::num_chunks(int64_t(nt), kChunk);
  std::vector<double> chunk_energy(size_t(std::max<int64_t>(chunks, 1)));
  pool.parallel_for(int64_t(nt), kChunk, [&](int64_t b, int64_t e, int64_t c) {
    double energy = 0;
    for (int64_t t = b; t < e; ++t) {
      const Vec3 q = tk.pos[size_t(t)];
      Vec3 f;
      int count = 0;
      auto add = [&](double d2, const Vec3& from) {
        if (d2 <= 0) return;  // same node: no direction
        const double d = std::sqrt(d2);
        f += (q - from) * ((R - d) / d);
        ++count;
      };
      token_grid.for_each_within(q, R, [&](uint32_t j, double d2) {
        if (j != uint32_t(t)) add(d2, tk.pos[j]);
      });
      fixed_grid.for_each_within(q, R, [&](uint32_t j, double d2) { add(d2, fixed[j]); });
      if (count) f = f / double(count);
      tk.force[size_t(t)] = f;
      energy += norm(f);
    }
    chunk_energy[size_t(c)] = energy;
  });
  double total = 0;
  for (int64_t c = 0; c < chunks; ++c) total += chunk_energy[size_t(c)];
  return total;
}

// Each token picks the free neighbour node with the largest dot product with its force (its own
// node when none is positive).
void choose_targets(const PatchLevel& graph, const std::vector<uint8_t>& node_blocked,
                    const Tokens& tk, std::vector<uint32_t>& target, ThreadPool& pool) {
  pool.parallel_for(int64_t(tk.node.size()), kChunk, [&](int64_t b, int64_t e, int64_t) {
    for (int64_t t = b; t < e; ++t) {
      const uint32_t host = tk.node[size_t(t)];
      target[size_t(t)] = host;
      const Vec3 f = tk.force[size_t(t)];
      if (sqnorm(f) == 0) continue;
      double best_dot = 0;
      for (uint32_t k = graph.neighbour_offset[host]; k < graph.neighbour_offset[host + 1]; ++k) {
        const uint32_t v = graph.neighbour[k];
        if (tk.occupancy[v] || node_blocked[v]) continue;
        const double d = dot(f, graph.centre[v] - graph.centre[host]);
        if (d > best_dot) {
          best_dot = d;
          target[size_t(t)] = v;
        }
      }
    }
  });
}

// Synchronous moves; two tokens wanting the same node: the lower index wins (fixed order).
int64_t apply_moves(const std::vector<uint32_t>& target, std::vector<uint8_t>& claimed,
                    Tokens& tk) {
  int64_t moved = 0;
  for (size_t t = 0; t < tk.node.size(); ++t) {
    const uint32_t v = target[t];
    if (v == tk.node[t] || claimed[v]) continue;
    claimed[v] = 1;
    --tk.occupancy[tk.node[t]];
    ++tk.occupancy[v];
    tk.node[t] = v;
    ++moved;
  }
  for (uint32_t v : tk.node) claimed[v] = 0;
  return moved;
}

}  // namespace

TokenRelaxationResult relax_tokens(const PatchLevel& graph, std::vector<uint32_t> token_node,
                                   const std::vector<Vec3>& fixed,
                                   const std::vector<uint8_t>& node_blocked,
                                   const TokenRelaxationParams& p, ThreadPool& pool) {
  if (!(p.rep_radius > 0)) throw Internal("relax_tokens: repulsion radius must be positive");
  const size_t nn = graph.size(), nt = token_node.size();
  if (node_blocked.size() != nn) throw Internal("relax_tokens: node_blocked size mismatch");
  for (uint32_t v : token_node)
    if (v >= nn) throw Internal("relax_tokens: token on a node out of range");
  const double R = p.rep_radius;
  TokenRelaxationResult out;
  SpatialHash fixed_grid;
  fixed_grid.build(fixed, 2 * R);  // cells of 2R: at most 8 per query
  Tokens tk{std::move(token_node), std::vector<uint32_t>(nn, 0), std::vector<Vec3>(nt),
            std::vector<Vec3>(nt)};
  for (uint32_t v : tk.node) ++tk.occupancy[v];

  std::vector<uint32_t> target(nt);
  std::vector<uint8_t> claimed(nn, 0);
  const double e0 = compute_forces(graph, fixed, fixed_grid, R, tk, pool);
  out.energy.push_back(e0);
  double best = e0;
  int stale = 0;
  for (int it = 1; it <= p.max_iterations; ++it) {
    choose_targets(graph, node_blocked, tk, target, pool);
    const int64_t moved = apply_moves(target, claimed, tk);
    out.moves += moved;
    out.iterations = it;
    if (moved == 0) {  // nothing changes any more: the energy stays
      out.energy.push_back(out.energy.back());
      break;
    }
    const double e = compute_forces(graph, fixed, fixed_grid, R, tk, pool);
    out.energy.push_back(e);
    if (e <= best - p.significant * e0) {
      best = e;
      stale = 0;
    } else if (++stale >= p.patience) {
      break;
    }
  }
  out.token_node = std::move(tk.node);
  return out;
}

}  // namespace stipple
