#include "scene/triangle_match.h"

#include <string>

#include "errors/errors.h"

namespace stipple {
namespace {

// The rotation under which triangle t of m has the corners c, or -1.
int same_triangle(const TriangleMesh& m, const std::array<uint32_t, 3>& t,
                  const TriangleCorners& c) {
  for (int r = 0; r < 3; ++r) {
    bool same = true;
    for (int k = 0; k < 3 && same; ++k) same = m.positions[t[size_t(k)]] == c[size_t((k + r) % 3)];
    if (same) return r;
  }
  return -1;
}

}  // namespace

std::vector<uint32_t> match_loaded_triangles(const TriangleMesh& loaded,
                                             const std::vector<TriangleCorners>& input,
                                             std::vector<uint8_t>* rotation) {
  std::vector<uint32_t> origin(loaded.triangles.size());
  if (rotation) rotation->assign(loaded.triangles.size(), 0);
  size_t f = 0;
  for (size_t t = 0; t < loaded.triangles.size(); ++t, ++f) {
    int r = -1;
    while (f < input.size() && (r = same_triangle(loaded, loaded.triangles[t], input[f])) < 0) ++f;
    if (f == input.size())
      throw Internal("loaded triangle " + std::to_string(t) + " matches no input triangle");
    origin[t] = uint32_t(f);
    if (rotation) (*rotation)[t] = uint8_t(r);
  }
  return origin;
}

}  // namespace stipple
