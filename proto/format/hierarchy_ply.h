#pragma once
// `hierarchy.ply`: the point hierarchy as a raw binary PLY, the lossless, easy-to-read companion of
// `hierarchy.drc` (see proto/hierarchy-format.md).
//
// Layout: binary little-endian PLY, one `vertex` element, properties in this exact order:
//   float x, y, z, nx, ny, nz, radius; int level; int face; float u, v   (44 bytes per point)
// The header may carry `comment stipple ...` lines (format version, and the HierarchyInfo when one
// is given); readers must ignore comments they do not know. Points are in hierarchy order (radius,
// largest first), so any prefix of the vertex list is a coarser hierarchy.
#include <filesystem>

#include "format/hierarchy.h"

namespace stipple {

// Writes `h` to `path` through a temporary file in the same folder that is renamed into place, so a
// reader never sees a half-written file.
// Preconditions: every array of `h` has h.size() entries (else Internal).
// Errors: Internal when the file cannot be written.
void write_hierarchy_ply(const PointHierarchy& h, const std::filesystem::path& path);
// Same, and records `info` in `comment stipple ...` header lines (read back by
// read_hierarchy_ply_info).
void write_hierarchy_ply(const PointHierarchy& h, const HierarchyInfo& info,
                         const std::filesystem::path& path);

// Reads a file in the layout above. Accepts the PLY type aliases (float32, int32) and ignores
// comments and obj_info lines; any other element, property or format is refused.
// Errors: InvalidInput "<path>: <problem>" when the file is missing, unreadable, not in this
// layout, truncated, longer than the header says, or holds non-finite values, negative levels or
// faces. The vertex count of the header is checked against the file size before anything is
// allocated.
PointHierarchy read_hierarchy_ply(const std::filesystem::path& path);

struct PlyHierarchyFile {
  PointHierarchy points;
  HierarchyInfo info;  // from the `comment stipple` lines; level_counts recomputed from the points
                       // when the header does not carry them
};
// read_hierarchy_ply plus the info comments (missing comments leave the defaults).
PlyHierarchyFile read_hierarchy_ply_file(const std::filesystem::path& path);

}  // namespace stipple
