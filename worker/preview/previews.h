#pragma once
// Previews of a build directory (the output folder of `stipple build`): reading it back, and the
// preview.png / thumbnail.png that the worker writes after run_pipeline.
#include <filesystem>
#include <optional>

#include "format/hierarchy.h"
#include "format/triangle_mesh.h"
#include "preview/stipple_renderer.h"

namespace stipple::preview {

struct BuildDirContent {
  PointHierarchy points;
  std::optional<TriangleMesh> mesh;  // mesh.drc, when present
  HierarchyInfo info;
  std::filesystem::path hierarchy_file;  // which file the points came from
};

// Reads hierarchy.drc (preferred: what clients see) or else hierarchy.ply, and mesh.drc if present.
// Errors: InvalidInput "<dir>: ..." when the folder has no hierarchy file, or a file is corrupt.
BuildDirContent load_build_dir(const std::filesystem::path& dir);

struct PreviewParams {
  int view_size = 512;       // preview.png is three square views side by side: 3*size x size
  int thumbnail_size = 256;  // thumbnail.png is square
  StippleParams style;       // the look of preview.png
};

struct PreviewResult {
  std::filesystem::path preview;    // <dir>/preview.png
  std::filesystem::path thumbnail;  // <dir>/thumbnail.png
  int64_t points_submitted = 0;     // summed over the three views
  double seconds = 0;               // whole call, loading included
};

// Writes <dir>/preview.png (the stipple drawing from the front (azimuth 0), the side (azimuth 90)
// and three-quarter above (azimuth 45, elevation 30), distance 3, side by side) and
// <dir>/thumbnail.png (the mesh Lambert-shaded in grey from three-quarter above; the stipples
// when there is no mesh.drc). Files are written to temporary names and renamed into place.
// Errors: as load_build_dir; Internal when GL or a file write fails.
PreviewResult render_previews(const std::filesystem::path& dir, const PreviewParams& params = {});

}  // namespace stipple::preview
