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
// points that are near each other touch nearby memory; measured ~25% less time in move() at 1.5M
// points): locations passed to position() and move() use internal triangle numbers; convert with
// internal() / external().
class SurfaceWalker {
 public:
  // edge_nb: edge_neighbours(mesh) if already known (3 per triangle), else it is computed.
  explicit SurfaceWalker(const SurfaceMesh& mesh, const std::vector<uint32_t>* edge_nb = nullptr);
  // The same walker, for a caller done with the mesh's positions and triangles and with edge_nb
  // (issue 14, memory): each is freed as soon as the build no longer reads it, so the walker's
  // build never holds all of them and all of its own arrays at once.
  SurfaceWalker(SurfaceMesh&& mesh, std::vector<uint32_t>&& edge_nb);

  uint32_t internal(uint32_t mesh_triangle) const { return int_of_ext_[mesh_triangle]; }
  uint32_t external(uint32_t walker_triangle) const { return ext_of_int_[walker_triangle]; }

  Vec3 position(const SurfaceLocation& l) const {
    const Tri& t = tri_[l.tri];
    return {t.a[0] + double(t.e1[0]) * l.b1 + double(t.e2[0]) * l.b2,
            t.a[1] + double(t.e1[1]) * l.b1 + double(t.e2[1]) * l.b2,
            t.a[2] + double(t.e1[2]) * l.b1 + double(t.e2[2]) * l.b2};
  }
  Vec3 normal(uint32_t tri) const;  // unit (zero if degenerate)

  // Memory hints for a point that will move soon (the walk is bound by memory latency):
  // prefetch(t) its triangle and adjacency, a few points ahead; prefetch_around(t) the three
  // neighbours (reads the adjacency, so call it after prefetch(t) has had time to land).
  void prefetch(uint32_t tri) const {
    __builtin_prefetch(&tri_[tri]);
    __builtin_prefetch(&adj_[tri]);
  }
  void prefetch_around(uint32_t tri) const {
    const Adjacent& a = adj_[tri];
    for (uint32_t t : a.tri)
      if (t != kNoTriangle) __builtin_prefetch(&tri_[t]);
  }
  size_t num_triangles() const { return tri_.size(); }

  // Moves l by the tangential part of d, crossing edges into adjacent triangles (the rest of the
  // displacement is projected onto each new plane); stops at boundaries and non-manifold edges.
  SurfaceLocation move(SurfaceLocation l, Vec3 d) const;

 private:
  void order_triangles(const SurfaceMesh& mesh);  // ext_of_int_, int_of_ext_
  void fill_triangles(const SurfaceMesh& mesh);   // tri_
  void fill_adjacency(const SurfaceMesh& mesh, const std::vector<uint32_t>& nb);  // adj_

  // One cache line per triangle (the walk is bound by memory latency): corner 0 in double (the
  // mesh may sit far from the origin), edges and their Gram matrix in float, relative to it.
  struct alignas(64) Tri {
    double a[3];
    float e1[3], e2[3];
    float g11, g12, g22, inv_det;  // 1 / (g11 g22 - g12^2), 0 if degenerate
  };
  struct Adjacent {
    uint32_t tri[3];  // neighbour across edge i (opposite corner i), kNoTriangle if none
    uint8_t
        corner[3];  // corners of that neighbour holding corners (i+1)%3 and (i+2)%3, 2 bits each
  };
  static Vec3 corner_of(const Tri& t, int i);  // corner i relative to corner 0
  static Vec3 unfold_across(const Vec3& d, const Vec3& p, const Vec3& q, const Tri& next,
                            uint8_t code);
  std::vector<Tri> tri_;
  std::vector<Adjacent> adj_;
  std::vector<uint32_t> ext_of_int_, int_of_ext_;
};

}  // namespace stipple
