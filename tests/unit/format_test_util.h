#pragma once
// Test hierarchies for the format tests: random points on a generated mesh, sorted by radius
// (largest first) with levels assigned from the radius, like the engine's output.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <random>

#include "format/hierarchy.h"
#include "format/triangle_mesh.h"

namespace stipple::test {

inline PointHierarchy make_test_hierarchy(const TriangleMesh& m, size_t n, uint32_t seed,
                                          int levels = 6) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int32_t> pick_face(0, static_cast<int32_t>(m.triangles.size()) - 1);
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  // Radii spread over `levels` octaves; sorted largest first.
  std::vector<float> radii(n);
  for (auto& r : radii) r = 0.01f * std::exp2(unit(rng) * static_cast<float>(levels));
  std::sort(radii.begin(), radii.end(), std::greater<float>());
  PointHierarchy h;
  for (size_t i = 0; i < n; ++i) {
    const int32_t f = pick_face(rng);
    float u = unit(rng), v = unit(rng);
    if (u + v > 1.0f) {
      u = 1.0f - u;
      v = 1.0f - v;
    }
    const auto& t = m.triangles[f];
    const auto& a = m.positions[t[0]];
    const auto& b = m.positions[t[1]];
    const auto& c = m.positions[t[2]];
    std::array<float, 3> p{}, e1{}, e2{};
    for (int k = 0; k < 3; ++k) {
      p[k] = (1 - u - v) * a[k] + u * b[k] + v * c[k];
      e1[k] = b[k] - a[k];
      e2[k] = c[k] - a[k];
    }
    std::array<float, 3> nrm{e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2],
                             e1[0] * e2[1] - e1[1] * e2[0]};
    const float len = std::sqrt(nrm[0] * nrm[0] + nrm[1] * nrm[1] + nrm[2] * nrm[2]);
    for (auto& x : nrm) x /= len;
    const int32_t level =
        std::clamp(static_cast<int32_t>(std::floor(std::log2(radii[i] / 0.01f))), 0, levels - 1);
    h.position.push_back(p);
    h.normal.push_back(nrm);
    h.radius.push_back(radii[i]);
    h.level.push_back(level);
    h.face.push_back(f);
    h.uv.push_back({u, v});
  }
  return h;
}

inline HierarchyInfo make_test_info(const PointHierarchy& h, const TriangleMesh& m) {
  HierarchyInfo info;
  for (int32_t l : h.level) {
    if (static_cast<size_t>(l) >= info.level_counts.size()) info.level_counts.resize(l + 1, 0);
    ++info.level_counts[l];
  }
  info.bbox_min = {1e30f, 1e30f, 1e30f};
  info.bbox_max = {-1e30f, -1e30f, -1e30f};
  for (const auto& p : m.positions) {
    for (int k = 0; k < 3; ++k) {
      info.bbox_min[k] = std::min(info.bbox_min[k], p[k]);
      info.bbox_max[k] = std::max(info.bbox_max[k], p[k]);
    }
  }
  info.surface_area = 12.56;
  info.options_json = R"({"points":1000,"seed":7,"method":"graph","lossless":false})";
  info.seed = 7;
  return info;
}

}  // namespace stipple::test
