#pragma once
// Helpers of the scene tests that build and draw scenes (scene_build_test, scene_render_test).
// Header-only: those tests link the scene libraries already.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <string>

#include "scene/scene_eval.h"

namespace stipple::test {

// An empty folder `<prefix>_<pid>_<name>` under gtest's temporary directory.
inline std::filesystem::path fresh_temp_dir(const std::string& prefix, const std::string& name) {
  const std::filesystem::path dir = std::filesystem::path(testing::TempDir()) /
                                    (prefix + "_" + std::to_string(getpid()) + "_" + name);
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

// The diagonal of the box of every posed vertex.
inline double bbox_diagonal(const ScenePose& pose) {
  std::array<double, 3> lo{1e300, 1e300, 1e300}, hi{-1e300, -1e300, -1e300};
  for (const auto& p : pose.positions)
    for (size_t e = 0; e < 3; ++e) lo[e] = std::min(lo[e], p[e]), hi[e] = std::max(hi[e], p[e]);
  return std::hypot(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]);
}

}  // namespace stipple::test
