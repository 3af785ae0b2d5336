#include "mesh/surface_mesh.h"

namespace stipple {

SurfaceMesh make_surface_mesh(const TriangleMesh& input) {
  SurfaceMesh m;
  m.positions.reserve(input.positions.size());
  for (const auto& p : input.positions) m.positions.push_back({p[0], p[1], p[2]});
  m.triangles = input.triangles;
  const size_t n = input.triangles.size();
  m.input_face.resize(n);
  m.corner_uv.assign(n, {{{0.0, 0.0}, {1.0, 0.0}, {0.0, 1.0}}});
  for (size_t t = 0; t < n; ++t) m.input_face[t] = uint32_t(t);
  return m;
}

}  // namespace stipple
