// Refinement blocks (refinement_blocks.h; proto/hierarchy-format.md "Refinement blocks").
#include "hierarchy/refinement_blocks.h"

#include <algorithm>
#include <charconv>
#include <chrono>

#include "errors/errors.h"
#include "hierarchy/refinement_cells.h"

namespace stipple {
namespace {

using refinement_detail::cell_key;
using refinement_detail::Octree;

void check_inputs(const RefinementInput& in) {
  if (!in.hierarchy || in.hierarchy->size() == 0)
    throw InvalidInput("refinement: the hierarchy is empty");
  if (!in.mesh || in.mesh->triangles.empty()) throw InvalidInput("refinement: the mesh is empty");
}

RefinementGrid make_grid(Octree& tree, const PointHierarchy& h, const RefinementParams& p) {
  const refinement_detail::Setup s = refinement_detail::make_setup(h, tree, p);
  RefinementGrid g;
  g.origin = {tree.origin().x, tree.origin().y, tree.origin().z};
  g.side = tree.side(0);
  g.depth1 = s.depth1;
  g.max_levels = std::clamp(p.max_levels, 0, refinement_detail::kMaxDepth - s.depth1);
  for (int k = 0; k < g.max_levels; ++k) g.level_radius.push_back(s.rho1 / double(int64_t(1) << k));
  return g;
}

bool inside(const std::array<double, 3>& p, const std::array<double, 3>& lo,
            const std::array<double, 3>& hi) {
  for (int a = 0; a < 3; ++a)
    if (!(p[size_t(a)] > lo[size_t(a)] && p[size_t(a)] < hi[size_t(a)])) return false;
  return true;
}

std::array<double, 3> centre(const std::array<double, 3>& lo, const std::array<double, 3>& hi) {
  return {(lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, (lo[2] + hi[2]) / 2};
}

PointHierarchy suffix(const PointHierarchy& h, size_t first) {
  PointHierarchy out;
  for_each_point_array(out, h, [first](auto& dst, const auto& src) {
    if (src.size() > first) dst.assign(src.begin() + ptrdiff_t(first), src.end());
  });
  return out;
}

}  // namespace

int block_depth(const RefinementGrid& grid, int level) {
  return std::max(0, grid.depth1 + level - 1 - kBlockDepthOffset);
}

void block_box(const RefinementGrid& grid, const RefinementBlock& b, std::array<double, 3>& lo,
               std::array<double, 3>& hi) {
  const double s = grid.side / double(int64_t(1) << block_depth(grid, b.level));
  const int64_t c[3] = {b.x, b.y, b.z};
  for (size_t a = 0; a < 3; ++a) {
    lo[a] = grid.origin[a] + double(c[a]) * s;
    hi[a] = lo[a] + s;
  }
}

bool parse_block_id(const std::string& id, RefinementBlock& out) {
  int64_t v[4] = {0, 0, 0, 0};
  const char* p = id.data();
  const char* end = id.data() + id.size();
  for (int i = 0; i < 4; ++i) {
    if (i > 0) {
      if (p == end || *p != '-') return false;
      ++p;
    }
    if (p == end || *p < '0' || *p > '9' ||
        (*p == '0' && p + 1 < end && p[1] >= '0' && p[1] <= '9'))
      return false;
    auto [next, ec] = std::from_chars(p, end, v[i]);
    if (ec != std::errc() || next - p > 9) return false;
    p = next;
  }
  if (p != end || v[0] < 1 || v[0] > 64) return false;
  out = {int(v[0]), v[1], v[2], v[3]};
  return true;
}

std::string block_id(const RefinementBlock& b) {
  return std::to_string(b.level) + "-" + std::to_string(b.x) + "-" + std::to_string(b.y) + "-" +
         std::to_string(b.z);
}

std::string block_problem(const RefinementGrid& grid, const RefinementBlock& b) {
  if (b.level < 1 || b.level > grid.max_levels)
    return "refinement level " + std::to_string(b.level) + " is outside 1.." +
           std::to_string(grid.max_levels);
  const int64_t n = int64_t(1) << block_depth(grid, b.level);
  if (b.x < 0 || b.y < 0 || b.z < 0 || b.x >= n || b.y >= n || b.z >= n)
    return "block " + block_id(b) + " is outside the grid (coordinates 0.." +
           std::to_string(n - 1) + " at level " + std::to_string(b.level) + ")";
  return {};
}

RefinementGrid refinement_grid(const PointHierarchy& hierarchy, const TriangleMesh& mesh,
                               const RefinementParams& params) {
  RefinementInput in;
  in.hierarchy = &hierarchy;
  in.mesh = &mesh;
  check_inputs(in);
  Octree tree(mesh);
  RefinementGrid g = make_grid(tree, hierarchy, params);
  if (g.max_levels < 1) return g;
  // Down the octree to the level-1 block depth, keeping the boxes with triangles.
  const int depth = block_depth(g, 1);
  std::vector<uint64_t> level{cell_key(0, 0, 0, 0)}, next, kids;
  if (tree.faces(level[0]).empty()) return g;
  for (int d = 0; d < depth; ++d) {
    next.clear();
    for (uint64_t k : level) {
      tree.children(k, kids);
      next.insert(next.end(), kids.begin(), kids.end());
    }
    level.swap(next);
  }
  std::sort(level.begin(), level.end());
  for (uint64_t k : level) {
    const auto c = refinement_detail::key_xyz(k);
    g.level1_blocks.push_back({c[0], c[1], c[2]});
  }
  return g;
}

RefinementBlockResult build_refinement_block(const RefinementInput& input,
                                             const RefinementBlock& block,
                                             const RefinementParams& params) {
  const auto t0 = std::chrono::steady_clock::now();
  check_inputs(input);
  RefinementGrid grid;
  {
    Octree tree(*input.mesh);
    grid = make_grid(tree, *input.hierarchy, params);
  }
  const std::string problem = block_problem(grid, block);
  if (!problem.empty()) throw InvalidInput(problem);
  std::array<double, 3> lo{}, hi{};
  block_box(grid, block, lo, hi);
  const std::array<double, 3> mid = centre(lo, hi);
  RefinementInput in = input;
  // The boxes that hold the block and the boxes inside it, down to the block's level (centres
  // never lie on a boundary of a coarser box, so the test is exact in floating point).
  in.wanted = [&](const RefinementCell& c) {
    if (c.level > block.level) return false;
    return inside(mid, c.lo, c.hi) || inside(centre(c.lo, c.hi), lo, hi);
  };
  RefinementParams p = params;
  p.max_levels = block.level;
  RefinementResult r = build_refinement(in, p);
  RefinementBlockResult out;
  out.built_points = int64_t(r.points.size());
  out.capped = r.capped && int(r.level_points.size()) < block.level;
  if (!out.capped) {
    // Levels come coarse first, so the block's level is the suffix.
    size_t first = 0;
    while (first < r.points.size() && r.points.level[first] != -block.level) ++first;
    out.points = suffix(r.points, first);
  }
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

}  // namespace stipple
