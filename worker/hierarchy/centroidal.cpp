#include "hierarchy/centroidal.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include "hierarchy/spatial_hash.h"

namespace stipple {
namespace {

constexpr int64_t kChunk = 2048;
constexpr int kDiscCorners = 16;  // the starting polygon, a regular 16-gon
constexpr int kMaxCorners = 96;   // each clip adds at most one corner; more clips are dropped
constexpr uint32_t kFixedBit = 0x80000000u;
// Reach of the first neighbour query, in units of the cell radius (the second reaches 2).
constexpr double kFirstReach = 1.5;

// A convex polygon in the tangent plane, coordinates relative to the point.
struct Polygon {
  double x[kMaxCorners], y[kMaxCorners];
  int n = 0;
  double max_r2 = 0;  // largest squared corner radius (kept by disc() and clip())

  void disc(double r) {
    n = kDiscCorners;
    for (int k = 0; k < n; ++k) {
      const double a = 2 * M_PI * (k + 0.5) / n;
      x[k] = r * std::cos(a);
      y[k] = r * std::sin(a);
    }
    max_r2 = max_radius2();
  }
  double max_radius2() const {
    double m = 0;
    for (int k = 0; k < n; ++k) m = std::max(m, x[k] * x[k] + y[k] * y[k]);
    return m;
  }
  // Keeps the part with a x + b y <= c (Sutherland-Hodgman for one half-plane). A half-plane
  // that holds every corner leaves the polygon as it is (most bisectors of a cell's outer ring).
  void clip(double a, double b, double c) {
    if (n + 1 > kMaxCorners) return;
    double s[kMaxCorners];
    bool outside = false;
    for (int k = 0; k < n; ++k) {
      s[k] = a * x[k] + b * y[k] - c;
      outside |= s[k] > 0;
    }
    if (!outside) return;
    double ox[kMaxCorners], oy[kMaxCorners];
    int m = 0;
    double r2 = 0;
    for (int k = 0; k < n; ++k) {
      const int l = k + 1 == n ? 0 : k + 1;
      const double sk = s[k], sl = s[l];
      if (sk <= 0) {
        ox[m] = x[k], oy[m] = y[k];
        r2 = std::max(r2, ox[m] * ox[m] + oy[m] * oy[m]);
        ++m;
      }
      if ((sk < 0 && sl > 0) || (sk > 0 && sl < 0)) {
        const double t = sk / (sk - sl);
        ox[m] = x[k] + t * (x[l] - x[k]);
        oy[m] = y[k] + t * (y[l] - y[k]);
        r2 = std::max(r2, ox[m] * ox[m] + oy[m] * oy[m]);
        ++m;
      }
    }
    n = m;
    max_r2 = r2;
    std::copy(ox, ox + m, x);
    std::copy(oy, oy + m, y);
  }
  // Area centroid; false if the polygon has (almost) no area.
  bool centroid(double& cx, double& cy) const {
    double a2 = 0, sx = 0, sy = 0;
    for (int k = 0; k < n; ++k) {
      const int l = k + 1 == n ? 0 : k + 1;
      const double w = x[k] * y[l] - x[l] * y[k];
      a2 += w;
      sx += (x[k] + x[l]) * w;
      sy += (y[k] + y[l]) * w;
    }
    if (!(a2 > 1e-30)) return false;
    cx = sx / (3 * a2);
    cy = sy / (3 * a2);
    return true;
  }
};

// Two unit vectors spanning the plane normal to n.
void tangent_basis(const Vec3& n, Vec3& u, Vec3& v) {
  const Vec3 h = std::fabs(n.x) < 0.6 ? Vec3{1, 0, 0} : Vec3{0, 1, 0};
  u = normalized(cross(n, h));
  v = cross(n, u);
}

struct Neighbours {
  const SpatialHash& moving;
  const SpatialHash& fixed;
  const std::vector<Vec3>& pos;
  const std::vector<Vec3>& fixed_pos;
};

// The points of the prefix within r of q (new point i excluded) and farther than sqrt(beyond2),
// sorted by (squared distance, key); fixed points carry kFixedBit in the key.
void gather(const Neighbours& nb, const Vec3& q, uint32_t i, double r, double beyond2,
            std::vector<std::pair<double, uint32_t>>& near) {
  near.clear();
  nb.moving.for_each_within(q, r, [&](uint32_t j, double d2) {
    if (j != i && d2 > 0 && d2 > beyond2) near.push_back({d2, j});
  });
  nb.fixed.for_each_within(q, r, [&](uint32_t j, double d2) {
    if (d2 > 0 && d2 > beyond2) near.push_back({d2, j | kFixedBit});
  });
  std::sort(near.begin(), near.end());
}

// Clips the cell by the bisectors of `near` in order; true if it stopped at a neighbour whose
// bisector lies beyond every corner (so no farther one can cut either).
bool clip_by(Polygon& cell, const Neighbours& nb, const Vec3& q, const Vec3& u, const Vec3& v,
             const std::vector<std::pair<double, uint32_t>>& near, double& max_r2) {
  for (const auto& [d2, key] : near) {
    if (0.25 * d2 >= max_r2) return true;  // its bisector lies beyond every corner
    const Vec3& p = (key & kFixedBit) ? nb.fixed_pos[key & ~kFixedBit] : nb.pos[key];
    const Vec3 e = p - q;
    double a = dot(e, u), b = dot(e, v);
    const double t2 = a * a + b * b;
    if (t2 < 0.25 * d2) continue;  // more than 60 degrees out of the tangent plane
    const double s = std::sqrt(d2 / t2);
    a *= s;
    b *= s;
    cell.clip(a, b, 0.5 * d2);
    max_r2 = cell.max_r2;
  }
  return false;
}

// The displacement from point i to the centroid of its cell (zero if the cell is degenerate).
Vec3 to_centroid(const SurfaceWalker& walker, const SurfaceLocation& l, uint32_t i,
                 const Neighbours& nb, const BoundaryWalls* walls, double H,
                 std::vector<std::pair<double, uint32_t>>& near) {
  const Vec3 q = nb.pos[i];
  const Vec3 n = walker.normal(l.tri);
  if (sqnorm(n) == 0) return {};
  Vec3 u, v;
  tangent_basis(n, u, v);
  Polygon cell;
  cell.disc(H);
  if (walls) {
    Vec3 foot, inward;
    if (walls->nearest(q, H, foot, inward, &n)) {
      const double fx = dot(foot - q, u), fy = dot(foot - q, v);
      const double mx = dot(inward, u), my = dot(inward, v);
      cell.clip(-mx, -my, -(mx * fx + my * fy));  // keep (x - f) . m >= 0
    }
  }
  // Neighbours in order of distance; the first query reaches kFirstReach H, which holds every
  // bisector that cuts the cell unless the cell is still wider than kFirstReach H / 2 after them
  // (next to a hole): then the ring out to 2 H follows. Its points all lie farther than the
  // first query's, so the clips run in the same order as with one query over 2 H.
  const double first = kFirstReach * H, first2 = first * first;
  gather(nb, q, i, first, 0.0, near);
  double max_r2 = cell.max_r2;
  if (clip_by(cell, nb, q, u, v, near, max_r2) || 0.25 * first2 >= max_r2) {
    // done: the next neighbour lies beyond every corner
  } else {
    gather(nb, q, i, 2 * H, first2, near);
    clip_by(cell, nb, q, u, v, near, max_r2);
  }
  double cx = 0, cy = 0;
  if (!cell.centroid(cx, cy)) return {};
  return u * cx + v * cy;
}

}  // namespace

CentroidalResult centroidal_points(const SurfaceWalker& walker, std::vector<SurfaceLocation>& loc,
                                   const std::vector<Vec3>& fixed, const CentroidalRequest& rq,
                                   const CentroidalParams& p, ThreadPool& pool) {
  CentroidalResult result;
  const size_t n = loc.size();
  if (p.iterations <= 0 || n == 0 || !(rq.d_hex > 0)) return result;
  const BoundaryWalls* walls = rq.walls && !rq.walls->empty() ? rq.walls : nullptr;
  const double H = p.cell_radius * rq.d_hex, cell = 2 * kFirstReach * H;
  SpatialHash fixed_grid, grid;
  fixed_grid.build(fixed, cell);  // the first query touches at most 8 cells
  std::vector<Vec3> pos(n);
  for (int it = 0; it < p.iterations; ++it) {
    pool.parallel_for(int64_t(n), kChunk, [&](int64_t b, int64_t e, int64_t) {
      for (int64_t i = b; i < e; ++i) pos[size_t(i)] = walker.position(loc[size_t(i)]);
    });
    grid.build(pos, cell, &pool);
    const Neighbours nb{grid, fixed_grid, pos, fixed};
    pool.parallel_for(int64_t(n), kChunk, [&](int64_t b, int64_t e, int64_t) {
      std::vector<std::pair<double, uint32_t>> near;
      for (int64_t i = b; i < e; ++i) {
        const Vec3 d = to_centroid(walker, loc[size_t(i)], uint32_t(i), nb, walls, H, near);
        if (sqnorm(d) > 0) loc[size_t(i)] = walker.move(loc[size_t(i)], d * p.step);
      }
    });
    ++result.iterations;
  }
  return result;
}

}  // namespace stipple
