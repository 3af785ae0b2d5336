#include "mesh/mesh_importer.h"

#include <algorithm>

namespace stipple {

OpenMesh::VertexHandle MeshImporter::add_vertex(const OpenMesh::Vec3f& p) {
  ++file_vertices;
  return ImporterT::add_vertex(p);
}

OpenMesh::VertexHandle MeshImporter::add_vertex(const OpenMesh::Vec3d& p) {
  ++file_vertices;
  return ImporterT::add_vertex(p);
}

OpenMesh::VertexHandle MeshImporter::add_vertex() {
  ++file_vertices;
  return ImporterT::add_vertex();
}

OpenMesh::FaceHandle MeshImporter::add_face(const VHandles& corners) {
  ++faces_seen;
  const size_t n = corners.size();
  if (n < 3) {
    ++degenerate_dropped;
    return OpenMesh::FaceHandle();
  }
  for (const auto& v : corners)
    if (!v.is_valid() || int64_t(v.idx()) >= file_vertices) {
      if (error.empty())
        error = "face " + std::to_string(faces_seen) + " refers to a vertex that does not exist";
      return OpenMesh::FaceHandle();
    }
  if (n > 3) ++polygons_triangulated;
  OpenMesh::FaceHandle last;
  if (n <= kMaxFanCorners) {
    for (size_t k = 1; k + 1 < n; ++k) {
      tri_ = {corners[0], corners[k], corners[k + 1]};
      if (OpenMesh::FaceHandle fh = add_triangle(); fh.is_valid()) last = fh;
    }
    return last;
  }
  // Zig-zag strip between the two ends of the corner list: (0, 1, n-1), (n-1, 1, n-2),
  // (1, 2, n-2), (n-2, 2, n-3), ... Each triangle lists its corners in the polygon's cyclic order,
  // so the orientation is the polygon's, and consecutive triangles share an edge.
  size_t lo = 0, hi = n - 1;
  bool advance_lo = true;
  while (hi - lo >= 2) {
    if (advance_lo) {
      tri_ = {corners[lo], corners[lo + 1], corners[hi]};
      ++lo;
    } else {
      tri_ = {corners[hi], corners[lo], corners[hi - 1]};
      --hi;
    }
    advance_lo = !advance_lo;
    if (OpenMesh::FaceHandle fh = add_triangle(); fh.is_valid()) last = fh;
  }
  return last;
}

OpenMesh::FaceHandle MeshImporter::add_triangle() {
  if (degenerate()) {
    ++degenerate_dropped;
    return OpenMesh::FaceHandle();
  }
  const std::array<uint32_t, 3> file_corners = {uint32_t(tri_[0].idx()), uint32_t(tri_[1].idx()),
                                                uint32_t(tri_[2].idx())};
  split_full_corners();
  const size_t before = mesh_.n_vertices();
  OpenMesh::FaceHandle fh = ImporterT::add_face(tri_);
  if (!fh.is_valid()) {
    if (error.empty()) error = "face " + std::to_string(faces_seen) + " could not be added";
    return fh;
  }
  if (mesh_.n_vertices() == before) {
    triangles.push_back(
        {uint32_t(tri_[0].idx()), uint32_t(tri_[1].idx()), uint32_t(tri_[2].idx())});
  } else {
    // ImporterT copied the three corners, in order, to the end of the vertex array.
    ++faces_repaired;
    vertices_duplicated += int64_t(mesh_.n_vertices() - before);
    triangles.push_back({uint32_t(before), uint32_t(before + 1), uint32_t(before + 2)});
  }
  if (uses_.size() < mesh_.n_vertices()) uses_.resize(mesh_.n_vertices(), 0);
  for (uint32_t v : triangles.back()) ++uses_[v];
  if (record_sources) {
    source_face.push_back(faces_seen - 1);
    source_vertex.push_back(file_corners);
  }
  return fh;
}

void MeshImporter::split_full_corners() {
  for (auto& corner : tri_) {
    const auto file_vertex = size_t(corner.idx());
    if (file_vertex < copy_of_.size() && copy_of_[file_vertex] >= 0)
      corner = OpenMesh::VertexHandle(copy_of_[file_vertex]);
    if (size_t(corner.idx()) >= uses_.size() ||
        uses_[size_t(corner.idx())] < kMaxTrianglesPerVertex)
      continue;
    const OpenMesh::Vec3f p = mesh_.point(corner);  // a copy: add_vertex may move the array
    corner = mesh_.add_vertex(p);
    if (copy_of_.size() <= file_vertex) copy_of_.resize(file_vertex + 1, -1);
    copy_of_[file_vertex] = corner.idx();
    ++vertices_split;
  }
}

// Zero area up to rounding: twice the area is below 1e-12 x the squared longest edge (a sliver
// far thinner than float precision can express), or a corner repeats.
bool MeshImporter::degenerate() const {
  if (tri_[0] == tri_[1] || tri_[1] == tri_[2] || tri_[0] == tri_[2]) return true;
  const auto& a = mesh_.point(tri_[0]);
  const auto& b = mesh_.point(tri_[1]);
  const auto& c = mesh_.point(tri_[2]);
  double e1[3], e2[3], e3[3];
  for (int i = 0; i < 3; ++i) {
    e1[i] = double(b[i]) - a[i];
    e2[i] = double(c[i]) - a[i];
    e3[i] = double(c[i]) - b[i];
  }
  double cx = e1[1] * e2[2] - e1[2] * e2[1], cy = e1[2] * e2[0] - e1[0] * e2[2],
         cz = e1[0] * e2[1] - e1[1] * e2[0];
  double c2 = cx * cx + cy * cy + cz * cz;
  auto sq = [](const double* e) { return e[0] * e[0] + e[1] * e[1] + e[2] * e[2]; };
  double l2 = std::max({sq(e1), sq(e2), sq(e3)});
  return !(c2 > 1e-24 * l2 * l2);
}

}  // namespace stipple
