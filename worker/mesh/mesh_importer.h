#pragma once
// The sink every mesh reader feeds (OpenMesh's OBJ, OFF and STL readers, and our PLY reader):
// triangulates polygons, drops zero-area triangles, and re-adds the triangles OpenMesh's
// add_face rejects on their own copies of the corners. Internal to worker/mesh.
#include <OpenMesh/Core/IO/importer/ImporterT.hh>
#include <OpenMesh/Core/Mesh/PolyMesh_ArrayKernelT.hh>
#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace stipple {

using LoaderPolyMesh = OpenMesh::PolyMesh_ArrayKernelT<>;

// Polygons of up to this many corners are split as a fan from their first corner (as OpenMesh's
// triangulate() does, and as every earlier version of the loader did). Larger ones are split as
// a zig-zag strip: a fan gives its first corner one edge per triangle, and OpenMesh's add_face
// walks every edge of a corner, so a fan of n corners costs n^2 / 2 steps (a 50,000-corner face:
// 29 s) where the strip, whose corners have at most four edges, costs n.
inline constexpr size_t kMaxFanCorners = 32;

// A vertex gets at most this many triangles; the next one gets a fresh copy of it (same
// position), which takes the following triangles. For the same reason as above: add_face finds an
// edge by walking every edge of its corner, so a file of n triangles around one vertex (a fan
// written out face by face) cost n^2 / 2 steps. Above every valence a real mesh has (the pole of a
// 1,024-segment sphere keeps its one vertex), so only such fans change: they become wedges of
// 1,024 triangles whose shared edges are seams.
inline constexpr uint32_t kMaxTrianglesPerVertex = 1024;

// Records the triangles in file order as it goes, so the result needs no walk over the halfedge
// structure. Never throws (OpenMesh's readers call it): the first problem goes to `error`.
class MeshImporter final : public OpenMesh::IO::ImporterT<LoaderPolyMesh> {
 public:
  explicit MeshImporter(LoaderPolyMesh& mesh) : ImporterT(mesh), mesh_(mesh), tri_(3) {}

  OpenMesh::VertexHandle add_vertex(const OpenMesh::Vec3f& p) override;
  OpenMesh::VertexHandle add_vertex(const OpenMesh::Vec3d& p) override;
  OpenMesh::VertexHandle add_vertex() override;
  OpenMesh::FaceHandle add_face(const VHandles& corners) override;

  // The triangles are not the file's polygons, so per-corner texture coordinates do not apply
  // (and ImporterT would walk an invalid face handle for a dropped polygon).
  void add_face_texcoords(OpenMesh::FaceHandle, OpenMesh::VertexHandle,
                          const std::vector<OpenMesh::Vec2f>&) override {}
  void add_face_texcoords(OpenMesh::FaceHandle, OpenMesh::VertexHandle,
                          const std::vector<OpenMesh::Vec3f>&) override {}

  int64_t file_vertices = 0, faces_seen = 0, polygons_triangulated = 0, faces_repaired = 0,
          vertices_duplicated = 0, vertices_split = 0, degenerate_dropped = 0;
  std::vector<std::array<uint32_t, 3>> triangles;
  // Colour input (issue 11). With record_sources set, every kept triangle also records the file
  // face it came from (0-based among the faces handed in) and its file vertices (before a repair
  // copied them), so per-corner colour and texture coordinates can follow it.
  bool record_sources = false;
  std::vector<int64_t> source_face;
  std::vector<std::array<uint32_t, 3>> source_vertex;
  std::vector<std::array<float, 3>> vertex_rgb;  // per file vertex, linear RGB (PLY colours)
  std::string error;  // first problem met while a reader parsed (exceptions must not cross it)

 private:
  // Adds the triangle in tri_ (dropped when degenerate); the handle, or invalid.
  OpenMesh::FaceHandle add_triangle();
  bool degenerate() const;
  // Replaces each corner of tri_ that already has kMaxTrianglesPerVertex triangles by its copy.
  void split_full_corners();

  LoaderPolyMesh& mesh_;
  VHandles tri_;                  // reused for every triangle: no allocation per face
  std::vector<uint32_t> uses_;    // triangles per mesh vertex
  std::vector<int32_t> copy_of_;  // per file vertex: the copy taking its triangles now, or -1
};

}  // namespace stipple
