// The stipple renderer (worker/preview) on llvmpipe: tone, saturation, zoom, popping, occlusion,
// silhouettes, sharp edges. Ink coverage = mean darkness of the pixels of a region, 0 (paper) to 1
// (ink). Hierarchies: dart throwing on a generated mesh, nested levels (fixed seed).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <numeric>
#include <thread>
#include <unordered_map>

#include <unistd.h>
#include <fstream>

#include "cli/commands.h"
#include "errors/errors.h"
#include "format/hierarchy_ply.h"
#include "mesh_generators.h"
#include "pipeline/pipeline.h"
#include "preview/previews.h"
#include "preview/stipple_renderer.h"

namespace stipple::preview {
namespace {

using P3 = std::array<float, 3>;

uint64_t splitmix(uint64_t& s) {
  uint64_t z = (s += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}
double uniform(uint64_t& s) { return double(splitmix(s) >> 11) * 0x1.0p-53; }

// A nested hierarchy by dart throwing on the mesh: level L keeps a minimum distance d_L =
// finest_spacing * 2^L to every point of levels >= L; radius = the hexagonal spacing of the
// cumulative prefix, sqrt(A / ((sqrt 3 / 2) N_L)) (what the tone model expects).
PointHierarchy dart_hierarchy(const TriangleMesh& mesh, double finest_spacing, int levels,
                              uint64_t seed) {
  std::vector<double> cdf;
  double area = 0;
  std::vector<P3> fn(mesh.triangles.size());
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    const auto& a = mesh.positions[mesh.triangles[t][0]];
    const auto& b = mesh.positions[mesh.triangles[t][1]];
    const auto& c = mesh.positions[mesh.triangles[t][2]];
    double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
    double v[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
    double n[3] = {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
    double len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    area += len / 2;
    cdf.push_back(area);
    fn[t] = {float(n[0] / len), float(n[1] / len), float(n[2] / len)};
  }
  const size_t candidates = static_cast<size_t>(10.0 * area / (finest_spacing * finest_spacing));
  struct Cand {
    P3 p;
    int32_t face;
    float u, v;
  };
  std::vector<Cand> cand(candidates);
  for (auto& c : cand) {
    double r = uniform(seed) * area;
    size_t t =
        std::min(size_t(std::lower_bound(cdf.begin(), cdf.end(), r) - cdf.begin()), cdf.size() - 1);
    double u = uniform(seed), v = uniform(seed);
    if (u + v > 1) u = 1 - u, v = 1 - v;
    const auto& A = mesh.positions[mesh.triangles[t][0]];
    const auto& B = mesh.positions[mesh.triangles[t][1]];
    const auto& C = mesh.positions[mesh.triangles[t][2]];
    for (int k = 0; k < 3; ++k) c.p[k] = float((1 - u - v) * A[k] + u * B[k] + v * C[k]);
    c.face = int32_t(t);
    c.u = float(u);
    c.v = float(v);
  }
  PointHierarchy h;
  std::vector<char> taken(candidates, 0);
  for (int level = levels - 1; level >= 0; --level) {
    const double d = finest_spacing * std::ldexp(1.0, level);
    std::unordered_map<uint64_t, std::vector<P3>> grid;
    auto key = [&](int x, int y, int z) {
      return (uint64_t(uint32_t(x + 100000)) << 42) ^ (uint64_t(uint32_t(y + 100000)) << 21) ^
             uint64_t(uint32_t(z + 100000));
    };
    auto cell = [&](const P3& p, int k) { return int(std::floor(p[k] / d)); };
    for (const auto& p : h.position) grid[key(cell(p, 0), cell(p, 1), cell(p, 2))].push_back(p);
    const size_t before = h.position.size();
    // Candidates are in random order, so a prefix is uniform: coarse levels need only a few.
    const size_t scan = std::min(candidates, static_cast<size_t>(10.0 * area / (d * d)));
    for (size_t i = 0; i < scan; ++i) {
      if (taken[i]) continue;
      const P3& p = cand[i].p;
      int cx = cell(p, 0), cy = cell(p, 1), cz = cell(p, 2);
      bool ok = true;
      for (int dx = -1; dx <= 1 && ok; ++dx)
        for (int dy = -1; dy <= 1 && ok; ++dy)
          for (int dz = -1; dz <= 1 && ok; ++dz) {
            auto it = grid.find(key(cx + dx, cy + dy, cz + dz));
            if (it == grid.end()) continue;
            for (const P3& q : it->second) {
              double e0 = p[0] - q[0], e1 = p[1] - q[1], e2 = p[2] - q[2];
              if (e0 * e0 + e1 * e1 + e2 * e2 < d * d) {
                ok = false;
                break;
              }
            }
          }
      if (!ok) continue;
      taken[i] = 1;
      grid[key(cx, cy, cz)].push_back(p);
      h.position.push_back(p);
      h.normal.push_back(fn[size_t(cand[i].face)]);
      h.level.push_back(level);
      h.face.push_back(cand[i].face);
      h.uv.push_back({cand[i].u, cand[i].v});
    }
    const double spacing = std::sqrt(area / (0.8660254 * double(h.position.size())));
    h.radius.resize(h.position.size(), 0.0f);
    for (size_t i = before; i < h.position.size(); ++i) h.radius[i] = float(spacing);
  }
  return h;
}

// Shared fixtures: built once (dart throwing and GL setup are the slow parts).
struct SphereScene {
  TriangleMesh mesh = test::make_icosphere(4);
  PointHierarchy points = dart_hierarchy(mesh, 0.012, 6, 7);
  StippleRenderer renderer{points, &mesh};
};
SphereScene& sphere_scene() {
  static SphereScene s;
  return s;
}

double ink(const Image& im, int x, int y) {
  const uint8_t* p = &im.rgba[(size_t(y) * im.width + x) * 4];
  return 1.0 - (p[0] + p[1] + p[2]) / (3.0 * 255.0);
}

// Ray through a pixel centre, hit with the unit sphere at the origin: the normal, or none.
bool sphere_normal(const Camera& cam, double px, double py, std::array<double, 3>& n,
                   std::array<double, 3> centre = {0, 0, 0}) {
  const auto& P = cam.projection;
  const auto& V = cam.view;
  double ex = (2 * px / cam.width - 1) / P[0], ey = (1 - 2 * py / cam.height) / P[5], ez = -1;
  // World direction: transpose of the view rotation.
  double d[3] = {V[0] * ex + V[1] * ey + V[2] * ez, V[4] * ex + V[5] * ey + V[6] * ez,
                 V[8] * ex + V[9] * ey + V[10] * ez};
  double dl = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
  for (double& c : d) c /= dl;
  const double o[3] = {cam.eye[0] - centre[0], cam.eye[1] - centre[1], cam.eye[2] - centre[2]};
  double b = o[0] * d[0] + o[1] * d[1] + o[2] * d[2];
  double c = o[0] * o[0] + o[1] * o[1] + o[2] * o[2] - 1;
  double disc = b * b - c;
  if (disc < 0) return false;
  double t = -b - std::sqrt(disc);
  for (int k = 0; k < 3; ++k) n[k] = o[k] + t * d[k];
  return true;
}

// Mean ink over the pixels whose sphere normal satisfies `keep`, and how many there are.
struct Coverage {
  double ink = 0;
  int64_t pixels = 0;
};
Coverage sphere_coverage(const Image& im, const Camera& cam,
                         const std::function<bool(const std::array<double, 3>&, int, int)>& keep) {
  Coverage c;
  for (int y = 0; y < im.height; ++y)
    for (int x = 0; x < im.width; ++x) {
      std::array<double, 3> n;
      if (!sphere_normal(cam, x + 0.5, y + 0.5, n) || !keep(n, x, y)) continue;
      c.ink += ink(im, x, y);
      ++c.pixels;
    }
  if (c.pixels) c.ink /= double(c.pixels);
  return c;
}

std::array<double, 3> view_dir(const Camera& cam, const std::array<double, 3>& p) {
  std::array<double, 3> v{cam.eye[0] - p[0], cam.eye[1] - p[1], cam.eye[2] - p[2]};
  double l = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
  for (double& c : v) c /= l;
  return v;
}
double dot(const std::array<double, 3>& a, const std::array<double, 3>& b) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

void maybe_dump(const Image& im, const std::string& name) {
  if (const char* dir = std::getenv("STIPPLE_PREVIEW_DUMP"))
    write_png(im, std::filesystem::path(dir) / (name + ".png"));
}

ViewParams small_view(double distance = 3.0) {
  ViewParams v;
  v.width = v.height = 256;
  v.distance = distance;
  return v;
}

// No popping: 31 renders zooming from `start` to start/2 in geometric steps; no frame-to-frame
// change of the total ink exceeds 4x the median change.
void expect_smooth_zoom(StippleRenderer& renderer, const StippleParams& p, double start) {
  std::vector<double> total;
  for (int i = 0; i <= 30; ++i) {
    const auto r = renderer.render(small_view(start * std::pow(0.5, i / 30.0)), p);
    double sum = 0;
    for (int y = 0; y < r.image.height; ++y)
      for (int x = 0; x < r.image.width; ++x) sum += ink(r.image, x, y);
    total.push_back(sum);
  }
  std::vector<double> steps;
  for (size_t i = 1; i < total.size(); ++i) steps.push_back(std::abs(total[i] - total[i - 1]));
  std::vector<double> sorted = steps;
  std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
  const double median = sorted[sorted.size() / 2];
  std::printf("zoom steps: median %.1f max %.1f (ink pixels)\n", median,
              *std::max_element(steps.begin(), steps.end()));
  ASSERT_GT(median, 0);
  for (size_t i = 0; i < steps.size(); ++i)
    EXPECT_LE(steps[i], 4.0 * median) << "step " << i << " of total ink " << total[i] << " -> "
                                      << total[i + 1] << " (median step " << median << ")";
}

// Light from view-space +x; everything with N.L < 0 is in shadow.
StippleParams side_light() {
  StippleParams p;
  p.lights = {Light{{1, 0, 0}, 1.0f}};
  return p;
}

TEST(StippleRenderer, ShadowedHalfHasSeveralTimesTheInkOfTheLitHalf) {
  auto& s = sphere_scene();
  StippleParams p = side_light();
  p.gamma = 2.0f;
  p.saturation = 0.6f;
  const ViewParams view = small_view();
  const auto r = s.renderer.render(view, p);
  maybe_dump(r.image, "tone_side_light");
  const Camera cam = s.renderer.camera(view);
  // Screen x of the world: the camera looks along -z from +z, so view +x is world +x.
  // The lit half where N.L > 0.5 (tone below 0.25) against the whole shadowed half.
  auto lit = sphere_coverage(r.image, cam, [&](auto& n, int, int) {
    return n[0] > 0.5 && dot(n, view_dir(cam, n)) > 0.3;
  });
  auto dark = sphere_coverage(r.image, cam, [&](auto& n, int, int) {
    return n[0] < -0.05 && dot(n, view_dir(cam, n)) > 0.3;
  });
  ASSERT_GT(lit.pixels, 1000);
  ASSERT_GT(dark.pixels, 1000);
  std::printf("shadowed half ink %.3f, lit half (N.L > 0.5) ink %.3f\n", dark.ink, lit.ink);
  EXPECT_GT(dark.ink, 3.0 * lit.ink) << "lit " << lit.ink << " dark " << dark.ink;
  EXPECT_NEAR(dark.ink, 0.6, 0.12);
}

TEST(StippleRenderer, RingsOfEqualLambertDarkenTowardsTheShadow) {
  auto& s = sphere_scene();
  StippleParams p;
  p.lights = {Light{{1, 1, 1}, 1.0f}};
  p.saturation = 1.0f;
  const ViewParams view = small_view();
  const auto r = s.renderer.render(view, p);
  maybe_dump(r.image, "tone_rings");
  const Camera cam = s.renderer.camera(view);
  // The light in world space: view space = world space for azimuth 0, elevation 0.
  const std::array<double, 3> l{1 / std::sqrt(3.0), 1 / std::sqrt(3.0), 1 / std::sqrt(3.0)};
  std::vector<double> rings;
  for (double hi = 1.0; hi > 0.15; hi -= 0.2) {
    auto c = sphere_coverage(r.image, cam, [&](auto& n, int, int) {
      double nl = dot(n, l);
      return nl <= hi && nl > hi - 0.2 && dot(n, view_dir(cam, n)) > 0.35;
    });
    ASSERT_GT(c.pixels, 300) << "ring below " << hi;
    rings.push_back(c.ink);
  }
  std::printf("rings N.L 1 -> 0.2:");
  for (double r : rings) std::printf(" %.3f", r);
  std::printf("\n");
  for (size_t i = 1; i < rings.size(); ++i)
    EXPECT_GT(rings[i], rings[i - 1] + 0.03)
        << "ring " << i << ": " << rings[i - 1] << " -> " << rings[i];
}

TEST(StippleRenderer, NoRegionExceedsTheSaturationCap) {
  auto& s = sphere_scene();
  for (float cap : {0.25f, 0.45f}) {
    StippleParams p;
    p.lights = {Light{{0, 0, -1}, 1.0f}};  // from behind: every visible point wants full dark
    p.saturation = cap;
    for (double distance : {2.2, 3.0, 4.5}) {
      const ViewParams view = small_view(distance);
      const auto r = s.renderer.render(view, p);
      maybe_dump(r.image, "cap_" + std::to_string(cap) + "_" + std::to_string(distance));
      const Camera cam = s.renderer.camera(view);
      // 24-pixel tiles facing the camera.
      const int tile = 24;
      double worst = 0, mean = 0;
      int tiles = 0;
      for (int ty = 0; ty + tile <= view.height; ty += tile)
        for (int tx = 0; tx + tile <= view.width; tx += tile) {
          auto c = sphere_coverage(r.image, cam, [&](auto& n, int x, int y) {
            return x >= tx && x < tx + tile && y >= ty && y < ty + tile &&
                   dot(n, view_dir(cam, n)) > 0.4;
          });
          if (c.pixels < tile * tile) continue;
          worst = std::max(worst, c.ink);
          mean += c.ink;
          ++tiles;
        }
      ASSERT_GT(tiles, 3);
      mean /= tiles;
      std::printf("cap %.2f distance %.1f: worst tile %.3f mean %.3f\n", cap, distance, worst,
                  mean);
      EXPECT_LE(worst, cap + 0.06) << "cap " << cap << " distance " << distance;
      EXPECT_GT(mean, cap - 0.1) << "cap " << cap << " distance " << distance;
    }
  }
}

TEST(StippleRenderer, ToneHoldsWhenTheCameraHalvesItsDistance) {
  auto& s = sphere_scene();
  StippleParams p;
  p.lights = {Light{{0, 0, -1}, 1.0f}};
  p.saturation = 0.35f;
  p.max_size_px = 6.0f;  // so the test hierarchy is fine enough for the near view
  // Eye-to-surface distance 2 and 1 (centre distances 3 and 2).
  const ViewParams far_view = small_view(3.0), near_view = small_view(2.0);
  const auto far_r = s.renderer.render(far_view, p);
  const auto near_r = s.renderer.render(near_view, p);
  maybe_dump(far_r.image, "zoom_far");
  maybe_dump(near_r.image, "zoom_near");
  auto region = [](const Camera& cam) {
    return [&cam](auto& n, int, int) {
      return n[2] > std::cos(20.0 * M_PI / 180.0) && dot(n, view_dir(cam, n)) > 0;
    };
  };
  const Camera fc = s.renderer.camera(far_view), nc = s.renderer.camera(near_view);
  auto a = sphere_coverage(far_r.image, fc, region(fc));
  auto b = sphere_coverage(near_r.image, nc, region(nc));
  ASSERT_GT(a.pixels, 300);
  EXPECT_GT(b.pixels, 3 * a.pixels);
  std::printf("zoom: ink far %.3f near %.3f, stipples %lld -> %lld\n", a.ink, b.ink,
              (long long)far_r.points_submitted, (long long)near_r.points_submitted);
  EXPECT_LT(std::abs(a.ink - b.ink) / a.ink, 0.15) << "far " << a.ink << " near " << b.ink;
  EXPECT_GT(near_r.points_submitted, far_r.points_submitted);
}

TEST(StippleRenderer, ZoomingChangesTheInkSmoothly) {
  auto& s = sphere_scene();
  StippleParams p = side_light();
  p.saturation = 0.5f;
  expect_smooth_zoom(s.renderer, p, 4.0);  // 4 -> 2 in 30 geometric steps
}

TEST(StippleRenderer, CpuCullingSubmitsFewerPointsAndNeverChangesThePicture) {
  auto& s = sphere_scene();
  for (double distance : {1.3, 3.0, 12.0}) {
    for (bool silhouettes : {false, true}) {
      StippleParams culled = side_light();
      culled.silhouettes = silhouettes;
      StippleParams all = culled;
      all.cpu_culling = false;
      const auto a = s.renderer.render(small_view(distance), culled);
      const auto b = s.renderer.render(small_view(distance), all);
      EXPECT_EQ(b.points_submitted, int64_t(s.points.size()));
      EXPECT_LT(double(a.points_submitted), 0.7 * double(b.points_submitted))
          << "distance " << distance;
      int64_t differ = 0;
      for (size_t i = 0; i < a.image.rgba.size(); ++i) differ += a.image.rgba[i] != b.image.rgba[i];
      EXPECT_EQ(differ, 0) << "distance " << distance << " silhouettes " << silhouettes;
    }
  }
  // Close up, chunks outside the frustum are skipped.
  const auto close = s.renderer.render(small_view(1.3), side_light());
  EXPECT_LT(close.chunks_drawn, close.chunks_total / 2);
}

TEST(StippleRenderer, NoInkOutsideTheSphereAndBackPointsAreCulled) {
  auto& s = sphere_scene();
  StippleParams p = side_light();
  p.saturation = 0.6f;
  const ViewParams view = small_view();
  const auto r = s.renderer.render(view, p);
  const Camera cam = s.renderer.camera(view);
  // Pixels farther than 2 pixels from the sphere's disc carry no ink.
  double outside = 0;
  int64_t outside_px = 0;
  for (int y = 0; y < r.image.height; ++y)
    for (int x = 0; x < r.image.width; ++x) {
      bool near_disc = false;
      std::array<double, 3> n;
      for (int dy = -2; dy <= 2 && !near_disc; ++dy)
        for (int dx = -2; dx <= 2 && !near_disc; ++dx)
          near_disc = sphere_normal(cam, x + 0.5 + dx, y + 0.5 + dy, n);
      if (near_disc) continue;
      outside += ink(r.image, x, y);
      ++outside_px;
    }
  ASSERT_GT(outside_px, 10000);
  EXPECT_LT(outside, 1.0) << "ink outside the disc";
  // The normal-cone test keeps most back-facing chunks off the GPU.
  StippleParams transparent = p;
  transparent.depth_pass = false;
  const auto t = s.renderer.render(view, transparent);
  maybe_dump(t.image, "transparent");
  EXPECT_LT(r.points_submitted, t.points_submitted);
  EXPECT_LT(double(r.chunks_drawn), 0.6 * double(t.chunks_drawn))
      << r.chunks_drawn << " of " << r.chunks_total << " chunks vs " << t.chunks_drawn << ", "
      << s.points.size() << " points";
  // Without the cull the back half shows through: more ink on the disc.
  auto front = sphere_coverage(r.image, cam, [](auto&, int, int) { return true; });
  auto through = sphere_coverage(t.image, cam, [](auto&, int, int) { return true; });
  EXPECT_GT(through.ink, front.ink + 0.05);
}

TEST(StippleRenderer, HidesThePointsBehindAnOccluder) {
  // A far sphere with stipples, half hidden behind a near sphere that has only its mesh: where the
  // near disc covers the far one there is no ink, where the far one shows there is.
  TriangleMesh a = test::make_icosphere(3), b = a;
  const std::array<double, 3> far_centre{1.2, 0, -3};
  for (auto& p : b.positions)
    for (int k = 0; k < 3; ++k) p[k] += float(far_centre[k]);
  TriangleMesh both = a;
  const uint32_t base = uint32_t(both.positions.size());
  both.positions.insert(both.positions.end(), b.positions.begin(), b.positions.end());
  for (auto t : b.triangles) both.triangles.push_back({t[0] + base, t[1] + base, t[2] + base});
  PointHierarchy hb = dart_hierarchy(b, 0.03, 4, 3);
  StippleRenderer renderer(hb, &both);
  StippleParams p;
  p.lights = {Light{{0, 0, -1}, 1.0f}};
  p.saturation = 0.5f;
  ViewParams v = small_view(2.0);
  auto r = renderer.render(v, p);
  maybe_dump(r.image, "occluded");
  const Camera cam = renderer.camera(v);
  double hidden = 0, shown = 0;
  int64_t hidden_px = 0, shown_px = 0;
  for (int y = 0; y < v.height; ++y)
    for (int x = 0; x < v.width; ++x) {
      std::array<double, 3> n;
      bool in_far = true, near_all = true, near_any = false;
      for (int d = -2; d <= 2; d += 4) {  // 2 pixels away from both discs' edges
        for (auto [dx, dy] : {std::pair{d, 0}, std::pair{0, d}}) {
          in_far = in_far && sphere_normal(cam, x + 0.5 + dx, y + 0.5 + dy, n, far_centre);
          bool in_near = sphere_normal(cam, x + 0.5 + dx, y + 0.5 + dy, n);
          near_all = near_all && in_near;
          near_any = near_any || in_near;
        }
      }
      if (!in_far) continue;
      if (near_all) hidden += ink(r.image, x, y), ++hidden_px;
      if (!near_any) shown += ink(r.image, x, y), ++shown_px;
    }
  ASSERT_GT(hidden_px, 500);
  ASSERT_GT(shown_px, 500);
  EXPECT_GT(shown / shown_px, 0.2);
  EXPECT_LT(hidden / hidden_px, 0.002);
}

TEST(StippleRenderer, SilhouetteEnhancementDarkensOnlyNearTheSilhouette) {
  auto& s = sphere_scene();
  StippleParams off = side_light();
  off.gamma = 3.0f;  // light tones everywhere, so the enhancement has room
  StippleParams on = off;
  on.silhouettes = true;
  const ViewParams view = small_view();
  const auto a = s.renderer.render(view, off);
  const auto b = s.renderer.render(view, on);
  maybe_dump(b.image, "silhouettes");
  const Camera cam = s.renderer.camera(view);
  auto rim = [&](auto& n, int, int) {
    double c = dot(n, view_dir(cam, n));
    return c > 0.02 && c < 0.12 && n[0] > 0.3;  // lit side, so the tone alone is light
  };
  auto inner = [&](auto& n, int, int) { return dot(n, view_dir(cam, n)) > 0.6; };
  auto rim_off = sphere_coverage(a.image, cam, rim), rim_on = sphere_coverage(b.image, cam, rim);
  auto in_off = sphere_coverage(a.image, cam, inner), in_on = sphere_coverage(b.image, cam, inner);
  ASSERT_GT(rim_on.pixels, 100);
  std::printf("rim ink %.3f -> %.3f, inner %.3f -> %.3f\n", rim_off.ink, rim_on.ink, in_off.ink,
              in_on.ink);
  EXPECT_GT(rim_on.ink, rim_off.ink + 0.15) << rim_off.ink << " -> " << rim_on.ink;
  EXPECT_NEAR(in_on.ink, in_off.ink, 0.01);
}

TEST(StippleRenderer, SharpEdgesDarkenTheCubeEdgesOnly) {
  TriangleMesh cube = test::make_cube(4);
  EXPECT_EQ(sharp_edges(cube, 40.0).size(), 12u * 4u);  // 12 edges of 4 segments
  PointHierarchy h = dart_hierarchy(cube, 0.03, 5, 11);
  StippleRenderer renderer(h, &cube);
  StippleParams off;
  off.lights = {Light{{0, 0, 1}, 1.0f}};  // head light and a light curve: light faces
  off.gamma = 3.0f;
  StippleParams on = off;
  on.sharp_edges = true;
  ViewParams v = small_view(4.0);
  v.azimuth_deg = 30;
  v.elevation_deg = 25;
  auto a = renderer.render(v, off), b = renderer.render(v, on);
  maybe_dump(b.image, "cube_edges");
  const Camera cam = renderer.camera(v);
  // Pixels within 1.5 px of the projection of the visible vertical front edge x = z = 1 (y in
  // [-0.8, 0.8]) versus the pixels of the face centre.
  double edge_a = 0, edge_b = 0, face_a = 0, face_b = 0;
  int edge_px = 0, face_px = 0;
  auto top = cam.project({1, 0.8f, 1}), bottom = cam.project({1, -0.8f, 1});
  auto centre = cam.project({0, 0, 1});
  for (int y = 0; y < v.height; ++y)
    for (int x = 0; x < v.width; ++x) {
      double px = x + 0.5, py = y + 0.5;
      double ex = bottom[0] - top[0], ey = bottom[1] - top[1];
      double t =
          std::clamp(((px - top[0]) * ex + (py - top[1]) * ey) / (ex * ex + ey * ey), 0.0, 1.0);
      double dx = px - (top[0] + t * ex), dy = py - (top[1] + t * ey);
      if (t > 0 && t < 1 && dx * dx + dy * dy < 1.5 * 1.5) {
        edge_a += ink(a.image, x, y), edge_b += ink(b.image, x, y), ++edge_px;
      }
      if (std::abs(px - centre[0]) < 12 && std::abs(py - centre[1]) < 12) {
        face_a += ink(a.image, x, y), face_b += ink(b.image, x, y), ++face_px;
      }
    }
  ASSERT_GT(edge_px, 50);
  std::printf("cube edge ink %.3f -> %.3f\n", edge_a / edge_px, edge_b / edge_px);
  EXPECT_GT(edge_b / edge_px, edge_a / edge_px + 0.2);
  EXPECT_NEAR(face_b / face_px, face_a / face_px, 1e-9);
}

TEST(StippleRenderer, DrawsInwardOrientedSurfacesLikeOutwardOnes) {
  auto& s = sphere_scene();
  TriangleMesh inward = s.mesh;
  for (auto& t : inward.triangles) std::swap(t[1], t[2]);
  PointHierarchy flipped = s.points;
  for (auto& n : flipped.normal)
    for (float& c : n) c = -c;
  StippleRenderer renderer(flipped, &inward);
  const auto a = s.renderer.render(small_view(), side_light());
  const auto b = renderer.render(small_view(), side_light());
  EXPECT_EQ(a.points_submitted, b.points_submitted);
  const Camera cam = s.renderer.camera(small_view());
  auto all = [](auto&, int, int) { return true; };
  EXPECT_NEAR(sphere_coverage(a.image, cam, all).ink, sphere_coverage(b.image, cam, all).ink, 0.01);
}

TEST(SharedShaders, CompileWithTheDesktopAndTheWebGl2Preambles) {
  EXPECT_NO_THROW(compile_shared_shaders("#version 330 core\n"));
  EXPECT_NO_THROW(compile_shared_shaders("#version 300 es\nprecision highp float;\n"));
  EXPECT_NO_THROW(
      compile_shared_shaders("#version 300 es\nprecision highp float;\nprecision highp int;\n"));
  EXPECT_THROW(compile_shared_shaders("#version 300 es\nprecision highp float;\n#error broken\n"),
               Internal);
}

TEST(StippleRenderer, TwoRenderersOnTwoThreadsDrawTheSameAsOne) {
  const TriangleMesh mesh = test::make_icosphere(3);
  const PointHierarchy points = dart_hierarchy(mesh, 0.03, 4, 9);
  Image serial;
  {
    StippleRenderer r(points, &mesh);
    serial = r.render(small_view(), side_light()).image;
  }
  std::vector<Image> images(2);
  std::vector<std::thread> threads;
  for (int t = 0; t < 2; ++t)
    threads.emplace_back([&, t] {
      StippleRenderer r(points, &mesh);
      images[size_t(t)] = r.render(small_view(), side_light()).image;
    });
  for (auto& t : threads) t.join();
  EXPECT_EQ(images[0].rgba, serial.rgba);
  EXPECT_EQ(images[1].rgba, serial.rgba);
}

TEST(StippleRenderer, RejectsBadParameters) {
  const TriangleMesh mesh = test::make_icosahedron();
  const PointHierarchy points = dart_hierarchy(mesh, 0.2, 2, 1);
  StippleRenderer renderer(points, &mesh);
  StippleParams p;
  p.saturation = 1.5f;
  EXPECT_THROW(renderer.render(small_view(), p), InvalidInput);
  p = {};
  p.max_size_px = 0;
  EXPECT_THROW(renderer.render(small_view(), p), InvalidInput);
  p = {};
  p.lights.assign(5, Light{});
  EXPECT_THROW(renderer.render(small_view(), p), InvalidInput);
  ViewParams v = small_view();
  v.elevation_deg = 90;
  EXPECT_THROW(renderer.render(v, {}), InvalidInput);
  PointHierarchy unsorted;
  unsorted.position = {{0, 0, 0}, {1, 0, 0}};
  unsorted.normal = {{0, 0, 1}, {0, 0, 1}};
  unsorted.radius = {0.1f, 0.2f};
  EXPECT_THROW(StippleRenderer(unsorted, nullptr), InvalidInput);
  EXPECT_THROW(StippleRenderer(PointHierarchy{}, nullptr), InvalidInput);
}

TEST(StippleRenderer, SameInputGivesTheSameImage) {
  auto& s = sphere_scene();
  const auto a = s.renderer.render(small_view(), side_light());
  const auto b = s.renderer.render(small_view(), side_light());
  EXPECT_EQ(a.image.rgba, b.image.rgba);
}

// The real engine: `run_pipeline` on a generated icosphere, read back from its build directory.
struct EngineScene {
  std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("stipple_preview_test_" + std::to_string(getpid()));
  BuildDirContent content;
  std::unique_ptr<StippleRenderer> renderer;
  EngineScene() {
    std::filesystem::create_directories(dir);
    test::write_obj(test::make_icosphere(4), dir / "sphere.obj");
    JobOptions o;
    o.points = 60000;
    o.seed = 5;
    run_pipeline({dir / "sphere.obj", dir / "build"}, o);
    content = load_build_dir(dir / "build");
    renderer = std::make_unique<StippleRenderer>(content.points, &*content.mesh);
  }
  ~EngineScene() {
    std::error_code ec;
    std::filesystem::remove_all(dir, ec);
  }
};
EngineScene& engine_scene() {
  static EngineScene s;
  return s;
}

TEST(EngineHierarchy, ToneHoldsUnderZoomAndStaysUnderTheCap) {
  auto& s = engine_scene();
  ASSERT_TRUE(s.content.mesh.has_value());
  StippleParams p;
  p.lights = {Light{{0, 0, -1}, 1.0f}};  // uniform desired tone = the cap
  p.saturation = 0.35f;
  p.max_size_px = 8.0f;
  const ViewParams far_view = small_view(3.0), near_view = small_view(2.0);
  const auto far_r = s.renderer->render(far_view, p);
  const auto near_r = s.renderer->render(near_view, p);
  maybe_dump(far_r.image, "engine_far");
  maybe_dump(near_r.image, "engine_near");
  const Camera fc = s.renderer->camera(far_view), nc = s.renderer->camera(near_view);
  auto region = [](const Camera& cam) {
    return [&cam](auto& n, int, int) {
      return n[2] > std::cos(20.0 * M_PI / 180.0) && dot(n, view_dir(cam, n)) > 0;
    };
  };
  auto a = sphere_coverage(far_r.image, fc, region(fc));
  auto b = sphere_coverage(near_r.image, nc, region(nc));
  std::printf("zoom: ink far %.3f near %.3f, stipples %lld -> %lld\n", a.ink, b.ink,
              (long long)far_r.points_submitted, (long long)near_r.points_submitted);
  EXPECT_LT(std::abs(a.ink - b.ink) / a.ink, 0.15) << "far " << a.ink << " near " << b.ink;
  EXPECT_LE(std::max(a.ink, b.ink), p.saturation + 0.06);
  EXPECT_GT(std::min(a.ink, b.ink), p.saturation - 0.12);
  EXPECT_GT(near_r.points_submitted, far_r.points_submitted);
}

TEST(EngineHierarchy, ZoomingChangesTheInkSmoothly) {
  auto& s = engine_scene();
  StippleParams p = side_light();
  p.max_size_px = 4.0f;
  expect_smooth_zoom(*s.renderer, p, 5.0);
}

bool png_size(const std::filesystem::path& path, uint32_t& w, uint32_t& h) {
  std::ifstream f(path, std::ios::binary);
  unsigned char b[24];
  if (!f.read(reinterpret_cast<char*>(b), 24)) return false;
  if (b[0] != 0x89 || b[1] != 'P' || b[2] != 'N' || b[3] != 'G') return false;
  w = (uint32_t(b[16]) << 24) | (uint32_t(b[17]) << 16) | (uint32_t(b[18]) << 8) | b[19];
  h = (uint32_t(b[20]) << 24) | (uint32_t(b[21]) << 16) | (uint32_t(b[22]) << 8) | b[23];
  return true;
}

TEST(Previews, WritesPreviewAndThumbnailIntoTheBuildDirectory) {
  auto& s = engine_scene();
  PreviewParams p;
  p.view_size = 128;
  p.thumbnail_size = 64;
  const auto r = render_previews(s.dir / "build", p);
  uint32_t w = 0, h = 0;
  ASSERT_TRUE(png_size(r.preview, w, h));
  EXPECT_EQ(w, 3u * 128u);
  EXPECT_EQ(h, 128u);
  ASSERT_TRUE(png_size(r.thumbnail, w, h));
  EXPECT_EQ(w, 64u);
  EXPECT_EQ(h, 64u);
  EXPECT_EQ(r.preview, s.dir / "build" / "preview.png");
  EXPECT_GT(r.points_submitted, 0);
}

TEST(Previews, ReadsAPlyOnlyBuildDirectory) {
  const auto dir =
      std::filesystem::temp_directory_path() / ("stipple_preview_ply_" + std::to_string(getpid()));
  std::filesystem::create_directories(dir);
  const PointHierarchy points = dart_hierarchy(test::make_icosphere(2), 0.05, 4, 2);
  write_hierarchy_ply(points, dir / "hierarchy.ply");
  const auto c = load_build_dir(dir);
  EXPECT_EQ(c.points.size(), points.size());
  EXPECT_EQ(c.points.radius, points.radius);
  EXPECT_FALSE(c.mesh.has_value());
  StippleRenderer renderer(c.points, nullptr);
  const auto r = renderer.render(small_view(), side_light());
  EXPECT_GT(r.points_submitted, 0);
  std::error_code ec;
  std::filesystem::remove_all(dir, ec);
}

TEST(Previews, RejectsAFolderWithoutHierarchyAndACorruptFile) {
  const auto root =
      std::filesystem::temp_directory_path() / ("stipple_preview_bad_" + std::to_string(getpid()));
  const auto empty = root / "empty";
  std::filesystem::create_directories(empty);
  try {
    load_build_dir(empty);
    FAIL() << "expected InvalidInput";
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find(empty.string()), std::string::npos) << e.what();
  }
  const auto bad = root / "bad";
  std::filesystem::create_directories(bad);
  std::ofstream(bad / "hierarchy.drc", std::ios::binary) << "DRACO but not really";
  EXPECT_THROW(load_build_dir(bad), InvalidInput);
  EXPECT_THROW(load_build_dir(root / "missing"), InvalidInput);
  EXPECT_THROW(render_previews(empty), InvalidInput);
  std::error_code ec;
  std::filesystem::remove_all(root, ec);
}

TEST(RenderCommand, WritesTheRequestedViewAndRejectsBadOptions) {
  auto& s = engine_scene();
  const auto build = (s.dir / "build").string();
  const auto out = s.dir / "view.png";
  EXPECT_EQ(cli::run_render({build,
                             "-o",
                             out.string(),
                             "--width",
                             "96",
                             "--height",
                             "64",
                             "--azimuth",
                             "30",
                             "--elevation",
                             "-20",
                             "--distance",
                             "2.5",
                             "--light",
                             "1,0,0;0,1,0,0.5",
                             "--max-size",
                             "2",
                             "--saturation",
                             "0.5",
                             "--silhouettes",
                             "--edges",
                             "--paper-color",
                             "f4efe0"}),
            0);
  uint32_t w = 0, h = 0;
  ASSERT_TRUE(png_size(out, w, h));
  EXPECT_EQ(w, 96u);
  EXPECT_EQ(h, 64u);
  EXPECT_THROW(cli::run_render({build}), InvalidInput);  // no -o
  EXPECT_THROW(cli::run_render({build, "-o", out.string(), "--light", "1,2"}), InvalidInput);
  EXPECT_THROW(cli::run_render({build, "-o", out.string(), "--saturation", "2"}), InvalidInput);
  EXPECT_THROW(cli::run_render({build, "-o", out.string(), "--paper-color", "red"}), InvalidInput);
  EXPECT_THROW(cli::run_render({build, "-o", (s.dir / "no" / "x.png").string()}), InvalidInput);
  EXPECT_THROW(cli::run_render({(s.dir / "missing").string(), "-o", out.string()}), InvalidInput);
  EXPECT_EQ(cli::run_render({build, "--previews"}), 0);
  EXPECT_TRUE(std::filesystem::exists(s.dir / "build" / "thumbnail.png"));
}

}  // namespace
}  // namespace stipple::preview
