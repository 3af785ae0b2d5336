#include "preview/previews.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <system_error>

#include "errors/errors.h"
#include "format/hierarchy_draco.h"
#include "format/hierarchy_ply.h"

namespace stipple::preview {

namespace {

bool is_file(const std::filesystem::path& p) {
  std::error_code ec;
  return std::filesystem::is_regular_file(p, ec);
}

}  // namespace

BuildDirContent load_build_dir(const std::filesystem::path& dir) {
  std::error_code ec;
  if (!std::filesystem::is_directory(dir, ec))
    throw InvalidInput(dir.string() + ": not a build directory (no such folder)");
  BuildDirContent out;
  const auto drc = dir / "hierarchy.drc", ply = dir / "hierarchy.ply", mesh = dir / "mesh.drc";
  if (is_file(drc)) {
    DecodedHierarchy d = read_hierarchy_drc(drc);
    out.points = std::move(d.points);
    out.info = std::move(d.info);
    out.hierarchy_file = drc;
  } else if (is_file(ply)) {
    PlyHierarchyFile f = read_hierarchy_ply_file(ply);
    out.points = std::move(f.points);
    out.info = std::move(f.info);
    out.hierarchy_file = ply;
  } else {
    throw InvalidInput(dir.string() + ": no hierarchy.drc or hierarchy.ply in this folder");
  }
  if (out.points.size() == 0) throw InvalidInput(out.hierarchy_file.string() + ": no points");
  if (is_file(mesh)) out.mesh = read_mesh_drc(mesh);
  return out;
}

PreviewResult render_previews(const std::filesystem::path& dir, const PreviewParams& params) {
  const auto t0 = std::chrono::steady_clock::now();
  if (params.view_size < 16 || params.view_size > 4096 || params.thumbnail_size < 16 ||
      params.thumbnail_size > 4096)
    throw InvalidInput("preview sizes must be in [16, 4096] pixels");
  const BuildDirContent content = load_build_dir(dir);
  StippleRenderer renderer(content.points, content.mesh ? &*content.mesh : nullptr);

  struct Angle {
    double azimuth, elevation;
  };
  const Angle angles[] = {{0, 0}, {90, 0}, {45, 30}};
  PreviewResult result;
  std::vector<Image> views;
  for (const Angle& a : angles) {
    ViewParams v;
    v.width = v.height = params.view_size;
    v.azimuth_deg = a.azimuth;
    v.elevation_deg = a.elevation;
    StippleResult r = renderer.render(v, params.style);
    result.points_submitted += r.points_submitted;
    views.push_back(std::move(r.image));
  }
  const auto& paper = params.style.paper_color;
  auto byte = [](float c) {
    return static_cast<uint8_t>(std::lround(std::clamp(c, 0.0f, 1.0f) * 255.0f));
  };
  result.preview = dir / "preview.png";
  write_png(side_by_side(views, {byte(paper[0]), byte(paper[1]), byte(paper[2])}), result.preview);

  ViewParams t;
  t.width = t.height = params.thumbnail_size;
  t.azimuth_deg = 45;
  t.elevation_deg = 30;
  result.thumbnail = dir / "thumbnail.png";
  write_png(renderer.render_shaded(t, params.style), result.thumbnail);
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return result;
}

}  // namespace stipple::preview
