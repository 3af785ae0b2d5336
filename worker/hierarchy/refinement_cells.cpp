// The octree, the triangles of a cell and the candidates of refinement.h (see refinement_cells.h).
#include "hierarchy/refinement_cells.h"

#include <algorithm>
#include <cmath>

#include "hierarchy/random.h"

namespace stipple::refinement_detail {
namespace {

Face make_face(const Vec3& a, const Vec3& b, const Vec3& c) {
  Face f;
  f.a = a;
  f.e1 = b - a;
  f.e2 = c - a;
  const Vec3 n = cross(f.e1, f.e2);
  f.area2 = norm(n);
  f.normal = normalized(n);
  const double a11 = dot(f.e1, f.e1), a12 = dot(f.e1, f.e2), a22 = dot(f.e2, f.e2);
  const double det = a11 * a22 - a12 * a12;
  if (det > 0) {
    f.g11 = a22 / det;
    f.g12 = -a12 / det;
    f.g22 = a11 / det;
  }
  f.lo = {std::min({a.x, b.x, c.x}), std::min({a.y, b.y, c.y}), std::min({a.z, b.z, c.z})};
  f.hi = {std::max({a.x, b.x, c.x}), std::max({a.y, b.y, c.y}), std::max({a.z, b.z, c.z})};
  return f;
}

bool meets(const Face& f, const Vec3& lo, const Vec3& hi) {
  if (f.hi.x < lo.x || f.lo.x > hi.x || f.hi.y < lo.y || f.lo.y > hi.y || f.hi.z < lo.z ||
      f.lo.z > hi.z)
    return false;
  const Vec3 c = (lo + hi) * 0.5, h = (hi - lo) * 0.5;
  const double reach =
      h.x * std::abs(f.normal.x) + h.y * std::abs(f.normal.y) + h.z * std::abs(f.normal.z);
  return std::abs(dot(f.normal, c - f.a)) <= reach * (1 + 1e-9) + 1e-12;
}

bool inside(const Vec3& p, const Vec3& lo, const Vec3& hi) {
  return p.x >= lo.x && p.x < hi.x && p.y >= lo.y && p.y < hi.y && p.z >= lo.z && p.z < hi.z;
}

}  // namespace

Octree::Octree(const TriangleMesh& mesh) {
  Vec3 lo{1e300, 1e300, 1e300}, hi{-1e300, -1e300, -1e300};
  for (const auto& q : mesh.positions) {
    lo = {std::min(lo.x, double(q[0])), std::min(lo.y, double(q[1])), std::min(lo.z, double(q[2]))};
    hi = {std::max(hi.x, double(q[0])), std::max(hi.y, double(q[1])), std::max(hi.z, double(q[2]))};
  }
  const double extent = std::max({hi.x - lo.x, hi.y - lo.y, hi.z - lo.z, 1e-30});
  side_ = extent * (1 + 1e-3);  // the points on the bbox's upper faces fall inside
  lo_ = lo - Vec3{1, 1, 1} * (extent * 5e-4);
  faces_.reserve(mesh.triangles.size());
  std::vector<uint32_t> all;
  for (const auto& t : mesh.triangles) {
    faces_.push_back(make_face(to_vec(mesh.positions[t[0]]), to_vec(mesh.positions[t[1]]),
                               to_vec(mesh.positions[t[2]])));
    if (faces_.back().area2 > 0 && faces_.back().g11 > 0)
      all.push_back(uint32_t(faces_.size() - 1));
  }
  memo_[cell_key(0, 0, 0, 0)] = std::move(all);
}

void Octree::box(uint64_t key, Vec3& lo, Vec3& hi) const {
  const int d = key_depth(key);
  const double s = side(d);
  const auto c = key_xyz(key);
  lo = lo_ + Vec3{double(c[0]), double(c[1]), double(c[2])} * s;
  hi = lo + Vec3{s, s, s};
}

const std::vector<uint32_t>& Octree::faces(uint64_t key) {
  auto it = memo_.find(key);
  if (it != memo_.end()) return it->second;
  const std::vector<uint32_t>& parent = faces(key_parent(key));
  Vec3 lo, hi;
  box(key, lo, hi);
  std::vector<uint32_t> mine;
  for (uint32_t f : parent)
    if (meets(faces_[f], lo, hi)) mine.push_back(f);
  return memo_.emplace(key, std::move(mine)).first->second;
}

void Octree::children(uint64_t key, std::vector<uint64_t>& out) {
  out.clear();
  const int d = key_depth(key);
  if (d >= kMaxDepth) return;
  const auto c = key_xyz(key);
  for (int i = 0; i < 8; ++i) {
    const uint64_t k =
        cell_key(d + 1, 2 * c[0] + (i >> 2), 2 * c[1] + ((i >> 1) & 1), 2 * c[2] + (i & 1));
    if (!faces(k).empty()) out.push_back(k);
  }
}

void Octree::block(uint64_t key, std::vector<uint64_t>& out) const {
  out.clear();
  const int d = key_depth(key);
  const int64_t n = int64_t(1) << d;
  const auto c = key_xyz(key);
  for (int64_t x = c[0] - 1; x <= c[0] + 1; ++x)
    for (int64_t y = c[1] - 1; y <= c[1] + 1; ++y)
      for (int64_t z = c[2] - 1; z <= c[2] + 1; ++z)
        if (x >= 0 && y >= 0 && z >= 0 && x < n && y < n && z < n)
          out.push_back(cell_key(d, x, y, z));
}

void sample_candidates(const Octree& tree, uint64_t key, uint32_t f, double lambda,
                       uint64_t level_seed, uint32_t cell_index, std::vector<Candidate>& out) {
  const Face& face = tree.face_data()[f];
  Vec3 lo, hi;
  tree.box(key, lo, hi);
  // The (u, v) rectangle that holds the box's projection onto the triangle's plane.
  double u0 = 1, u1 = 0, v0 = 1, v1 = 0;
  for (int i = 0; i < 8; ++i) {
    const Vec3 x{(i & 4) ? hi.x : lo.x, (i & 2) ? hi.y : lo.y, (i & 1) ? hi.z : lo.z};
    const Vec3 d = x - face.a;
    const double a = dot(face.e1, d), b = dot(face.e2, d);
    const double u = face.g11 * a + face.g12 * b, v = face.g12 * a + face.g22 * b;
    u0 = std::min(u0, u);
    u1 = std::max(u1, u);
    v0 = std::min(v0, v);
    v1 = std::max(v1, v);
  }
  u0 = std::max(u0, 0.0);
  v0 = std::max(v0, 0.0);
  u1 = std::min(u1, 1.0);
  v1 = std::min(v1, 1.0);
  if (!(u1 > u0 && v1 > v0)) return;
  Rng rng(hash64(level_seed, hash64(key, f)));
  const double expected = lambda * (u1 - u0) * (v1 - v0) * face.area2;
  const auto count = int64_t(std::floor(expected + rng.uniform()));
  for (int64_t i = 0; i < count; ++i) {
    const double u = u0 + (u1 - u0) * rng.uniform();
    const double v = v0 + (v1 - v0) * rng.uniform();
    const uint64_t priority = rng.next();
    if (u + v > 1) continue;
    const Vec3 p = face.a + face.e1 * u + face.e2 * v;
    if (!inside(p, lo, hi)) continue;
    out.push_back({p, f, float(u), float(v), priority, cell_index});
  }
}

}  // namespace stipple::refinement_detail
