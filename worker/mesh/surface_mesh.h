#pragma once
// The engine's working mesh: flat arrays, after repair and subdivision. Every working triangle
// remembers the input triangle it lies on and the barycentrics of its corners on that triangle,
// so a point anywhere on the working mesh maps back to (input face, u, v) exactly.
#include <array>
#include <cstdint>
#include <vector>

#include "geometry/vec3.h"

namespace stipple {

struct SurfaceMesh {
  std::vector<Vec3> positions;
  std::vector<std::array<uint32_t, 3>> triangles;
  // Per working triangle: index of the input triangle it lies on.
  std::vector<uint32_t> input_face;
  // Per working triangle and corner: (u, v) of that corner on its input triangle, where the input
  // triangle's corners A, B, C have (0,0), (1,0), (0,1).
  std::vector<std::array<std::array<double, 2>, 3>> corner_uv;

  size_t num_triangles() const { return triangles.size(); }
};

}  // namespace stipple

#include "format/triangle_mesh.h"

namespace stipple {

// The working mesh of an input mesh as it is (no subdivision): each triangle is its own input face.
SurfaceMesh make_surface_mesh(const TriangleMesh& input);

}  // namespace stipple
