#pragma once
// Coverage of a point hierarchy, per level prefix: the largest hole (how far a spot of the surface
// can be from every point) and the density of points along open boundaries. Complements
// spacing.h (which sees only the points); this one needs the surface.
#include <array>
#include <cstdint>
#include <vector>

#include "format/triangle_mesh.h"

namespace stipple {

struct CoverageParams {
  int probes_per_point = 64;       // dense surface probes per point of a prefix ...
  int64_t max_probes = 4'000'000;  // ... at most this many (caps the finest prefixes)
  double band = 0.1;               // boundary band width, in d_hex of the prefix
  int64_t min_points = 20;         // prefixes below this get no boundary figure
  uint64_t seed = 1;               // probe positions
  int threads = 0;                 // 0 = all cores; the result is the same for any count
  // The mesh whose boundary edges make the band (null: the measured mesh). When measuring the
  // visible union (visibility.h), pass the whole input: seams where hidden faces were cut away
  // are not open boundaries.
  const TriangleMesh* boundary_mesh = nullptr;
};

struct PrefixCoverage {
  int level = 0;
  int64_t points = 0;
  // Largest distance from a surface probe to the nearest point of the prefix / d_hex (a hexagonal
  // lattice gives 1/sqrt(3) = 0.577). Probes are area-uniform random points, so this is a lower
  // bound, within about the probe spacing (sqrt(1/probes_per_point) d_hex at most).
  double hole = 0;
  // Boundary band (points within band x d_hex of a boundary edge): points there per unit area over
  // points per unit area elsewhere; 1 = as dense as the interior. -1 when the mesh has no
  // boundary, the prefix is below min_points, or the band holds no probe.
  double band_density = -1;
  int64_t band_points = 0;        // points in the band
  double band_area_fraction = 0;  // share of the surface in the band (from the probes)
};

struct CoverageReport {
  std::vector<PrefixCoverage> prefixes;  // coarsest prefix first
  int64_t boundary_edges = 0;            // edges of one triangle (or more than two)
  int64_t probes = 0;                    // probes generated (the finest prefix uses them all)
};

// positions in prefix order with their levels (non-increasing along the array), on `mesh`.
// Throws InvalidInput if the sizes differ, levels increase along the array, or the mesh has no
// area.
CoverageReport measure_coverage(const std::vector<std::array<float, 3>>& positions,
                                const std::vector<int32_t>& level, const TriangleMesh& mesh,
                                const CoverageParams& p = {});

}  // namespace stipple
