#pragma once
// Which input triangle each triangle of load_mesh()'s result came from. load_mesh keeps the file's
// triangle order, drops zero-area triangles and repairs complex edges on copies of the corners
// (same positions), so a walk in order matching corner positions recovers the correspondence.
#include <array>
#include <cstdint>
#include <vector>

#include "format/triangle_mesh.h"

namespace stipple {

using TriangleCorners = std::array<std::array<float, 3>, 3>;

// For each triangle of `loaded`, the index into `input` of the triangle with the same corner
// positions (in one of its rotations), found in order. Throws Internal when a loaded triangle
// matches none: load_mesh's guarantees were broken. With `rotation`, also each loaded triangle's
// rotation r: its corner k is corner (k + r) % 3 of the input triangle (for per-corner data).
std::vector<uint32_t> match_loaded_triangles(const TriangleMesh& loaded,
                                             const std::vector<TriangleCorners>& input,
                                             std::vector<uint8_t>* rotation = nullptr);

}  // namespace stipple
