#pragma once
// Reading a PLY mesh into the loader's importer (internal to worker/mesh). Our own reader rather
// than OpenMesh's: OpenMesh knows neither triangle strips nor a face list named vertex_index, and
// it trusts every list count it reads.
#include <cstdint>
#include <filesystem>
#include <string_view>

#include "mesh/mesh_importer.h"

namespace stipple::mesh_input {

struct PlyMeshCounts {
  int64_t vertices = 0;       // records of the vertex element
  int64_t faces = 0;          // face records plus strip triangles handed to the importer
  int64_t strip_joiners = 0;  // strip triangles with a repeated corner (how strips are joined)
};

// Reads `data`, a whole PLY file (ascii, binary_little_endian or binary_big_endian), into
// `importer`: x, y, z of the `vertex` element (any numeric types, other properties skipped);
// polygons of the `face` element (an integer list named `vertex_indices` or `vertex_index`, any
// integer count and index types); triangle strips of the `tristrips` element (an integer list
// `vertex_indices`; -1 ends a strip and starts the next, Stanford style; triangle k of a strip is
// (s[k], s[k+1], s[k+2]), its odd ones reversed to keep the orientation). Other elements are
// skipped. Needs a face or tristrips element, or both (their faces come in file order).
//
// Every declared count is checked against the bytes left before it is used, so a list "of two
// billion corners" in a small file fails at once. Throws InvalidInput("<path>: <problem>") for a
// malformed header, a truncated body, a malformed or out-of-range value, a negative index (other
// than a strip's -1), an index past the last vertex, a non-finite coordinate.
PlyMeshCounts read_ply_mesh(const std::filesystem::path& path, std::string_view data,
                            MeshImporter& importer);

}  // namespace stipple::mesh_input
