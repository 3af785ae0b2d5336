#include "hierarchy/patch_fusion.h"

#include <algorithm>
#include <numeric>
#include <string>

#include "errors/errors.h"
#include "hierarchy/parallel.h"
#include "hierarchy/patch_fusion_rounds.h"
#include "hierarchy/radix_sort.h"
#include "hierarchy/random.h"
#include "hierarchy/surface_walk.h"

namespace stipple {
namespace {
using fusion::Box;
constexpr uint64_t kPurposeCentre = 1;
constexpr int64_t kChunk = 16384;  // items per parallel chunk (fixed: not per thread count)

template <class F>
void each_chunk(ThreadPool& pool, size_t n, F&& f) {
  pool.parallel_for(int64_t(n), kChunk, [&](int64_t b, int64_t e, int64_t c) { f(b, e, c); });
}

// Level-0 neighbours of triangle t (across manifold edges, no duplicates), sorted; returns count.
int base_neighbours(const std::vector<uint32_t>& nb, size_t t, uint32_t local[3]) {
  int k = 0;
  for (int i = 0; i < 3; ++i) {
    const uint32_t o = nb[3 * t + i];
    if (o == kNoTriangle || o == t) continue;
    bool dup = false;
    for (int j = 0; j < k; ++j) dup |= local[j] == o;
    if (!dup) local[k++] = o;
  }
  for (int a = 1; a < k; ++a)  // insertion sort of at most three
    for (int b = a; b > 0 && local[b - 1] > local[b]; --b) std::swap(local[b - 1], local[b]);
  return k;
}

PatchLevel base_level(const SurfaceMesh& mesh, uint64_t seed, std::vector<Box>& box,
                      std::vector<uint32_t>& nb, ThreadPool& pool) {
  const size_t n = mesh.triangles.size();
  const size_t nv = mesh.positions.size();
  PatchLevel L;
  L.area.resize(n);
  L.centre.resize(n);
  L.centre_triangle.resize(n);
  L.centre_bary.resize(n);
  box.resize(n);
  // The random centres are one stream in triangle order (serial); the rest per triangle.
  Rng rng(derive_seed(seed, 0, kPurposeCentre));
  for (size_t t = 0; t < n; ++t) {
    const auto& tr = mesh.triangles[t];
    if (tr[0] >= nv || tr[1] >= nv || tr[2] >= nv)
      throw InvalidInput("working mesh triangle " + std::to_string(t) +
                         " has a vertex index out of range");
    // Uniform point in the triangle (square-root warp).
    const double s = std::sqrt(rng.uniform()), r = rng.uniform();
    L.centre_bary[t] = {s * (1 - r), s * r};
  }
  each_chunk(pool, n, [&](int64_t b0, int64_t e0, int64_t) {
    for (int64_t t = b0; t < e0; ++t) {
      const auto& tr = mesh.triangles[t];
      const Vec3 a = mesh.positions[tr[0]], b = mesh.positions[tr[1]], c = mesh.positions[tr[2]];
      L.area[t] = 0.5 * norm(cross(b - a, c - a));
      const auto [b1, b2] = L.centre_bary[t];
      L.centre[t] = a + (b - a) * b1 + (c - a) * b2;
      L.centre_triangle[t] = uint32_t(t);
      for (int k = 0; k < 3; ++k) {
        box[t].lo[k] = float(std::min({a[k], b[k], c[k]}));
        box[t].hi[k] = float(std::max({a[k], b[k], c[k]}));
      }
    }
  });
  nb = edge_neighbours(mesh);
  L.neighbour_offset.assign(n + 1, 0);
  each_chunk(pool, n, [&](int64_t b, int64_t e, int64_t) {
    uint32_t local[3];
    for (int64_t t = b; t < e; ++t) L.neighbour_offset[t + 1] = base_neighbours(nb, t, local);
  });
  for (size_t t = 0; t < n; ++t) L.neighbour_offset[t + 1] += L.neighbour_offset[t];
  L.neighbour.resize(L.neighbour_offset[n]);
  each_chunk(pool, n, [&](int64_t b, int64_t e, int64_t) {
    uint32_t local[3];
    for (int64_t t = b; t < e; ++t) {
      const int k = base_neighbours(nb, t, local);
      std::copy(local, local + k, L.neighbour.begin() + L.neighbour_offset[t]);
    }
  });
  return L;
}

// The fused level's adjacency (patches with adjacent children), built per chunk and joined in
// chunk order.
void fused_adjacency(const PatchLevel& cur, const std::vector<uint32_t>& parent, PatchLevel& next,
                     ThreadPool& pool) {
  const size_t m = next.child_offset.size() - 1;
  std::vector<std::vector<uint32_t>> part(size_t(ThreadPool::num_chunks(int64_t(m), kChunk)));
  next.neighbour_offset.assign(m + 1, 0);
  each_chunk(pool, m, [&](int64_t b, int64_t e, int64_t chunk) {
    std::vector<uint32_t> local;
    for (int64_t i = b; i < e; ++i) {
      local.clear();
      for (uint32_t k = next.child_offset[i]; k < next.child_offset[i + 1]; ++k) {
        const uint32_t c = next.child[k];
        for (uint32_t j = cur.neighbour_offset[c]; j < cur.neighbour_offset[c + 1]; ++j) {
          const uint32_t q = parent[cur.neighbour[j]];
          if (q != uint32_t(i)) local.push_back(q);
        }
      }
      std::sort(local.begin(), local.end());
      local.erase(std::unique(local.begin(), local.end()), local.end());
      part[chunk].insert(part[chunk].end(), local.begin(), local.end());
      next.neighbour_offset[i + 1] = uint32_t(local.size());
    }
  });
  for (size_t i = 0; i < m; ++i) next.neighbour_offset[i + 1] += next.neighbour_offset[i];
  next.neighbour.resize(next.neighbour_offset[m]);
  each_chunk(pool, m, [&](int64_t b, int64_t, int64_t chunk) {
    std::copy(part[chunk].begin(), part[chunk].end(),
              next.neighbour.begin() + next.neighbour_offset[b]);
  });
}

// The fused level from its child lists: areas, centres (a random child's centre, itself a random
// descendant's) and adjacency.
PatchLevel fused_level(const PatchLevel& cur, const std::vector<uint32_t>& parent,
                       std::vector<uint32_t> child_offset, std::vector<uint32_t> child,
                       const PatchHierarchyParams& p, uint64_t level_index, ThreadPool& pool) {
  const size_t m = child_offset.size() - 1;
  PatchLevel next;
  next.area.resize(m);
  next.centre.resize(m);
  next.centre_triangle.resize(m);
  next.centre_bary.resize(m);
  next.child_offset = std::move(child_offset);
  next.child = std::move(child);
  // The chosen child per patch: one random stream in patch order (serial).
  std::vector<uint32_t> chosen(m);
  Rng rng(derive_seed(p.seed, level_index + 1, kPurposeCentre));
  for (size_t i = 0; i < m; ++i)
    chosen[i] = next.child[next.child_offset[i] +
                           rng.below(next.child_offset[i + 1] - next.child_offset[i])];
  each_chunk(pool, m, [&](int64_t b, int64_t e, int64_t) {
    for (int64_t i = b; i < e; ++i) {
      double a = 0;
      for (uint32_t k = next.child_offset[i]; k < next.child_offset[i + 1]; ++k)
        a += cur.area[next.child[k]];
      next.area[i] = a;
      const uint32_t c = chosen[i];
      next.centre[i] = cur.centre[c];
      next.centre_triangle[i] = cur.centre_triangle[c];
      next.centre_bary[i] = cur.centre_bary[c];
    }
  });
  fused_adjacency(cur, parent, next, pool);
  return next;
}

// Fuses `cur` into a new level; returns false (and leaves `cur` untouched) if nothing fused.
bool fuse_level(PatchLevel& cur, std::vector<Box>& box, const PatchHierarchyParams& p,
                uint64_t level_index, PatchLevel& next, ThreadPool& pool) {
  const size_t n = cur.size();
  // The paper's search tree ordered by area: with fused patches leaving and new patches going to
  // the next level only, a sorted array visited in order is the same thing (ties by index).
  std::vector<uint32_t> order;
  {
    std::vector<uint64_t> key(n);
    each_chunk(pool, n, [&](int64_t b, int64_t e, int64_t) {
      for (int64_t i = b; i < e; ++i) key[i] = double_key(cur.area[i]);
    });
    order = radix_order(key);
  }
  const bool rounds = p.greedy_rounds && pool.size() > 1 && int64_t(n) >= p.parallel_from;
  // parent[c] = the seed of c's group, then its index in the next level (seeds in area order).
  std::vector<uint32_t> parent = rounds ? fusion::fuse_parallel(cur, box, order, p, pool)
                                        : fusion::fuse_serial(cur, box, order, p);
  std::vector<uint32_t> id(n);  // seed -> index in the next level
  uint32_t m = 0;
  for (size_t k = 0; k < n; ++k) {
    const uint32_t s = order[k];
    if (parent[s] == s) id[s] = m++;
  }
  if (m >= n || double(m) * std::max(1.0, p.min_shrink) > double(n)) return false;
  each_chunk(pool, n, [&](int64_t b, int64_t e, int64_t) {
    for (int64_t c = b; c < e; ++c) parent[c] = id[parent[c]];
  });
  // Children by parent, each list in index order (a counting sort).
  std::vector<uint32_t> child_offset(size_t(m) + 1, 0), child(n);
  for (uint32_t q : parent) ++child_offset[q + 1];
  for (uint32_t i = 0; i < m; ++i) child_offset[i + 1] += child_offset[i];
  {
    std::vector<uint32_t> fill(child_offset.begin(), child_offset.end() - 1);
    for (size_t c = 0; c < n; ++c) child[fill[parent[c]]++] = uint32_t(c);
  }
  std::vector<Box> next_box(m);
  each_chunk(pool, m, [&](int64_t b, int64_t e, int64_t) {
    for (int64_t i = b; i < e; ++i) {
      Box u = box[child[child_offset[i]]];
      for (uint32_t k = child_offset[i] + 1; k < child_offset[i + 1]; ++k) u.add(box[child[k]]);
      next_box[i] = u;
    }
  });
  next = fused_level(cur, parent, std::move(child_offset), std::move(child), p, level_index, pool);
  cur.parent = std::move(parent);
  box = std::move(next_box);
  return true;
}

}  // namespace

PatchHierarchy build_patch_hierarchy(const SurfaceMesh& mesh, const PatchHierarchyParams& p) {
  if (mesh.triangles.empty()) throw InvalidInput("working mesh has no triangles");
  if (mesh.triangles.size() >= size_t(UINT32_MAX))
    throw Unsupported("working mesh has too many triangles for 32-bit indices");
  ThreadPool pool(p.threads);
  PatchHierarchy h;
  std::vector<Box> box;
  h.levels.push_back(base_level(mesh, p.seed, box, h.edge_neighbour, pool));
  while (int64_t(h.levels.back().size()) >= p.stop_below) {
    PatchLevel next;
    if (!fuse_level(h.levels.back(), box, p, h.levels.size() - 1, next, pool)) break;
    h.levels.push_back(std::move(next));
  }
  return h;
}

}  // namespace stipple
