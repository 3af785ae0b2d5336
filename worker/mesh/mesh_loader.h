#pragma once
// Loading an input mesh file into the contracts' TriangleMesh: parse through OpenMesh, validate,
// triangulate, repair non-manifold faces, drop zero-area triangles.
#include <array>
#include <cstdint>
#include <filesystem>

#include "format/triangle_mesh.h"
#include "mesh/mesh_archive.h"
#include "mesh/surface_colour.h"
#include "mesh/texture_image.h"

namespace stipple {

struct LoadParams {
  // Largest file accepted; larger files are refused before parsing (InvalidInput).
  uint64_t max_file_bytes = uint64_t(4) << 30;
  // Colour input (issue 11): PLY vertex colours, OBJ vertex colours and MTL materials and
  // textures. false: colour is ignored, as before.
  bool read_colour = true;
  TextureParams texture;                            // limits of each texture
  uint64_t max_texture_pixels = uint64_t(1) << 25;  // all textures of one mesh together
  // A `.zip` path: the mesh with its MTL and textures, extracted to a private temporary folder
  // under these limits (mesh_archive.h) and loaded from there; messages name "<zip>: <entry>".
  mesh_input::ArchiveParams archive;
};

struct LoadStats {
  int64_t vertices = 0;               // in the file
  int64_t faces_read = 0;             // polygons in the file
  int64_t triangles = 0;              // after triangulation and repair and dropping
  int64_t polygons_triangulated = 0;  // faces with more than 3 corners
  int64_t faces_repaired = 0;         // faces OpenMesh rejected (complex edges) and we re-added
  int64_t vertices_duplicated = 0;    // copies made for that repair
  int64_t vertices_split = 0;         // copies of vertices in over kMaxTrianglesPerVertex triangles
  int64_t degenerate_dropped = 0;     // zero-area triangles dropped
  double surface_area = 0.0;
  std::array<float, 3> bbox_min{}, bbox_max{};
};

struct LoadResult {
  TriangleMesh mesh;  // the input mesh as the contracts see it; point `face` indices refer to it
  LoadStats stats;
  // Per-corner colour aligned with mesh.triangles; empty when the file has no colour.
  SurfaceColour colour;
};

// Reads OBJ, PLY (ascii + binary), STL (ascii + binary), OFF (by extension, case-insensitive).
//
// What the result guarantees:
// - every triangle has three distinct corners and non-zero area; polygons of up to 32 corners are
//   split as a fan from their first corner (as OpenMesh's triangulate() does), larger ones as a
//   zig-zag strip (time linear in the corner count), and counted in polygons_triangulated;
// - the triangles form a valid OpenMesh halfedge mesh (manifold with boundary): a triangle that
//   OpenMesh rejects (complex edge, complex vertex) is kept with its own copies of its corners and
//   counted in faces_repaired / vertices_duplicated, so no face of the file is lost;
// - no vertex is in more than kMaxTrianglesPerVertex (1,024) triangles: later ones go to a copy
//   of it, counted in vertices_split (time linear in the triangles of a fan);
// - triangles keep the order of the file; vertices no triangle uses are removed, the others keep
//   their order (duplicates for the repair come after the file's vertices);
// - every coordinate is finite and the bounding box has at least two non-zero extents.
//
// Every declared count (PLY elements and lists, OFF vertices, faces and each face's corners, binary
// STL triangles) is checked against the bytes left before a reader trusts it, so a file that
// declares more than it holds fails fast without a large allocation. PLY is read by our own
// reader (worker/mesh/ply_mesh_reader.h: face lists named vertex_indices or vertex_index, triangle
// strips); OBJ, OFF and STL by OpenMesh's, after a prescan (worker/mesh/mesh_prescan.h).
//
// Colour: PLY vertex red/green/blue (any numeric type; integers over their maximum; alpha
// ignored), OBJ `v x y z r g b` (0..1, or 0..255), OBJ `mtllib` with MTL `Kd` and `map_Kd`
// (PNG or JPEG); files named by the mesh resolve only inside its folder (no absolute paths, no
// `..`, no symbolic links) and a missing one is an InvalidInput naming it.
//
// A `.zip` holds one mesh and the files it names (the archive's rules: mesh_archive.h).
//
// Throws Unsupported for another extension, InvalidInput for a file that is missing, unreadable or
// invalid. Every message is one line: "<path>: <problem>". Thread-safe (OpenMesh's readers are
// serialised internally). Cost: linear in the file size, except OpenMesh's add_face, which walks
// the edges of a triangle's corners (a file whose triangles share one corner costs its square).
LoadResult load_mesh(const std::filesystem::path& path, const LoadParams& params = {});

}  // namespace stipple
