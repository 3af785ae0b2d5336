#include "hierarchy/patch_fusion.h"

#include <algorithm>
#include <numeric>
#include <string>

#include "errors/errors.h"
#include "hierarchy/radix_sort.h"
#include "hierarchy/random.h"
#include "hierarchy/surface_walk.h"

namespace stipple {
namespace {

// Bounding box of a patch, in float: only compared, and half the memory of the random accesses
// that dominate fusion.
struct Box {
  float lo[3], hi[3];
  void add(const Box& o) {
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::min(lo[a], o.lo[a]);
      hi[a] = std::max(hi[a], o.hi[a]);
    }
  }
};

// Squared diagonal of the union of two boxes.
float span_with(const Box& a, const Box& b) {
  float s = 0;
  for (int k = 0; k < 3; ++k) {
    const float e = std::max(a.hi[k], b.hi[k]) - std::min(a.lo[k], b.lo[k]);
    s += e * e;
  }
  return s;
}

constexpr uint64_t kPurposeCentre = 1;

PatchLevel base_level(const SurfaceMesh& mesh, uint64_t seed, std::vector<Box>& box,
                      std::vector<uint32_t>& nb) {
  const size_t n = mesh.triangles.size();
  const size_t nv = mesh.positions.size();
  PatchLevel L;
  L.area.resize(n);
  L.centre.resize(n);
  L.centre_triangle.resize(n);
  L.centre_bary.resize(n);
  box.resize(n);
  Rng rng(derive_seed(seed, 0, kPurposeCentre));
  for (size_t t = 0; t < n; ++t) {
    const auto& tr = mesh.triangles[t];
    if (tr[0] >= nv || tr[1] >= nv || tr[2] >= nv)
      throw InvalidInput("working mesh triangle " + std::to_string(t) +
                         " has a vertex index out of range");
    const Vec3 a = mesh.positions[tr[0]], b = mesh.positions[tr[1]], c = mesh.positions[tr[2]];
    L.area[t] = 0.5 * norm(cross(b - a, c - a));
    // Uniform point in the triangle (square-root warp).
    const double s = std::sqrt(rng.uniform()), r = rng.uniform();
    const double b1 = s * (1 - r), b2 = s * r;
    L.centre[t] = a + (b - a) * b1 + (c - a) * b2;
    L.centre_triangle[t] = uint32_t(t);
    L.centre_bary[t] = {b1, b2};
    for (int k = 0; k < 3; ++k) {
      box[t].lo[k] = float(std::min({a[k], b[k], c[k]}));
      box[t].hi[k] = float(std::max({a[k], b[k], c[k]}));
    }
  }
  nb = edge_neighbours(mesh);
  L.neighbour_offset.assign(n + 1, 0);
  L.neighbour.reserve(3 * n);
  for (size_t t = 0; t < n; ++t) {
    uint32_t local[3];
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
    L.neighbour.insert(L.neighbour.end(), local, local + k);
    L.neighbour_offset[t + 1] = uint32_t(L.neighbour.size());
  }
  return L;
}

constexpr uint32_t kFree = UINT32_MAX;

// The free neighbour of the group (of its seed alone unless grow_group) whose box fused with `b`
// spans least; ties by index. kFree if none.
uint32_t best_partner(const PatchLevel& cur, const std::vector<Box>& box,
                      const std::vector<uint32_t>& parent, const std::vector<uint32_t>& group,
                      const Box& b, bool grow_group) {
  uint32_t best = kFree;
  float best_span = 0;
  const size_t sources = grow_group ? group.size() : 1;
  for (size_t g = 0; g < sources; ++g) {
    const uint32_t q = group[g];
    for (uint32_t e = cur.neighbour_offset[q]; e < cur.neighbour_offset[q + 1]; ++e) {
      const uint32_t c = cur.neighbour[e];
      if (parent[c] != kFree) continue;
      const float s = span_with(b, box[c]);
      if (best == kFree || s < best_span || (s == best_span && c < best)) {
        best = c;
        best_span = s;
      }
    }
  }
  return best;
}

// The fused level from its child lists: areas, centres (a random child's centre, itself a random
// descendant's) and adjacency (patches with adjacent children).
PatchLevel fused_level(const PatchLevel& cur, const std::vector<uint32_t>& parent,
                       std::vector<uint32_t> child_offset, std::vector<uint32_t> child,
                       const PatchHierarchyParams& p, uint64_t level_index) {
  const size_t m = child_offset.size() - 1;
  PatchLevel next;
  next.area.resize(m);
  next.centre.resize(m);
  next.centre_triangle.resize(m);
  next.centre_bary.resize(m);
  Rng rng(derive_seed(p.seed, level_index + 1, kPurposeCentre));
  for (size_t i = 0; i < m; ++i) {
    double a = 0;
    for (uint32_t e = child_offset[i]; e < child_offset[i + 1]; ++e) a += cur.area[child[e]];
    next.area[i] = a;
    const uint32_t c = child[child_offset[i] + rng.below(child_offset[i + 1] - child_offset[i])];
    next.centre[i] = cur.centre[c];
    next.centre_triangle[i] = cur.centre_triangle[c];
    next.centre_bary[i] = cur.centre_bary[c];
  }
  next.neighbour_offset.assign(m + 1, 0);
  std::vector<uint32_t> local;
  for (size_t i = 0; i < m; ++i) {
    local.clear();
    for (uint32_t e = child_offset[i]; e < child_offset[i + 1]; ++e) {
      const uint32_t c = child[e];
      for (uint32_t k = cur.neighbour_offset[c]; k < cur.neighbour_offset[c + 1]; ++k) {
        const uint32_t q = parent[cur.neighbour[k]];
        if (q != i) local.push_back(q);
      }
    }
    std::sort(local.begin(), local.end());
    local.erase(std::unique(local.begin(), local.end()), local.end());
    next.neighbour.insert(next.neighbour.end(), local.begin(), local.end());
    next.neighbour_offset[i + 1] = uint32_t(next.neighbour.size());
  }
  next.child_offset = std::move(child_offset);
  next.child = std::move(child);
  return next;
}

// Fuses `cur` into a new level; returns false (and leaves `cur` untouched) if nothing fused.
bool fuse_level(PatchLevel& cur, std::vector<Box>& box, const PatchHierarchyParams& p,
                uint64_t level_index, PatchLevel& next) {
  const size_t n = cur.size();
  // The paper's search tree ordered by area: with fused patches leaving and new patches going to
  // the next level only, a sorted array visited in order is the same thing (ties by index).
  std::vector<uint64_t> key(n);
  for (size_t i = 0; i < n; ++i) key[i] = double_key(cur.area[i]);
  const std::vector<uint32_t> order = radix_order(key);
  std::vector<uint32_t> parent(n, kFree);
  std::vector<uint32_t> child_offset{0}, child;
  child.reserve(n);
  std::vector<Box> next_box;
  std::vector<uint32_t> group;
  for (uint32_t seed_patch : order) {
    if (parent[seed_patch] != kFree) continue;
    const uint32_t id = uint32_t(child_offset.size() - 1);
    group.assign(1, seed_patch);
    parent[seed_patch] = id;
    Box b = box[seed_patch];
    for (int f = 0; f < p.fuse_count; ++f) {
      const uint32_t best = best_partner(cur, box, parent, group, b, p.grow_group);
      if (best == kFree) break;
      parent[best] = id;
      group.push_back(best);
      b.add(box[best]);
    }
    std::sort(group.begin(), group.end());
    child.insert(child.end(), group.begin(), group.end());
    child_offset.push_back(uint32_t(child.size()));
    next_box.push_back(b);
  }
  const size_t m = child_offset.size() - 1;
  if (m >= n || double(m) * std::max(1.0, p.min_shrink) > double(n)) return false;
  next = fused_level(cur, parent, std::move(child_offset), std::move(child), p, level_index);
  cur.parent = std::move(parent);
  box = std::move(next_box);
  return true;
}

}  // namespace

PatchHierarchy build_patch_hierarchy(const SurfaceMesh& mesh, const PatchHierarchyParams& p) {
  if (mesh.triangles.empty()) throw InvalidInput("working mesh has no triangles");
  if (mesh.triangles.size() >= size_t(UINT32_MAX))
    throw Unsupported("working mesh has too many triangles for 32-bit indices");
  PatchHierarchy h;
  std::vector<Box> box;
  h.levels.push_back(base_level(mesh, p.seed, box, h.edge_neighbour));
  while (int64_t(h.levels.back().size()) >= p.stop_below) {
    PatchLevel next;
    if (!fuse_level(h.levels.back(), box, p, h.levels.size() - 1, next)) break;
    h.levels.push_back(std::move(next));
  }
  return h;
}

}  // namespace stipple
