// `stipple measure POINTS.ply --mesh MESH [--json]`: the spacing and coverage (largest hole,
// boundary band density; hierarchy/coverage.h) of every level prefix of any PLY point set, in
// file order, over the visible union of the mesh's parts (hierarchy/visibility.h). Points with a
// `level` property use it (it must be non-increasing in file order, as in our hierarchy files);
// points without one are measured at the halving prefixes n, n/2, n/4, ... so peers' outputs give
// tables of the same shape.
#include <cstdio>
#include <string>

#include <nlohmann/json.hpp>

#include "baseline/point_cloud_ply.h"
#include "cli/arg_parser.h"
#include "cli/commands.h"
#include "errors/errors.h"
#include "hierarchy/coverage.h"
#include "hierarchy/spacing.h"
#include "hierarchy/visibility.h"
#include "mesh/mesh_loader.h"
#include "pipeline/pipeline.h"

namespace stipple::cli {

int run_measure(const Args& args) {
  constexpr const char* kUsage = "usage: stipple measure POINTS.ply --mesh MESH [--json]";
  const ArgParser parser(args, {"--mesh"}, {"--json"}, kUsage);
  if (parser.help_requested()) return 0;
  if (parser.positional().size() != 1) throw InvalidInput(kUsage);
  const auto mesh_path = parser.get("--mesh");
  if (!mesh_path) throw InvalidInput("--mesh MESH is required (its area scales the spacing)");
  const std::string points_path = parser.positional()[0];

  PointCloud cloud = read_point_cloud_ply(points_path);
  if (cloud.position.size() < 2) throw InvalidInput(points_path + ": fewer than two points");
  const bool levels_from_file = !cloud.level.empty();
  if (levels_from_file) {
    for (size_t i = 1; i < cloud.level.size(); ++i)
      if (cloud.level[i] > cloud.level[i - 1])
        throw InvalidInput(points_path + ": levels are not in prefix order (vertex " +
                           std::to_string(i) + " has a coarser level than the one before it)");
  } else {
    cloud.level = halving_prefix_levels(cloud.position.size());
  }
  const LoadResult mesh = load_mesh(*mesh_path);
  // Over the visible union: faces hidden inside or against another closed part are left out, as
  // the engine leaves them out (hierarchy/visibility.h); seams are not open boundaries.
  const VisibilityResult vis = find_hidden_faces(mesh.mesh);
  const double area = vis.hidden.empty() ? mesh.stats.surface_area : vis.visible_area;
  const SpacingReport report = measure_spacing(cloud.position, cloud.level, area);
  CoverageParams cp;
  cp.boundary_mesh = &mesh.mesh;
  const CoverageReport cover =
      measure_coverage(cloud.position, cloud.level, visible_part(mesh.mesh, vis.hidden), cp);

  if (parser.has("--json")) {
    nlohmann::json j;
    j["file"] = points_path;
    j["mesh"] = *mesh_path;
    j["points"] = cloud.position.size();
    j["surface_area"] = area;
    j["hidden_faces"] = vis.hidden_faces;
    j["levels"] = levels_from_file ? "file" : "halving";
    j["boundary_edges"] = cover.boundary_edges;
    j["prefixes"] = nlohmann::json::array();
    for (size_t i = 0; i < report.prefixes.size(); ++i) {
      const PrefixSpacing& s = report.prefixes[i];
      const PrefixCoverage& c = cover.prefixes[i];
      nlohmann::json row = prefix_spacing_json(s);
      row["hole"] = c.hole;
      row["band_density"] =
          c.band_density >= 0 ? nlohmann::json(c.band_density) : nlohmann::json(nullptr);
      row["band_points"] = c.band_points;
      j["prefixes"].push_back(row);
    }
    std::printf("%s\n", j.dump(2).c_str());
  } else {
    std::printf("%s: %zu points, surface area %.6g, %s\n", points_path.c_str(),
                cloud.position.size(), area,
                levels_from_file ? "levels from the file" : "halving prefixes of the file order");
    if (vis.hidden_faces > 0)
      std::printf("%lld faces hidden by other parts left out (visible area)\n",
                  static_cast<long long>(vis.hidden_faces));
    std::printf("%6s %10s %8s %8s %8s %8s %8s %8s\n", "level", "points", "rho", "p1", "mean", "cv",
                "hole", "band");
    for (size_t i = 0; i < report.prefixes.size(); ++i) {
      const PrefixSpacing& s = report.prefixes[i];
      const PrefixCoverage& c = cover.prefixes[i];
      std::printf("%6d %10lld %8.3f %8.3f %8.3f %8.3f %8.3f", s.level,
                  static_cast<long long>(s.points), s.rho, s.p1, s.mean, s.cv, c.hole);
      if (c.band_density >= 0)
        std::printf(" %8.3f\n", c.band_density);
      else
        std::printf(" %8s\n", "-");
    }
  }
  std::fflush(stdout);
  return 0;
}

}  // namespace stipple::cli
