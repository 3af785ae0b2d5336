#pragma once
// Internal to refinement.cpp: the fixed octree over the mesh's bounding cube, the mesh triangles
// that meet each cell, and the candidates of one (cell, triangle) pair.
#include <array>
#include <cstdint>
#include <unordered_map>
#include <vector>

#include "format/hierarchy.h"
#include "format/triangle_mesh.h"
#include "geometry/vec3.h"
#include "hierarchy/refinement.h"

namespace stipple::refinement_detail {

inline constexpr double kHexCell =
    0.86602540378443864676;  // sqrt(3)/2: the renderer's cell per r^2

inline Vec3 to_vec(const std::array<float, 3>& p) { return {p[0], p[1], p[2]}; }

// depth (5 bits) | x | y | z (19 bits each): a cell of the octree.
inline constexpr int kMaxDepth = 19;
inline uint64_t cell_key(int depth, int64_t x, int64_t y, int64_t z) {
  return (uint64_t(depth) << 57) | (uint64_t(x) << 38) | (uint64_t(y) << 19) | uint64_t(z);
}
inline int key_depth(uint64_t k) { return int(k >> 57); }
inline std::array<int64_t, 3> key_xyz(uint64_t k) {
  return {int64_t((k >> 38) & 0x7FFFF), int64_t((k >> 19) & 0x7FFFF), int64_t(k & 0x7FFFF)};
}
inline uint64_t key_parent(uint64_t k) {
  const auto c = key_xyz(k);
  return cell_key(key_depth(k) - 1, c[0] >> 1, c[1] >> 1, c[2] >> 1);
}

struct Face {
  Vec3 a, e1, e2, normal;            // corner A, B - A, C - A, unit normal
  double area2 = 0;                  // |e1 x e2|
  double g11 = 0, g12 = 0, g22 = 0;  // inverse Gram matrix of (e1, e2)
  Vec3 lo, hi;                       // bounding box
};

// One candidate point on a triangle.
struct Candidate {
  Vec3 p;
  uint32_t face = 0;
  float u = 0, v = 0;
  uint64_t priority = 0;
  uint32_t cell = 0;  // index of its cell in the level's cell list
};

class Octree {
 public:
  Octree(const TriangleMesh& mesh);
  double side(int depth) const { return side_ / double(int64_t(1) << depth); }
  const Vec3& origin() const { return lo_; }
  void box(uint64_t key, Vec3& lo, Vec3& hi) const;
  // The triangles meeting the cell (conservative: bounding box and plane slab), ascending.
  const std::vector<uint32_t>& faces(uint64_t key);
  const std::vector<Face>& face_data() const { return faces_; }
  // The 8 children with triangles, ascending keys.
  void children(uint64_t key, std::vector<uint64_t>& out);
  // The cells of `key`'s 3x3x3 block (itself included) that exist in the cube, ascending.
  void block(uint64_t key, std::vector<uint64_t>& out) const;

 private:
  std::vector<Face> faces_;
  Vec3 lo_;
  double side_ = 1;
  std::unordered_map<uint64_t, std::vector<uint32_t>> memo_;
};

// Appends the candidates of triangle `f` inside cell `key` (half-open box), density `lambda` per
// unit area, from a seed of (level_seed, key, f); their `cell` = cell_index.
void sample_candidates(const Octree& tree, uint64_t key, uint32_t f, double lambda,
                       uint64_t level_seed, uint32_t cell_index, std::vector<Candidate>& out);

}  // namespace stipple::refinement_detail

namespace stipple::refinement_detail {

// The hierarchy's refinement geometry (refinement.cpp).
struct Setup {
  double rho1 = 0;     // radius of refinement level 1
  double spacing = 0;  // conflict radius / rho_k for this hierarchy
  int depth1 = 0;      // octree depth of level-1 cells
  float normal_sign = 1;
};

Setup make_setup(const PointHierarchy& h, const Octree& tree, const RefinementParams& p);

}  // namespace stipple::refinement_detail
