#pragma once
// Constants of the hierarchy file format shared by the PLY and Draco codecs
// (proto/hierarchy-format.md).
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "format/hierarchy.h"

namespace stipple {

// Written into every hierarchy file; readers refuse other names and newer versions.
inline constexpr std::string_view kHierarchyFormatName = "stipple-hierarchy";
// Bumped only for incompatible changes; new metadata keys or attributes keep the version.
inline constexpr int kHierarchyFormatVersion = 1;
// Readers refuse levels outside [0, kMaxHierarchyLevels): bounds the per-level tables built from
// untrusted files. The engine makes a few dozen levels at most.
inline constexpr int32_t kMaxHierarchyLevels = 1024;

// Internal unless every array of `h` has h.size() entries (the optional ones: 0 or h.size()).
void check_hierarchy_arrays(const PointHierarchy& h);

// The first violation of the hierarchy's value rules, as a one-line problem, or "" when none:
// every value finite, radius >= 0, level in [0, kMaxHierarchyLevels), face >= 0, and, when
// `check_order`, the order guarantee of hierarchy.h (radius and level non-increasing).
std::string find_hierarchy_problem(const PointHierarchy& h, bool check_order);

// level_counts[l] = number of points of level l, up to the largest level present.
// Precondition: levels in [0, kMaxHierarchyLevels).
std::vector<int64_t> count_levels(const PointHierarchy& h);

// `counts` without trailing zero levels (the canonical form written to files).
std::vector<int64_t> trim_level_counts(std::vector<int64_t> counts);

}  // namespace stipple
