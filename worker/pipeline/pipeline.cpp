#include "pipeline/pipeline.h"

#include <chrono>
#include <string>
#include <system_error>
#include <utility>
#include <vector>

#include "baseline/simplification_hierarchy.h"
#include "errors/errors.h"
#include "format/hierarchy_common.h"
#include "format/hierarchy_draco.h"
#include "format/hierarchy_ply.h"
#include "format/hierarchy_tiles.h"
#include "hierarchy/memory_trace.h"
#include "hierarchy/patch_fusion.h"
#include "hierarchy/point_hierarchy.h"
#include "hierarchy/spacing.h"
#include "hierarchy/visibility.h"
#include "mesh/mesh_loader.h"
#include "mesh/subdivision.h"
#include "pipeline/progress_reporter.h"

namespace stipple {
namespace {

namespace fs = std::filesystem;

nlohmann::json load_stats_json(const LoadStats& s, const fs::path& path) {
  return {{"file", path.filename().string()},
          {"vertices", s.vertices},
          {"faces_read", s.faces_read},
          {"triangles", s.triangles},
          {"polygons_triangulated", s.polygons_triangulated},
          {"faces_repaired", s.faces_repaired},
          {"vertices_duplicated", s.vertices_duplicated},
          {"vertices_split", s.vertices_split},
          {"degenerate_dropped", s.degenerate_dropped},
          {"surface_area", s.surface_area},
          {"bbox_min", s.bbox_min},
          {"bbox_max", s.bbox_max}};
}

nlohmann::json spacing_json(const SpacingReport& r) {
  nlohmann::json out = nlohmann::json::array();
  for (const PrefixSpacing& p : r.prefixes) out.push_back(prefix_spacing_json(p));
  return out;
}

// Six times the signed volume enclosed by the mesh (negative when its faces wind clockwise seen
// from outside). Exact for closed meshes, a good vote for scans with holes.
double signed_volume6(const TriangleMesh& m) {
  double v = 0;
  for (const auto& t : m.triangles) {
    const auto& a = m.positions[t[0]];
    const auto& b = m.positions[t[1]];
    const auto& c = m.positions[t[2]];
    double cx = double(b[1]) * c[2] - double(b[2]) * c[1];
    double cy = double(b[2]) * c[0] - double(b[0]) * c[2];
    double cz = double(b[0]) * c[1] - double(b[1]) * c[0];
    v += a[0] * cx + a[1] * cy + a[2] * cz;
  }
  return v;
}

// The build options as they enter the files: everything that changes the output, nothing else
// (threads never changes it, so it is left out and the bytes stay the same).
nlohmann::json output_options(const JobOptions& o) {
  nlohmann::json j = to_json(o);
  j.erase("threads");
  return j;
}

// Method "graph": subdivision, patch hierarchy (section 3), point hierarchy (section 4); with
// relaxation "paper" the paper as written (paper_point_hierarchy_params).
PointHierarchy run_graph_method(const LoadResult& loaded, const JobOptions& options,
                                StageClock& clock, nlohmann::json& stats) {
  const bool paper = options.relaxation == "paper";
  clock.begin("subdivide");
  SubdivisionParams sp;
  sp.max_face_area = target_face_area(loaded.stats.surface_area, options.points,
                                      paper ? kPaperFacesPerPoint : 1.0);
  sp.threads = options.threads;
  SubdivisionResult sub = subdivide(loaded.mesh, sp);
  return_free_memory();
  trace_memory("subdivided");
  stats["subdivision"] = {{"faces_in", sub.faces_in},
                          {"faces_out", sub.faces_out},
                          {"rounds", sub.rounds},
                          {"max_face_area", sp.max_face_area}};
  // Parts lying on one another: faces hidden inside or against another closed part get no points
  // (not in the paper's mode; docs/ALGORITHM.md "Touching and interpenetrating parts").
  if (!paper) {
    const VisibilityResult vis = find_hidden_faces(loaded.mesh);
    if (!vis.hidden.empty()) sub.mesh = visible_part(sub.mesh, vis.hidden);
    stats["visibility"] = {{"parts", vis.parts},
                           {"closed_parts", vis.closed_parts},
                           {"hidden_faces", vis.hidden_faces},
                           {"visible_area", vis.visible_area}};
  }

  // corner_uv in its compact form before the fusion's peak (issue 14, memory; same bytes).
  InputMapping mapping = InputMapping::take(sub.mesh);
  return_free_memory();
  trace_memory("visible part");
  clock.begin("patch_hierarchy");
  PatchHierarchyParams pp;
  pp.seed = options.seed;
  pp.threads = options.threads;
  PatchHierarchy patches = build_patch_hierarchy(sub.mesh, pp);
  nlohmann::json patch_counts = nlohmann::json::array();
  for (const PatchLevel& l : patches.levels) patch_counts.push_back(l.area.size());
  stats["patch_levels"] = patch_counts;
  return_free_memory();
  trace_memory("patch hierarchy");

  clock.begin("relaxation");
  PointHierarchyParams hp;
  hp.target_points = options.points;
  hp.seed = options.seed;
  hp.threads = options.threads;
  if (paper) hp = paper_point_hierarchy_params(hp);
  // Consumed: the point stage frees what it no longer reads (lower peak memory, same bytes).
  PointHierarchyResult built =
      build_point_hierarchy(std::move(sub.mesh), std::move(mapping), std::move(patches),
                            loaded.mesh, hp, [&](double f) { clock.report(f); });
  nlohmann::json levels = nlohmann::json::array();
  for (const LevelStats& l : built.levels) {
    levels.push_back({{"level", l.level},
                      {"points", l.points},
                      {"graph_level", l.graph_level},
                      {"iterations", l.iterations},
                      {"energy", l.energy}});
  }
  stats["levels"] = levels;
  trace_memory("point hierarchy");
  return std::move(built.points);
}

// Issue 13: the tiled hierarchy (format/hierarchy_tiles.h) in `dir`, written in the "output"
// stage (the web client's progress bar knows the stage names); returns its stats.json entry.
nlohmann::json write_tile_files(const PointHierarchy& points, const HierarchyInfo& info,
                                const fs::path& dir) {
  const auto t0 = std::chrono::steady_clock::now();
  const TileSetResult tiles = build_tiles(points, info);
  write_tiles(tiles, dir);
  uint64_t bytes = 0;
  for (const TileFile& f : tiles.files) bytes += f.bytes.size();
  return {
      {"tiles", tiles.files.size()},
      {"bytes", bytes},
      {"root_bytes", tiles.files.front().bytes.size()},
      {"seconds", std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count()}};
}

// Renderers cull stipples whose normal faces away, so normals must point outwards. Meshes wound
// clockwise (the horse is) get every point normal flipped; `face`/uv still refer to the input.
// Then (issue 11) the albedo at every point, stored as the optional albedo/colour attributes.
void orient_and_colour(const LoadResult& loaded, PointHierarchy& points, nlohmann::json& stats) {
  const bool inward = signed_volume6(loaded.mesh) < 0;
  if (inward) {
    for (auto& n : points.normal) n = {-n[0], -n[1], -n[2]};
  }
  stats["normals_flipped"] = inward;
  if (!loaded.colour.empty()) {
    colour_points(loaded.colour, points);
    stats["colour"] = {{"textures", loaded.colour.textures.size()},
                       {"textured", !loaded.colour.triangle_texture.empty()}};
  }
}

}  // namespace

nlohmann::json prefix_spacing_json(const PrefixSpacing& p) {
  return {{"level", p.level}, {"points", p.points}, {"rho", p.rho},
          {"p1", p.p1},       {"mean", p.mean},     {"cv", p.cv}};
}

PipelineResult run_pipeline(const PipelineInput& input, const JobOptions& options,
                            const ProgressFn& progress) {
  StageClock clock(progress);
  nlohmann::json stats;
  stats["options"] = output_options(options);

  clock.begin("load");
  LoadResult loaded = load_mesh(input.mesh_path);
  if (input.colour_of) loaded.colour = input.colour_of(loaded.mesh);
  stats["input"] = load_stats_json(loaded.stats, input.mesh_path);
  return_free_memory();
  trace_memory("loaded");

  PointHierarchy points;
  if (options.method == "graph") {
    points = run_graph_method(loaded, options, clock, stats);
  } else if (options.method == "simplification") {
    clock.begin("simplification");
    SimplificationParams sp;
    sp.target_points = options.points;
    sp.seed = options.seed;
    SimplificationResult built = build_simplification_hierarchy(loaded.mesh, sp);
    stats["simplification"] = {{"collapses", built.collapses}};
    points = std::move(built.points);
  } else {
    throw Unsupported("unknown method '" + options.method + "'");
  }

  orient_and_colour(loaded, points, stats["input"]);

  clock.begin("output");
  HierarchyInfo info;
  info.level_counts = count_levels(points);
  info.surface_area = loaded.stats.surface_area;
  info.bbox_min = loaded.stats.bbox_min;
  info.bbox_max = loaded.stats.bbox_max;
  info.options_json = output_options(options).dump();
  info.seed = options.seed;

  std::error_code ec;
  fs::create_directories(input.output_dir, ec);
  if (ec) throw Internal(input.output_dir.string() + ": cannot create: " + ec.message());

  // Every writer goes through a temporary name and a rename: readers never see half a file.
  write_hierarchy_ply(points, info, input.output_dir / "hierarchy.ply");
  trace_memory("ply written");
  DracoParams dp;
  dp.lossless = options.lossless;
  write_file_atomically(input.output_dir / "hierarchy.drc", encode_hierarchy_drc(points, info, dp));
  write_file_atomically(input.output_dir / "mesh.drc", encode_mesh_drc(loaded.mesh, dp));
  trace_memory("drc written");
  if (input.tiles) stats["tiles"] = write_tile_files(points, info, input.output_dir / "tiles");
  clock.end();
  trace_memory("tiles written");

  stats["points"] = int64_t(points.size());
  stats["level_counts"] = info.level_counts;
  stats["spacing"] =
      spacing_json(measure_spacing(points.position, points.level, loaded.stats.surface_area));
  nlohmann::json seconds = nlohmann::json::object();
  double total = 0;
  for (const auto& [stage, s] : clock.seconds()) {
    seconds[stage] = s;
    total += s;
  }
  seconds["total"] = total;
  stats["seconds"] = seconds;
  const std::string stats_text = stats.dump(2) + "\n";
  write_file_atomically(input.output_dir / "stats.json", stats_text);

  PipelineResult result;
  result.points = int64_t(points.size());
  result.levels = int(info.level_counts.size());
  result.stats = std::move(stats);
  return result;
}

}  // namespace stipple
