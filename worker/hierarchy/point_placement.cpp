#include "hierarchy/point_placement.h"

#include <algorithm>
#include <cmath>

#include "hierarchy/random.h"
#include "hierarchy/spatial_hash.h"

namespace stipple {
namespace {

uint32_t ancestor(const PatchHierarchy& h, uint32_t tri, int level) {
  uint32_t x = tri;
  for (int l = 0; l < level; ++l) x = h.levels[size_t(l)].parent[x];
  return x;
}

void descendants(const PatchHierarchy& h, uint32_t patch, int from, int to,
                 std::vector<uint32_t>& out, std::vector<uint32_t>& tmp) {
  out.assign(1, patch);
  for (int l = from; l > to; --l) {
    tmp.clear();
    const PatchLevel& L = h.levels[size_t(l)];
    for (uint32_t q : out)
      for (uint32_t e = L.child_offset[q]; e < L.child_offset[q + 1]; ++e)
        tmp.push_back(L.child[e]);
    out.swap(tmp);
  }
}

// Systematic split of the integer `total` over n items by weight wt[idx[i]] (wt[i] if idx is
// null; uniform if all are zero): one random offset, and the parts sum to total exactly.
void systematic_split(const double* wt, const uint32_t* idx, size_t n, int64_t total, int64_t* out,
                      Rng& rng) {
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
}

// w[l][q]: area of the free level-h patches below patch q of level l (all patches if none is
// free). Area, not count: working faces differ in size (subdivision splits only large ones).
std::vector<std::vector<double>> free_area_below(const PatchHierarchy& ph, int h,
                                                 const std::vector<uint8_t>& has_fixed,
                                                 const std::vector<uint8_t>* excluded_top) {
  const int top = int(ph.levels.size()) - 1;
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
  if (excluded_top && excluded_top->size() == w[size_t(top)].size()) {
    std::vector<double>& wt = w[size_t(top)];
    bool any_left = false;
    for (size_t q = 0; q < wt.size(); ++q) any_left |= !(*excluded_top)[q] && wt[q] > 0;
    if (any_left)
      for (size_t q = 0; q < wt.size(); ++q)
        if ((*excluded_top)[q]) wt[q] = 0;
  }
  return w;
}

// The patches of level h that receive the level's `count` new tokens, stratified down the
// hierarchy: every patch above gets its share (by free area below it) rounded by systematic
// sampling, so every region gets its share of new tokens +-1 (a random subset of the free patches
// would leave Poisson-like clumps and holes for the polish). Entries of one patch are consecutive.
std::vector<uint32_t> stratified_patches(const PatchHierarchy& ph, int h,
                                         const std::vector<uint8_t>& has_fixed, int64_t count,
                                         const std::vector<uint8_t>* excluded_top, Rng& rng) {
  const int top = int(ph.levels.size()) - 1;
  const std::vector<std::vector<double>> w = free_area_below(ph, h, has_fixed, excluded_top);
  std::vector<int64_t> quota(ph.levels[size_t(top)].size()), part;
  systematic_split(w[size_t(top)].data(), nullptr, quota.size(), count, quota.data(), rng);
  for (int l = top; l > h; --l) {
    const PatchLevel& L = ph.levels[size_t(l)];
    std::vector<int64_t> below(ph.levels[size_t(l - 1)].size(), 0);
    for (size_t q = 0; q < L.size(); ++q) {
      if (quota[q] == 0) continue;
      const uint32_t b = L.child_offset[q], e = L.child_offset[q + 1];
      part.resize(e - b);
      systematic_split(w[size_t(l - 1)].data(), L.child.data() + b, e - b, quota[q], part.data(),
                       rng);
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

// Tokens of one patch (entries [first, last) of `order`) on distinct random free descendants.
void place_run(const PatchHierarchy& ph, const OccupiedPatches& occ, const PlacementRequest& rq,
               const std::vector<uint32_t>& order, uint32_t first, uint32_t last,
               std::vector<uint32_t>& tokens, std::vector<uint32_t> (&scratch)[3]) {
  const uint32_t patch = order[first];
  if (rq.patch_level == rq.graph_level) {  // the patch is the node
    for (uint32_t t = first; t < last; ++t) tokens[t] = patch;
    return;
  }
  auto& desc = scratch[0];
  auto& free_desc = scratch[2];
  descendants(ph, patch, rq.patch_level, rq.graph_level, desc, scratch[1]);
  free_desc.clear();
  for (uint32_t v : desc)
    if (!occ.node[v]) free_desc.push_back(v);
  Rng rng(hash64(rq.place_seed, patch));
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

}  // namespace

OccupiedPatches occupied_patches(const PatchHierarchy& patches,
                                 const std::vector<uint32_t>& fixed_triangles, int h, int g) {
  OccupiedPatches o;
  o.node.assign(patches.levels[size_t(g)].size(), 0);
  o.patch.assign(patches.levels[size_t(h)].size(), 0);
  for (uint32_t t : fixed_triangles) {
    o.node[ancestor(patches, t, g)] = 1;
    o.patch[ancestor(patches, t, h)] = 1;
  }
  return o;
}

PlacementResult place_tokens(const PatchHierarchy& patches, const OccupiedPatches& occupied,
                             const PlacementRequest& rq, ThreadPool& pool) {
  Rng order_rng(rq.order_seed);
  const std::vector<uint32_t> order = stratified_patches(patches, rq.patch_level, occupied.patch,
                                                         rq.tokens, rq.excluded_top, order_rng);
  // Runs of one patch are independent (disjoint descendants): placed in parallel.
  std::vector<uint32_t> tokens(static_cast<size_t>(rq.tokens));
  std::vector<uint32_t> run_start;
  for (int64_t i = 0; i < rq.tokens; ++i)
    if (i == 0 || order[size_t(i)] != order[size_t(i) - 1]) run_start.push_back(uint32_t(i));
  run_start.push_back(uint32_t(rq.tokens));
  pool.parallel_for(int64_t(run_start.size()) - 1, 1024, [&](int64_t b, int64_t e, int64_t) {
    std::vector<uint32_t> scratch[3];
    for (int64_t r = b; r < e; ++r)
      place_run(patches, occupied, rq, order, run_start[size_t(r)], run_start[size_t(r) + 1],
                tokens, scratch);
  });
  // Number the tokens along a space-filling curve: neighbour queries then stay in cache.
  const PatchLevel& graph = patches.levels[size_t(rq.graph_level)];
  std::vector<Vec3> at(tokens.size());
  for (size_t i = 0; i < tokens.size(); ++i) at[i] = graph.centre[tokens[i]];
  const std::vector<uint32_t> perm = spatial_order(at, rq.order_cell);
  PlacementResult result;
  result.token_node.resize(tokens.size());
  for (size_t i = 0; i < perm.size(); ++i) result.token_node[i] = tokens[perm[i]];
  return result;
}

}  // namespace stipple
