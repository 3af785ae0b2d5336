#include <algorithm>
#include <cmath>
#include <string>
#include <tuple>

#include "errors/errors.h"
#include "preview/render_math.h"
#include "preview/stipple_renderer.h"

namespace stipple::preview {

using namespace detail;

std::vector<std::array<uint32_t, 2>> sharp_edges(const TriangleMesh& mesh, double angle_deg) {
  struct HalfEdge {
    uint32_t a, b, face;
  };
  std::vector<HalfEdge> edges;
  edges.reserve(mesh.triangles.size() * 3);
  std::vector<V3> normals(mesh.triangles.size());
  const size_t nv = mesh.positions.size();
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    const auto& tri = mesh.triangles[t];
    if (tri[0] >= nv || tri[1] >= nv || tri[2] >= nv)
      throw InvalidInput("mesh triangle " + std::to_string(t) + " has a vertex index out of range");
    const V3 p0 = to_v3(mesh.positions[tri[0]]), p1 = to_v3(mesh.positions[tri[1]]),
             p2 = to_v3(mesh.positions[tri[2]]);
    normals[t] = unit3(cross3(sub(p1, p0), sub(p2, p0)));
    for (int k = 0; k < 3; ++k) {
      uint32_t a = tri[k], b = tri[(k + 1) % 3];
      edges.push_back({std::min(a, b), std::max(a, b), static_cast<uint32_t>(t)});
    }
  }
  std::sort(edges.begin(), edges.end(), [](const HalfEdge& x, const HalfEdge& y) {
    return std::tie(x.a, x.b, x.face) < std::tie(y.a, y.b, y.face);
  });
  const double cos_limit = std::cos(angle_deg * kPi / 180.0);
  std::vector<std::array<uint32_t, 2>> out;
  for (size_t i = 0; i < edges.size();) {
    size_t j = i;
    while (j < edges.size() && edges[j].a == edges[i].a && edges[j].b == edges[i].b) ++j;
    bool sharp = true;  // boundary and non-manifold edges are outlines
    if (j - i == 2) {
      const V3& n0 = normals[edges[i].face];
      const V3& n1 = normals[edges[i + 1].face];
      sharp = len3(n0) > 0 && len3(n1) > 0 && dot3(n0, n1) < cos_limit;
    }
    if (sharp && edges[i].a != edges[i].b) out.push_back({edges[i].a, edges[i].b});
    i = j;
  }
  return out;
}

}  // namespace stipple::preview
