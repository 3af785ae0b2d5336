#pragma once
// Output mapping (where the paper says nothing): a point's working triangle and barycentrics map
// to its input face, and the position is recomputed from the input triangle's float corners, so
// every point lies on its input face. See docs/ALGORITHM.md ("Output mapping").
#include <array>
#include <cstdint>
#include <utility>
#include <vector>

#include "format/hierarchy.h"
#include "format/triangle_mesh.h"
#include "hierarchy/parallel.h"
#include "hierarchy/surface_walk.h"
#include "mesh/surface_mesh.h"

namespace stipple {

// A working mesh's input_face and corner_uv, stored compactly (issue 14, memory): the corner uv
// are dyadic fractions (subdivision halves edges), so they are kept as 16-bit or 32-bit integers
// over 2^15 or 2^31 when every value of the mesh is exactly such a fraction in [0, 1] (12 or 24
// bytes per triangle instead of 48), and as doubles otherwise. corner_uv(t) returns the very
// doubles that were stored: the mapping gives the same bytes with any storage.
class InputMapping {
 public:
  using CornerUV = std::array<std::array<double, 2>, 3>;

  InputMapping() = default;
  explicit InputMapping(const SurfaceMesh& mesh);  // copies mesh.input_face and corner_uv
  // Takes mesh.input_face and corner_uv and frees them in `mesh` (both are left empty).
  static InputMapping take(SurfaceMesh& mesh);

  size_t size() const { return face_.size(); }
  uint32_t face(size_t t) const { return face_[t]; }
  CornerUV corner_uv(size_t t) const;
  int bits() const { return bits_; }  // 16, 32, or 64 (doubles)

 private:
  void store(const std::vector<CornerUV>& uv);
  std::vector<uint32_t> face_;
  int bits_ = 64;
  std::vector<uint16_t> q16_;    // 6 per triangle, over 2^15
  std::vector<uint32_t> q32_;    // 6 per triangle, over 2^31
  std::vector<CornerUV> exact_;  // doubles, when neither is exact
};

// Maps walker locations to the input mesh: position, normal (unit normal of the input face; the
// working triangle's if the input face is degenerate), uv (clamped to the triangle) and face, in
// the order of `loc`; level and radius are left for the caller. Preconditions: `map` is the input
// mapping of the walker's working mesh of `input`. Parallel; the result does not depend on the
// pool size.
PointHierarchy map_to_input(const SurfaceWalker& walker, const InputMapping& map,
                            const TriangleMesh& input, const std::vector<SurfaceLocation>& loc,
                            ThreadPool& pool);

// What the mapping needs from the walker, taken before the walker is freed (issue 14, memory):
// the locations with their triangles in the working mesh's numbering, and the walker's normal for
// the points whose input face is degenerate (by point index, ascending).
struct WorkingLocations {
  std::vector<SurfaceLocation> loc;
  std::vector<std::pair<uint32_t, Vec3>> fallback_normal;
};
WorkingLocations detach_from_walker(const SurfaceWalker& walker, const InputMapping& map,
                                    const TriangleMesh& input, std::vector<SurfaceLocation>&& loc,
                                    ThreadPool& pool);
// The same mapping as above, without the walker; the same bytes.
PointHierarchy map_to_input(const WorkingLocations& w, const InputMapping& map,
                            const TriangleMesh& input, ThreadPool& pool);

}  // namespace stipple
