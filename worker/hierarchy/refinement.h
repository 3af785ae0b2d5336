#pragma once
// Finer levels on demand (issue 13, deep zoom): extra points below the finest level of a finished
// hierarchy, only where a view needs them (docs/ALGORITHM.md, "Finer levels on demand").
//
// The surface is cut by a fixed octree over the mesh's bounding cube. Refinement level k (1 = the
// first below the hierarchy's finest) lives in the cells of depth D1 + k - 1; its points have
// radius rho_k = rho_1 / 2^(k-1) (4x the density per level: the hierarchy's law "radius = the
// spacing of its prefix" continued) and are a maximal-ish Poisson-disk set (conflict radius
// spacing * rho_k) of random candidates on the mesh triangles, repelled by every coarser point,
// which never moves. Every choice is a function of (seed, level, cell, face) and of the 27 cells
// around a cell, so a point's bytes do not depend on which region, order or thread count asked.
#include <array>
#include <cstdint>
#include <functional>
#include <vector>

#include "format/hierarchy.h"
#include "format/triangle_mesh.h"

namespace stipple {

// A box of the refinement octree asked about at a refinement level.
struct RefinementCell {
  int level = 1;  // 1 = the first level below the hierarchy's finest
  std::array<double, 3> lo{}, hi{};
  double max_radius = 0;  // the largest radius a point of that level can have
};

// The view's rule: true when points of `cell.level` may be drawn somewhere inside `cell`. Must be
// monotone (true for a box implies true for every box containing it, and for lower levels).
using RefinementSelector = std::function<bool(const RefinementCell&)>;

struct RefinementInput {
  const PointHierarchy* hierarchy = nullptr;  // sorted as the contract says; levels >= 0
  const TriangleMesh* mesh = nullptr;         // the input mesh the points lie on (mesh.drc)
  uint64_t seed = 1;                          // the build's seed
  RefinementSelector wanted;                  // empty: every cell (the whole surface)
};

struct RefinementParams {
  int max_levels = 6;            // refinement levels at most (6: 64x finer spacing, 4096x points)
  int64_t max_points = 2000000;  // cap on extra points; a level that would pass it is not built
  // Conflict radius / rho_k, for a hierarchy whose density follows its radii exactly (then the
  // refinement's sqrt(3)/2 rho_k^2 per point covers the surface, measured 1.00 +- 0.03); scaled by
  // (area / (sqrt(3)/2 rho_0^2 N))^(1/1.44) so the refinement keeps the hierarchy's own density.
  double spacing = 0.612;
  double oversample = 3.0;      // candidates per point of the density rho_k stands for
  int rounds = 4;               // rounds of the parallel (Luby) independent-set selection
  double radius_jitter = 0.08;  // radii spread uniformly in rho_k * [1 - j, 1 + j]
};

struct RefinementResult {
  // Levels -1, -2, ... (-1 is the coarsest): sorted by level (coarse first), then radius (largest
  // first), then cell and candidate, every radius below the hierarchy's smallest, so appending
  // them to the hierarchy keeps its order guarantee.
  PointHierarchy points;
  std::vector<double> level_radius;  // rho_k of every level built (index k - 1)
  std::vector<int64_t> level_points;
  std::vector<int64_t> level_cells;  // cells the selector asked for, per level
  int64_t candidates = 0;
  bool capped = false;  // a level was left out because of max_points
  double seconds = 0;
};

// Throws InvalidInput when the hierarchy or the mesh is empty.
RefinementResult build_refinement(const RefinementInput& input,
                                  const RefinementParams& params = {});

// hierarchy followed by refinement (the arrays concatenated; colour kept when both have it).
PointHierarchy append_refinement(const PointHierarchy& hierarchy, const PointHierarchy& refinement);

}  // namespace stipple
