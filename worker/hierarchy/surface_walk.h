#pragma once
// Points that live on the working mesh: a location is (triangle, barycentrics), and a move walks
// a tangential displacement across adjacent triangles, so a point never leaves the surface.
#include <array>
#include <cstdint>
#include <vector>

#include "geometry/vec3.h"
#include "mesh/surface_mesh.h"

namespace stipple {

inline constexpr uint32_t kNoTriangle = UINT32_MAX;

struct SurfaceLocation {
  uint32_t tri = 0;
  double b1 = 0, b2 = 0;  // weights of corners 1 and 2; corner 0 has 1 - b1 - b2
};

// For triangle t, edge i (opposite corner i) is shared with neighbour[3t + i], or kNoTriangle on
// a boundary or non-manifold edge (more than two triangles). O(n) (vertex buckets, no sort).
std::vector<uint32_t> edge_neighbours(const SurfaceMesh& mesh);

// The walker keeps its triangles in its own order (along a space-filling curve, so that walking
// points that are near each other touch nearby memory): locations passed to position() and
// move() use internal triangle numbers; convert with internal() / external().
class SurfaceWalker {
 public:
  explicit SurfaceWalker(const SurfaceMesh& mesh);

  uint32_t internal(uint32_t mesh_triangle) const { return int_of_ext_[mesh_triangle]; }
  uint32_t external(uint32_t walker_triangle) const { return ext_of_int_[walker_triangle]; }

  Vec3 position(const SurfaceLocation& l) const {
    const Tri& t = tri_[l.tri];
    return t.a + t.e1 * l.b1 + t.e2 * l.b2;
  }
  const Vec3& normal(uint32_t tri) const { return tri_[tri].n; }  // unit (zero if degenerate)
  size_t num_triangles() const { return tri_.size(); }

  // Moves l by the tangential part of d, crossing edges into adjacent triangles (the rest of the
  // displacement is projected onto each new plane); stops at boundaries and non-manifold edges.
  SurfaceLocation move(SurfaceLocation l, Vec3 d) const;

 private:
  struct Tri {
    Vec3 a, e1, e2, n;
    double g11, g12, g22, inv_det;  // Gram matrix of (e1, e2) and 1 / its determinant (0 if flat)
  };
  std::vector<Tri> tri_;
  // Per internal triangle and edge: the neighbour (internal) and, packed in two bits each, the
  // corners of the neighbour that hold this triangle's corners (i+1)%3 and (i+2)%3.
  std::vector<uint32_t> nb_;
  std::vector<uint8_t> nb_corner_;
  std::vector<uint32_t> ext_of_int_, int_of_ext_;
};

}  // namespace stipple
