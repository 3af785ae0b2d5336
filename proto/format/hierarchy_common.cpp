#include "format/hierarchy_common.h"

#include <cmath>
#include <system_error>

#include "errors/errors.h"

namespace stipple {

void check_hierarchy_arrays(const PointHierarchy& h) {
  const size_t n = h.size();
  if (h.position.size() != n || h.normal.size() != n || h.level.size() != n || h.face.size() != n ||
      h.uv.size() != n) {
    throw Internal("point hierarchy arrays have different lengths");
  }
  if ((!h.albedo.empty() && h.albedo.size() != n) || (!h.colour.empty() && h.colour.size() != n))
    throw Internal("point hierarchy colour arrays have a length other than 0 or the point count");
}

std::string find_hierarchy_problem(const PointHierarchy& h, bool check_order) {
  const size_t n = h.size();
  for (size_t i = 0; i < n; ++i) {
    const auto& q = h.position[i];
    const auto& m = h.normal[i];
    const bool finite = std::isfinite(q[0]) && std::isfinite(q[1]) && std::isfinite(q[2]) &&
                        std::isfinite(m[0]) && std::isfinite(m[1]) && std::isfinite(m[2]) &&
                        std::isfinite(h.radius[i]) && std::isfinite(h.uv[i][0]) &&
                        std::isfinite(h.uv[i][1]);
    // Built only on failure: this loop runs over millions of points.
    auto at = [i] { return "point " + std::to_string(i); };
    if (!finite) return at() + " has a non-finite value";
    if (h.radius[i] < 0) return at() + " has a negative radius";
    if (h.level[i] < 0 || h.level[i] >= kMaxHierarchyLevels) {
      return at() + " has level " + std::to_string(h.level[i]) + " outside [0, " +
             std::to_string(kMaxHierarchyLevels) + ")";
    }
    if (h.face[i] < 0) return at() + " has a negative face index";
    if (check_order && i > 0) {
      if (h.radius[i] > h.radius[i - 1]) return at() + " breaks the order: radius increases";
      if (h.level[i] > h.level[i - 1]) return at() + " breaks the order: level increases";
    }
  }
  return {};
}

std::vector<int64_t> count_levels(const PointHierarchy& h) {
  std::vector<int64_t> counts;
  for (int32_t l : h.level) {
    if (static_cast<size_t>(l) >= counts.size()) counts.resize(static_cast<size_t>(l) + 1, 0);
    ++counts[static_cast<size_t>(l)];
  }
  return counts;
}

std::vector<int64_t> trim_level_counts(std::vector<int64_t> counts) {
  while (!counts.empty() && counts.back() == 0) counts.pop_back();
  return counts;
}

}  // namespace stipple
