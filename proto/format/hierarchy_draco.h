#pragma once
// `hierarchy.drc` and `mesh.drc`: the Draco files a client downloads (proto/hierarchy-format.md).
//
// hierarchy.drc: a Draco point cloud, SEQUENTIAL encoding (the kd-tree encoder reorders points, and
// order is the hierarchy), one point per hierarchy point in hierarchy order. Attributes, with fixed
// unique ids and an attribute metadata entry `name`:
//   0 POSITION float32 x3 "position"   1 NORMAL float32 x3 "normal"
//   2 GENERIC  float32 x1 "radius"     3 GENERIC int32 x1 "level"
//   4 GENERIC  int32   x1 "face"       5 GENERIC float32 x2 "uv"
// radius, level and face are always exact; position, normal and uv are quantized unless
// `lossless`. Geometry metadata: format, version, point_count, level_counts, surface_area,
// bbox_min_x/y/z, bbox_max_x/y/z, options_json, seed (decimal string), lossless.
//
// mesh.drc: the input triangle mesh as a Draco mesh, SEQUENTIAL encoding (edgebreaker reorders
// faces, and points refer to faces by index): face i of the file is triangle i of the input.
#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include "format/file_io.h"
#include "format/hierarchy.h"
#include "format/triangle_mesh.h"

namespace stipple {

struct DracoParams {
  // Store every float32 exactly (no quantization at all). radius, level and face are exact anyway.
  bool lossless = false;
  // POSITION quantization bits per axis over the largest extent E of the points' bounding box:
  // error <= E / (2 * (2^bits - 1)) per coordinate (14 bits: 3.1e-5 * E).
  int position_bits = 14;
  // NORMAL octahedral quantization bits (10 bits: angle error below 0.2 degrees).
  int normal_bits = 10;
  // uv quantization bits over the range R of all u and v values (R <= 1):
  // error <= R / (2 * (2^bits - 1)) per component (12 bits: 1.3e-4).
  int uv_bits = 12;
  // mesh.drc POSITION quantization bits, same rule as position_bits (16 bits: 7.7e-6 * E).
  int mesh_position_bits = 16;
};

// Encodes `h` as hierarchy.drc. `info.level_counts` may be empty (then computed from the points);
// when given it must match the points.
// Errors: InvalidInput for params out of range (bits in [2, 24]); Internal when `h` is empty (Draco
// 1.5 cannot decode empty point clouds), breaks the PointHierarchy rules (array lengths, order,
// finite values, levels in [0, 1024), faces >= 0), has more than 2^31 - 1 points, or Draco fails.
std::vector<char> encode_hierarchy_drc(const PointHierarchy& h, const HierarchyInfo& info,
                                       const DracoParams& p = {});

// Where the bytes of hierarchy.drc go: each attribute encoded alone with the same settings
// (includes a few bytes of per-file overhead each). For reports and benchmarks.
struct AttributeBytes {
  std::string name;
  size_t bytes = 0;
};
std::vector<AttributeBytes> measure_hierarchy_drc(const PointHierarchy& h,
                                                  const DracoParams& p = {});

// Encodes `m` as mesh.drc (face order and, when no vertex is unused, vertex order kept; unused
// vertices are dropped so that decoders can bound the vertex count by 3 * faces).
// Errors: Internal for no faces, an index out of range, a non-finite position or more than
// 2^31 - 1 faces.
std::vector<char> encode_mesh_drc(const TriangleMesh& m, const DracoParams& p = {});

struct DecodedHierarchy {
  PointHierarchy points;
  HierarchyInfo info;
  std::string format;  // "stipple-hierarchy"
  int version = 0;     // 1
  bool lossless = false;
};

// Decodes hierarchy.drc. Validates the counts in the Draco header against the data size before
// Draco allocates anything, then the attributes (ids, types, names), the metadata and the
// hierarchy rules (order, level_counts == the points' levels, point_count).
// Errors: InvalidInput "<problem>" for anything truncated, corrupt or not a hierarchy.drc.
DecodedHierarchy decode_hierarchy_drc(std::span<const char> bytes);

// Decodes mesh.drc. Errors: InvalidInput for anything truncated, corrupt or not a mesh.
TriangleMesh decode_mesh_drc(std::span<const char> bytes);

// File wrappers. Writers write to a temporary name in the same folder and rename it into place
// (Internal on I/O failure). Readers prefix messages with the path: "<path>: <problem>".
void write_hierarchy_drc(const PointHierarchy& h, const HierarchyInfo& info,
                         const std::filesystem::path& path, const DracoParams& p = {});
DecodedHierarchy read_hierarchy_drc(const std::filesystem::path& path);
void write_mesh_drc(const TriangleMesh& m, const std::filesystem::path& path,
                    const DracoParams& p = {});
TriangleMesh read_mesh_drc(const std::filesystem::path& path);

}  // namespace stipple
