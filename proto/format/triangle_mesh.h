#pragma once
// The input mesh as the contracts see it: triangulated, repaired, float positions. This is what
// `mesh.drc` stores and what every point's `face` index refers to.
#include <array>
#include <cstdint>
#include <vector>

namespace stipple {

struct TriangleMesh {
  std::vector<std::array<float, 3>> positions;
  std::vector<std::array<uint32_t, 3>> triangles;  // indices into positions, counter-clockwise
};

}  // namespace stipple
