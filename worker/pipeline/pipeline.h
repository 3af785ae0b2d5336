#pragma once
// One pipeline for the `stipple` CLI and the `stipple-worker`: mesh file in, build directory out.
//   load + validate + repair -> subdivide -> patch hierarchy -> token relaxation -> point hierarchy
//   -> write hierarchy.ply, hierarchy.drc, mesh.drc, tiles/, stats.json (and previews where built)
#include <filesystem>
#include <functional>
#include <string_view>

#include <nlohmann/json.hpp>

#include "format/triangle_mesh.h"
#include "job/job_options.h"
#include "mesh/surface_colour.h"

namespace stipple {

struct PipelineInput {
  std::filesystem::path mesh_path;   // OBJ, PLY, STL or OFF
  std::filesystem::path output_dir;  // created if missing; files are written to temporary names
                                     // and renamed into place
  bool tiles = true;  // also write tiles/ (format/hierarchy_tiles.h); `stipple build --no-tiles`
  // When set, the colour of the loaded mesh (aligned with its triangles) comes from here instead
  // of the file: the scene build's objects, whose colour is the glTF's, not the rest PLY's.
  std::function<SurfaceColour(const TriangleMesh& loaded)> colour_of = {};
};

// Called with the stage name ("load", "subdivide", "patch_hierarchy", "relaxation", "output",
// ...) and the fraction done of that stage in [0, 1]. May be called from any thread, never
// concurrently.
using ProgressFn = std::function<void(std::string_view stage, double fraction)>;

struct PipelineResult {
  int64_t points = 0;
  int levels = 0;
  nlohmann::json stats;  // the content of stats.json
};

struct PrefixSpacing;

// One prefix of the spacing report as stats.json and `stipple measure --json` write it (level,
// points, rho, p1, mean, cv).
nlohmann::json prefix_spacing_json(const PrefixSpacing& p);

// Throws InvalidInput / Unsupported for a bad mesh or options, Internal for our faults.
PipelineResult run_pipeline(const PipelineInput& input, const JobOptions& options,
                            const ProgressFn& progress = {});

}  // namespace stipple
