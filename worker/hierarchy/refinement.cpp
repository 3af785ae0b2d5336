// Finer levels on demand (refinement.h; docs/ALGORITHM.md "Finer levels on demand").
#include "hierarchy/refinement.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <set>

#include "errors/errors.h"
#include "hierarchy/random.h"
#include "hierarchy/refinement_cells.h"
#include "hierarchy/spatial_hash.h"

namespace stipple {
namespace {

using refinement_detail::Candidate;
using refinement_detail::kHexCell;
using refinement_detail::Octree;
using refinement_detail::Setup;
using refinement_detail::to_vec;

constexpr uint64_t kPurposeCandidates = 0x5245464e;  // "REFN"

// The cells the selector asks for, per level (index k - 1), ascending keys.
std::vector<std::vector<uint64_t>> select_cells(Octree& tree, const Setup& s, int levels,
                                                double rho1, const RefinementSelector& wanted) {
  std::vector<std::vector<uint64_t>> out(size_t(std::max(levels, 0)));
  std::vector<uint64_t> stack{refinement_detail::cell_key(0, 0, 0, 0)}, kids;
  if (tree.faces(stack[0]).empty() || levels <= 0) return out;
  while (!stack.empty()) {
    const uint64_t key = stack.back();
    stack.pop_back();
    const int d = refinement_detail::key_depth(key);
    const int level = std::max(1, d - s.depth1 + 1);
    RefinementCell cell;
    cell.level = level;
    Vec3 lo, hi;
    tree.box(key, lo, hi);
    cell.lo = {lo.x, lo.y, lo.z};
    cell.hi = {hi.x, hi.y, hi.z};
    cell.max_radius = rho1 / double(int64_t(1) << (level - 1));
    if (wanted && !wanted(cell)) continue;
    if (d >= s.depth1) out[size_t(level - 1)].push_back(key);
    if (d >= s.depth1 + levels - 1) continue;
    tree.children(key, kids);
    stack.insert(stack.end(), kids.begin(), kids.end());
  }
  for (auto& v : out) std::sort(v.begin(), v.end());
  return out;
}

// Grows the selection so that every level holds the cells its finer level's result depends on.
void close_dependencies(Octree& tree, std::vector<std::vector<uint64_t>>& cells) {
  std::vector<uint64_t> around;
  for (size_t k = cells.size(); k-- > 1;) {
    std::set<uint64_t> need(cells[k - 1].begin(), cells[k - 1].end());
    for (uint64_t c : cells[k]) {
      tree.block(c, around);
      for (uint64_t n : around) {
        const uint64_t parent = refinement_detail::key_parent(n);
        if (!tree.faces(parent).empty()) need.insert(parent);
      }
    }
    cells[k - 1].assign(need.begin(), need.end());
  }
}

// Luby rounds: a candidate is taken when no undecided neighbour within r has a higher priority
// (ties: the earlier candidate, i.e. smaller (cell, face, draw)); its undecided neighbours leave.
std::vector<uint8_t> select_independent(const std::vector<Candidate>& cand,
                                        std::vector<uint8_t> state, double r, int rounds) {
  std::vector<Vec3> pos(cand.size());
  for (size_t i = 0; i < cand.size(); ++i) pos[i] = cand[i].p;
  SpatialHash hash;
  hash.build(pos, r);
  std::vector<uint32_t> open, taken;  // the undecided candidates, ascending
  for (size_t i = 0; i < cand.size(); ++i)
    if (state[i] == 0) open.push_back(uint32_t(i));
  for (int round = 0; round < rounds && !open.empty(); ++round) {
    taken.clear();
    for (uint32_t i : open) {
      bool best = true;
      hash.for_each_within(pos[i], r, [&](uint32_t j, double) {
        if (j == i || state[j] != 0) return;
        if (cand[j].priority > cand[i].priority || (cand[j].priority == cand[i].priority && j < i))
          best = false;
      });
      if (best) taken.push_back(i);
    }
    for (uint32_t i : taken) state[i] = 1;
    for (uint32_t i : taken)
      hash.for_each_within(pos[i], r, [&](uint32_t j, double) {
        if (state[j] == 0) state[j] = 2;
      });
    std::erase_if(open, [&](uint32_t i) { return state[i] != 0; });
  }
  return state;
}

struct RefineLevel {
  Octree* tree = nullptr;
  const SpatialHash* coarse = nullptr;  // the hierarchy's points
  const std::vector<Vec3>* refined = nullptr;
  uint64_t seed = 0;
  double rho = 0;
  double spacing = 0;
};

// The accepted points of one level in `cells` (unsorted), each as its candidate.
std::vector<Candidate> build_level(const RefineLevel& c, int level,
                                   const std::vector<uint64_t>& cells, const RefinementParams& p,
                                   int64_t& candidate_count) {
  std::set<uint64_t> region;
  std::vector<uint64_t> around;
  for (uint64_t k : cells) {
    c.tree->block(k, around);
    for (uint64_t n : around)
      if (!c.tree->faces(n).empty()) region.insert(n);
  }
  const double lambda = p.oversample / (kHexCell * c.rho * c.rho);
  const uint64_t level_seed = derive_seed(c.seed, uint64_t(level), kPurposeCandidates);
  std::vector<Candidate> cand;
  std::vector<uint8_t> wanted_cell;
  for (uint64_t k : region) {
    const auto index = uint32_t(wanted_cell.size());
    wanted_cell.push_back(std::binary_search(cells.begin(), cells.end(), k) ? 1 : 0);
    for (uint32_t f : c.tree->faces(k))
      refinement_detail::sample_candidates(*c.tree, k, f, lambda, level_seed, index, cand);
  }
  candidate_count += int64_t(cand.size());
  const double r = c.spacing * c.rho;
  std::vector<uint8_t> state(cand.size(), 0);
  SpatialHash finer;
  finer.build(*c.refined, r);
  for (size_t i = 0; i < cand.size(); ++i) {
    auto repel = [&](uint32_t, double) { state[i] = 2; };
    c.coarse->for_each_within(cand[i].p, r, repel);
    if (state[i] == 0) finer.for_each_within(cand[i].p, r, repel);
  }
  state = select_independent(cand, std::move(state), r, p.rounds);
  std::vector<Candidate> out;
  for (size_t i = 0; i < cand.size(); ++i)
    if (state[i] == 1 && wanted_cell[cand[i].cell]) out.push_back(cand[i]);
  return out;
}

double unit_from(uint64_t priority) { return double(hash64(priority, 7) >> 11) * 0x1.0p-53; }

void append_level(const PointHierarchy& h, const SpatialHash& coarse, const Octree& tree,
                  const Setup& s, int level, double rho, double jitter, std::vector<Candidate>& pts,
                  PointHierarchy& out) {
  std::vector<float> radius(pts.size());
  for (size_t i = 0; i < pts.size(); ++i)
    radius[i] = float(rho * (1 + jitter * (2 * unit_from(pts[i].priority) - 1)));
  std::vector<uint32_t> order(pts.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = uint32_t(i);
  // pts come in (cell, face, draw) order: a stable sort by radius keeps it for ties.
  std::stable_sort(order.begin(), order.end(),
                   [&](uint32_t a, uint32_t b) { return radius[a] > radius[b]; });
  const bool colour = !h.albedo.empty() && h.colour.size() == h.size();
  std::vector<std::pair<double, uint32_t>> near;
  for (uint32_t i : order) {
    const Candidate& c = pts[i];
    const Vec3 n = tree.face_data()[c.face].normal * s.normal_sign;
    out.position.push_back({float(c.p.x), float(c.p.y), float(c.p.z)});
    out.normal.push_back({float(n.x), float(n.y), float(n.z)});
    out.radius.push_back(radius[i]);
    out.level.push_back(-level);
    out.face.push_back(int32_t(c.face));
    out.uv.push_back({c.u, c.v});
    if (colour) {  // the colour of the nearest hierarchy point
      coarse.nearest(c.p, UINT32_MAX, 1, near);
      const size_t j = near.empty() ? 0 : near[0].second;
      out.albedo.push_back(h.albedo[j]);
      out.colour.push_back(h.colour[j]);
    }
  }
}

}  // namespace

namespace refinement_detail {

Setup make_setup(const PointHierarchy& h, const Octree& tree, const RefinementParams& p) {
  std::vector<float> finest;
  float smallest = h.radius.empty() ? 0.0f : h.radius[0];
  for (size_t i = 0; i < h.size(); ++i) {
    if (h.level[i] == 0) finest.push_back(h.radius[i]);
    smallest = std::min(smallest, h.radius[i]);
  }
  if (finest.empty()) finest.push_back(smallest);
  std::nth_element(finest.begin(), finest.begin() + ptrdiff_t(finest.size() / 2), finest.end());
  const double rho0 = finest[finest.size() / 2];
  Setup s;
  s.rho1 = std::min(0.5 * rho0, 0.999 * double(smallest) / (1 + p.radius_jitter));
  // The hierarchy's own density per radius: area / (sqrt(3)/2 rho0^2 N) (about 0.95 for ours).
  // The refinement keeps it (4x the points per level), so the tone does not step at level 0.
  double area = 0;
  for (const auto& f : tree.face_data()) area += 0.5 * f.area2;
  const double law = area / (kHexCell * rho0 * rho0 * double(h.size()));
  // Measured: the refinement's area / (sqrt(3)/2 rho^2 n) grows as spacing^1.44.
  s.spacing = p.spacing * std::pow(std::clamp(law, 0.7, 1.3), 1.0 / 1.44);
  // Level-1 cells at least 2 * rounds conflict radii wide: a cell's result depends on its 27.
  const double min_side = 2.0 * p.rounds * s.spacing * s.rho1;
  while (s.depth1 < refinement_detail::kMaxDepth - 1 && tree.side(s.depth1 + 1) >= min_side)
    ++s.depth1;
  const auto& fd = tree.face_data();
  const auto f0 = size_t(h.face[0]);
  if (f0 < fd.size() && dot(fd[f0].normal, to_vec(h.normal[0])) < 0) s.normal_sign = -1;
  return s;
}

}  // namespace refinement_detail

RefinementResult build_refinement(const RefinementInput& input, const RefinementParams& params) {
  const auto t0 = std::chrono::steady_clock::now();
  if (!input.hierarchy || input.hierarchy->size() == 0)
    throw InvalidInput("refinement: the hierarchy is empty");
  if (!input.mesh || input.mesh->triangles.empty())
    throw InvalidInput("refinement: the mesh is empty");
  const PointHierarchy& h = *input.hierarchy;
  Octree tree(*input.mesh);
  const Setup s = refinement_detail::make_setup(h, tree, params);
  const int levels = std::clamp(params.max_levels, 0, refinement_detail::kMaxDepth - s.depth1);
  auto cells = select_cells(tree, s, levels, s.rho1, input.wanted);
  while (!cells.empty() && cells.back().empty()) cells.pop_back();
  RefinementResult res;
  for (const auto& v : cells) res.level_cells.push_back(int64_t(v.size()));
  close_dependencies(tree, cells);

  std::vector<Vec3> coarse_pos(h.size()), refined;
  for (size_t i = 0; i < h.size(); ++i) coarse_pos[i] = to_vec(h.position[i]);
  SpatialHash coarse;
  coarse.build(coarse_pos, s.spacing * s.rho1);
  RefineLevel ctx{&tree, &coarse, &refined, input.seed, s.rho1, s.spacing};
  for (size_t k = 0; k < cells.size(); ++k) {
    const int level = int(k) + 1;
    ctx.rho = s.rho1 / double(int64_t(1) << k);
    // A cell of side a holds about a^2 of surface: a level estimated at twice the budget left is
    // not built at all (bounds time and memory); otherwise it is built and counted exactly.
    const double side = tree.side(s.depth1 + int(k));
    const double estimate = double(cells[k].size()) * side * side / (kHexCell * ctx.rho * ctx.rho);
    if (double(res.points.size()) + 0.5 * estimate > double(params.max_points)) {
      res.capped = true;
      res.level_cells.resize(k);
      break;
    }
    std::vector<Candidate> pts = build_level(ctx, level, cells[k], params, res.candidates);
    if (int64_t(res.points.size() + pts.size()) > params.max_points) {
      res.capped = true;
      res.level_cells.resize(k);
      break;
    }
    for (const auto& c : pts) refined.push_back(c.p);
    append_level(h, coarse, tree, s, level, ctx.rho, params.radius_jitter, pts, res.points);
    res.level_radius.push_back(ctx.rho);
    res.level_points.push_back(int64_t(pts.size()));
  }
  res.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return res;
}

PointHierarchy append_refinement(const PointHierarchy& hierarchy,
                                 const PointHierarchy& refinement) {
  PointHierarchy out = hierarchy;
  for_each_point_array(out, refinement,
                       [](auto& a, const auto& b) { a.insert(a.end(), b.begin(), b.end()); });
  // Colour only when both have it for every point: a half-coloured hierarchy has none.
  if (hierarchy.albedo.empty() || refinement.albedo.size() != refinement.size()) {
    out.albedo.clear();
    out.colour.clear();
  }
  return out;
}

}  // namespace stipple
