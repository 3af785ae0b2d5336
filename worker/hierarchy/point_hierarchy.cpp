#include "hierarchy/point_hierarchy.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <memory>
#include <string>

#include "errors/errors.h"
#include "hierarchy/memory_trace.h"
#include "hierarchy/parallel.h"
#include "hierarchy/point_mapping.h"
#include "hierarchy/point_release.h"
#include "hierarchy/random.h"
#include "hierarchy/spacing.h"
#include "hierarchy/spatial_hash.h"
#include "hierarchy/surface_walk.h"
#include "hierarchy/visibility.h"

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
void validate(const SurfaceMesh& mesh, const InputMapping& map, const PatchHierarchy& patches,
              const TriangleMesh& input, const PointHierarchyParams& p) {
  if (p.target_points < 1) throw InvalidInput("points must be at least 1");
  const size_t nt = mesh.triangles.size();
  if (patches.levels.empty() || patches.levels[0].size() != nt)
    throw InvalidInput("patch hierarchy does not match the working mesh");
  if (map.size() != nt) throw InvalidInput("working mesh lacks its input-face mapping");
  for (size_t t = 0; t < nt; ++t)
    if (map.face(t) >= input.triangles.size())
      throw InvalidInput("working triangle " + std::to_string(t) + " maps to input face " +
                         std::to_string(map.face(t)) + " out of range");
  for (const auto& tr : input.triangles)
    for (uint32_t v : tr)
      if (v >= input.positions.size()) throw InvalidInput("input mesh vertex index out of range");
}

// Which patch level is which point level: the finest point level stands for the finest patch
// level k with at least target_points patches; prefix sizes follow the patch counts scaled so
// that the total is target_points, strictly decreasing coarse-ward.
struct LevelPlan {
  int k = 0;                    // patch level of point level 0
  std::vector<int64_t> prefix;  // prefix[j]: points of levels >= j
  // Per top-level patch: the share of the surface area of its part (the edge-connected piece of
  // the working mesh it lies on; fusion never crosses parts, so each top patch is in one).
  std::vector<double> part_fraction;
};

// part_fraction of the plan: parts are the connected pieces of the top level's patch graph.
std::vector<double> part_fractions(const PatchHierarchy& patches) {
  const PatchLevel& top = patches.levels.back();
  const size_t n = top.size();
  std::vector<uint32_t> part(n, UINT32_MAX), stack;
  std::vector<double> part_area;
  double total = 0;
  for (size_t s = 0; s < n; ++s) {
    if (part[s] != UINT32_MAX) continue;
    const auto id = uint32_t(part_area.size());
    part_area.push_back(0);
    part[s] = id;
    stack.assign(1, uint32_t(s));
    while (!stack.empty()) {
      const uint32_t q = stack.back();
      stack.pop_back();
      part_area[id] += top.area[q];
      for (uint32_t e = top.neighbour_offset[q]; e < top.neighbour_offset[q + 1]; ++e)
        if (part[top.neighbour[e]] == UINT32_MAX) {
          part[top.neighbour[e]] = id;
          stack.push_back(top.neighbour[e]);
        }
    }
  }
  for (double a : part_area) total += a;
  std::vector<double> fraction(n, 1.0);
  if (total > 0)
    for (size_t q = 0; q < n; ++q) fraction[q] = part_area[part[q]] / total;
  return fraction;
}

LevelPlan plan_levels(const PatchHierarchy& patches, int64_t target) {
  const int top = int(patches.levels.size()) - 1;
  auto count = [&](int l) { return int64_t(patches.levels[size_t(l)].size()); };
  LevelPlan plan;
  for (int l = top; l >= 0; --l)
    if (count(l) >= target) {
      plan.k = l;
      break;
    }
  const int J = top - plan.k;
  const double scale = double(target) / double(count(plan.k));
  auto& prefix = plan.prefix;
  prefix.resize(size_t(J + 1));
  for (int j = 0; j <= J; ++j)
    prefix[size_t(j)] = std::max<int64_t>(1, std::llround(scale * double(count(plan.k + j))));
  prefix[0] = target;
  for (int j = J - 1; j >= 0; --j)
    prefix[size_t(j)] = std::max(prefix[size_t(j)], prefix[size_t(j) + 1] + 1);
  return plan;
}

// The points fixed so far (coarse levels first), in fixing order.
struct FixedPoints {
  std::vector<SurfaceLocation> loc;  // walker triangles
  std::vector<Vec3> pos;
  std::vector<int32_t> level;
  std::vector<double> radius;
};

// What every attempt at one point level shares.
struct LevelContext {
  const PointHierarchyParams& p;
  const PatchHierarchy& patches;
  const SurfaceWalker& walker;
  const FixedPoints& fixed;
  const BoundaryWalls* walls;
  ThreadPool& pool;
  int j = 0, h = 0, g = 0;  // point level, its patch level, its graph level
  int64_t prefix = 0, new_count = 0;
  double R = 0, dh = 0;  // repRadius and d_hex of the prefix
  bool tiny = false;
  OccupiedPatches occupied;
  std::vector<uint8_t> excluded_top;  // top patches of parts below one point's share
  // The finest level of a consuming build (one attempt): the patch levels are freed once its
  // tokens have their start locations, before the polish, the stage's memory peak.
  PatchHierarchy* release_patches = nullptr;

  // Attempt 0 uses the level's own seeds; restarts of tiny levels use derived ones.
  uint64_t seed_for(uint64_t purpose, int attempt) const {
    return derive_seed(p.seed, uint64_t(j), purpose + 1000 * uint64_t(attempt));
  }
};

struct Attempt {
  std::vector<SurfaceLocation> loc;
  TokenRelaxationResult relaxation;
};

// Tokens start at their node's centre; a token sharing its node with an earlier one (more tokens
// than free nodes) starts at a random point of the centre's triangle instead, so that no pile of
// coincident points reaches the polish.
std::vector<SurfaceLocation> start_locations(const LevelContext& c,
                                             const std::vector<uint32_t>& token_node,
                                             uint64_t spread_seed) {
  const PatchLevel& graph = c.patches.levels[size_t(c.g)];
  std::vector<SurfaceLocation> loc(token_node.size());
  std::vector<uint8_t> used(graph.size(), 0);
  for (size_t i = 0; i < token_node.size(); ++i) {
    const uint32_t v = token_node[i];
    const uint32_t t = c.walker.internal(graph.centre_triangle[v]);
    if (!used[v]) {
      used[v] = 1;
      loc[i] = {t, graph.centre_bary[v][0], graph.centre_bary[v][1]};
    } else {
      Rng r(hash64(spread_seed, uint64_t(i)));
      const double a = std::sqrt(r.uniform()), b = r.uniform();
      loc[i] = {t, a * (1 - b), a * b};
    }
  }
  return loc;
}

// Closing holes (our addition): Lloyd steps towards the centroids of the points' cells, then a few
// local polish iterations that part the pairs the Lloyd steps brought close (docs/ALGORITHM.md,
// "Closing holes"). Coarse levels get coarse_factor times the steps of both.
void close_holes(const LevelContext& c, const PolishRequest& rq,
                 std::vector<SurfaceLocation>& loc) {
  CentroidalParams cp = c.p.centroidal;
  if (rq.finest && !rq.coarse && cp.finest_iterations >= 0 && cp.iterations > 0) {
    cp.iterations = cp.finest_iterations;
    cp.step = cp.finest_step;
    cp.polish_after = cp.finest_polish_after;
  }
  if (cp.iterations <= 0) return;
  const int factor = rq.coarse ? std::max(1, cp.coarse_factor) : 1;
  cp.iterations *= factor;
  CentroidalRequest cr;
  cr.d_hex = c.dh;
  cr.walls = c.walls;
  centroidal_points(c.walker, loc, c.fixed.pos, cr, cp, c.pool);
  if (cp.polish_after <= 0 || c.p.polish.iterations <= 0) return;
  PolishParams pp = c.p.polish;
  pp.iterations = cp.polish_after * factor;
  pp.wide_fraction = pp.fine_wide_fraction = 0;  // local radius only
  PolishRequest after = rq;
  after.coarse = false;  // the factor is applied above
  after.finest = false;  // polish_after counts as given
  after.iteration_factor = 1;
  polish_points(c.walker, loc, c.fixed.pos, after, pp, c.pool);
}

// Whether the token rule runs on the level of `c` (then its graph's adjacency is read).
bool graph_adjacency_read(const LevelContext& c) {
  const double free_nodes =
      double(c.patches.levels[size_t(c.g)].size()) - double(c.fixed.loc.size());
  return relaxation_applies(c.p.relaxation, c.h, c.p.placement.descend_levels, free_nodes,
                            c.new_count);
}

// One build of a level: placement (4.1), token relaxation (4.2-4.5) where it applies, polish.
Attempt run_attempt(const LevelContext& c, int attempt, PhaseClock& clock) {
  PlacementRequest pr;
  pr.patch_level = c.h;
  pr.graph_level = c.g;
  pr.tokens = c.new_count;
  pr.order_seed = c.seed_for(kPurposeOrder, attempt);
  pr.place_seed = c.seed_for(kPurposePlace, attempt);
  pr.order_cell = c.R;
  pr.excluded_top = &c.excluded_top;
  PlacementResult placed = place_tokens(c.patches, c.occupied, pr, c.pool);
  clock.lap(1);

  const PatchLevel& graph = c.patches.levels[size_t(c.g)];
  Attempt a;
  if (graph_adjacency_read(c)) {
    TokenRelaxationParams tp;
    tp.rep_radius = c.R;
    a.relaxation =
        relax_tokens(graph, std::move(placed.token_node), c.fixed.pos, c.occupied.node, tp, c.pool);
  } else {
    a.relaxation.token_node = std::move(placed.token_node);  // energy stays empty: skipped
  }
  a.loc = start_locations(c, a.relaxation.token_node, c.seed_for(kPurposeSpread, attempt));
  if (c.release_patches) *c.release_patches = PatchHierarchy{};  // the polish does not read them
  clock.lap(2);

  PolishRequest rq;
  rq.d_hex = c.dh;
  rq.coarse = c.new_count * 16 <= c.p.target_points;
  rq.finest = !rq.coarse;  // the two finest levels: ~95% of the points and of the work
  rq.iteration_factor = c.tiny ? c.p.tiny.polish_factor : 1;
  rq.seed = c.seed_for(kPurposeJitter, attempt);
  rq.walls = c.walls;
  polish_points(c.walker, a.loc, c.fixed.pos, rq, c.p.polish, c.pool);
  close_holes(c, rq, a.loc);
  clock.lap(3);
  return a;
}

// The smallest distance from a new point of `cand` to any other point of the prefix.
double min_distance(const LevelContext& c, const std::vector<SurfaceLocation>& cand) {
  std::vector<Vec3> all = c.fixed.pos;
  for (const auto& l : cand) all.push_back(c.walker.position(l));
  SpatialHash grid;
  grid.build(all, 2 * c.dh);
  std::vector<std::pair<double, uint32_t>> nn;
  double best = INFINITY;
  for (size_t i = c.fixed.pos.size(); i < all.size(); ++i) {
    grid.nearest_hint(all[i], uint32_t(i), 1, c.dh, nn);
    if (!nn.empty()) best = std::min(best, nn[0].first);
  }
  return best;
}

// Tiny levels are built several times; the attempt with the largest minimum distance wins (ties:
// the earlier attempt).
Attempt build_level(const LevelContext& c, PhaseClock& clock) {
  const int attempts = c.tiny ? std::max(1, c.p.tiny.attempts) : 1;
  Attempt best = run_attempt(c, 0, clock);
  if (attempts == 1) return best;
  double best_score = min_distance(c, best.loc);
  for (int a = 1; a < attempts; ++a) {
    Attempt cand = run_attempt(c, a, clock);
    const double score = min_distance(c, cand.loc);
    if (score > best_score) {
      best_score = score;
      best = std::move(cand);
    }
  }
  return best;
}

LevelContext level_context(const PointHierarchyParams& p, const PatchHierarchy& patches,
                           const SurfaceWalker& walker, const FixedPoints& fixed,
                           const BoundaryWalls* walls, ThreadPool& pool, const LevelPlan& plan,
                           int j, double area) {
  LevelContext c{p, patches, walker, fixed, walls, pool, 0,  0,      0,
                 0, 0,       0,      0,     false, {},   {}, nullptr};
  c.j = j;
  c.h = plan.k + j;
  c.g = graph_level_for(c.h, p.placement);
  c.prefix = plan.prefix[size_t(j)];
  c.new_count = c.prefix - int64_t(fixed.pos.size());
  c.R = 2.0 * std::sqrt(area / double(c.prefix) / M_PI);  // repRadius = 1.128 sqrt(a/n)
  c.dh = hex_spacing(area, double(c.prefix));
  c.tiny = c.new_count <= p.tiny.points;
  std::vector<uint32_t> fixed_triangles(fixed.loc.size());
  for (size_t i = 0; i < fixed.loc.size(); ++i)
    fixed_triangles[i] = walker.external(fixed.loc[i].tri);
  c.occupied = occupied_patches(patches, fixed_triangles, c.h, c.g);
  if (p.part_share_rule) {
    c.excluded_top.resize(plan.part_fraction.size());
    for (size_t q = 0; q < plan.part_fraction.size(); ++q)
      c.excluded_top[q] = plan.part_fraction[q] * double(c.prefix) < 1.0;
  }
  return c;
}

// Fixes the level's points (freeing `loc`: 24 B per point) and gives them radii (4.6).
void fix_level(const LevelContext& c, std::vector<SurfaceLocation>&& loc, FixedPoints& f) {
  const size_t first_new = f.pos.size();
  for (const auto& l : loc) {
    f.loc.push_back(l);
    f.pos.push_back(c.walker.position(l));
    f.level.push_back(c.j);
  }
  std::vector<SurfaceLocation>().swap(loc);
  return_free_memory();  // the polish's grids and lists, before the radii's
  assign_radii(f.pos, first_new, c.dh, c.p.radii, f.radius, c.pool);
}

void require_mapping(const SurfaceMesh& m) {
  if (m.input_face.size() != m.triangles.size() || m.corner_uv.size() != m.triangles.size())
    throw InvalidInput("working mesh lacks its input-face mapping");
}

PointHierarchyResult build(const SurfaceMesh& mesh, const InputMapping& map,
                           const PatchHierarchy& patches, const TriangleMesh& input,
                           const PointHierarchyParams& p,
                           const std::function<void(double)>& progress,
                           const PointStageRelease& release) {
  validate(mesh, map, patches, input, p);
  double area = 0;
  for (double a : patches.levels[0].area) area += a;
  if (!(area > 0)) throw InvalidInput("mesh has zero surface area");

  PhaseClock clock;
  ThreadPool pool(p.threads);
  LevelPlan plan = plan_levels(patches, p.target_points);
  plan.part_fraction = part_fractions(patches);
  const BoundaryWalls walls = boundary_walls(mesh, map, input, patches.edge_neighbour);
  std::unique_ptr<const SurfaceWalker> walker_owner = make_walker(mesh, patches, release);
  const SurfaceWalker& walker = *walker_owner;
  release_geometry(release);
  return_free_memory();
  trace_memory("walker, geometry released");
  const int J = int(plan.prefix.size()) - 1;
  FixedPoints fixed;
  fixed.loc.reserve(size_t(p.target_points));
  fixed.pos.reserve(size_t(p.target_points));

  PointHierarchyResult result;
  result.levels.resize(size_t(J + 1));
  for (int j = J; j >= 0; --j) {
    clock.lap(0);
    LevelContext c = level_context(p, patches, walker, fixed, p.polish.walls ? &walls : nullptr,
                                   pool, plan, j, area);
    if (j == 0 && !c.tiny) c.release_patches = release.patches;
    if (j == 0 && release.patches)
      release_unread_patch_fields(*release.patches, c.g, graph_adjacency_read(c));
    Attempt built = build_level(c, clock);
    clock.lap(3);
    fix_level(c, std::move(built.loc), fixed);
    clock.lap(4);
    LevelStats& st = result.levels[size_t(j)];
    st.level = j;
    st.points = c.new_count;
    st.graph_level = c.g;
    st.iterations = built.relaxation.iterations;
    st.energy = std::move(built.relaxation.energy);
    if (progress) progress(std::min(1.0, double(fixed.pos.size()) / double(p.target_points)));
  }

  if (release.patches) *release.patches = PatchHierarchy{};  // (tiny builds) not read below
  clock.lap(0);
  std::vector<Vec3>().swap(fixed.pos);  // dead: the mapping starts from fixed.loc
  WorkingLocations detached = detach_from_walker(walker, map, input, std::move(fixed.loc), pool);
  walker_owner.reset();  // the last reader of the walker (88 B per working triangle)
  return_free_memory();
  PointHierarchy mapped = map_to_input(detached, map, input, pool);
  detached = {};
  const OrderResult order = order_points(fixed.level, fixed.radius);
  result.points = gather_in_order(mapped, fixed.level, order);
  if (clock.on) std::fprintf(stderr, "hierarchy: %lld radii clamped\n", (long long)order.clamped);
  clock.lap(5);
  return result;
}

}  // namespace

PointHierarchyResult build_point_hierarchy(const SurfaceMesh& mesh, const PatchHierarchy& patches,
                                           const TriangleMesh& input, const PointHierarchyParams& p,
                                           const std::function<void(double)>& progress) {
  require_mapping(mesh);
  return build(mesh, InputMapping(mesh), patches, input, p, progress, {});
}

PointHierarchyResult build_point_hierarchy(SurfaceMesh&& mesh, PatchHierarchy&& patches,
                                           const TriangleMesh& input, const PointHierarchyParams& p,
                                           const std::function<void(double)>& progress) {
  require_mapping(mesh);
  InputMapping map = InputMapping::take(mesh);
  return build(mesh, map, patches, input, p, progress, {&mesh, &patches});
}

PointHierarchyResult build_point_hierarchy(SurfaceMesh&& mesh, InputMapping&& map,
                                           PatchHierarchy&& patches, const TriangleMesh& input,
                                           const PointHierarchyParams& p,
                                           const std::function<void(double)>& progress) {
  const InputMapping owned = std::move(map);  // freed with this build
  return build(mesh, owned, patches, input, p, progress, {&mesh, &patches});
}

double target_face_area(double surface_area, int64_t target_points, double faces_per_point) {
  if (!(surface_area > 0)) throw InvalidInput("mesh has zero surface area");
  if (target_points < 1) throw InvalidInput("points must be at least 1");
  if (!(faces_per_point > 0)) throw InvalidInput("faces per point must be positive");
  return surface_area / (faces_per_point * double(target_points));
}

PointHierarchyParams paper_point_hierarchy_params(PointHierarchyParams p) {
  p.relaxation.every_level = true;
  p.polish.iterations = 0;
  p.centroidal.iterations = 0;
  p.part_share_rule = false;
  p.tiny.attempts = 1;
  return p;
}

}  // namespace stipple
