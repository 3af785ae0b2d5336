// `stipple tiles DIR [--check]`: (re)writes DIR/tiles/ (index.json and one Draco file per tile,
// proto/hierarchy-format.md "Tiles") from the build in DIR: from hierarchy.ply when present (the
// exact values, so the bytes equal those `stipple build` wrote), else from hierarchy.drc.
// --check instead reads DIR/tiles/, verifies sizes, hashes and every tile, and prints a summary and
// the largest errors against hierarchy.ply (exact) and hierarchy.drc (quantized) when present.
// The TileParams flags (for measurements) write other tiles than the build's defaults.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>

#include "cli/arg_parser.h"
#include "cli/commands.h"
#include "errors/errors.h"
#include "format/hierarchy_draco.h"
#include "format/hierarchy_ply.h"
#include "format/hierarchy_tiles.h"

namespace stipple::cli {
namespace {

// Largest differences of the merged tiles against a reference hierarchy (same order), printed as
// one line: position per axis over the point's radius, normal angle, radius over the radius.
void print_errors(const char* what, const PointHierarchy& tiles, const PointHierarchy& ref) {
  if (ref.size() != tiles.size()) throw InvalidInput(std::string(what) + ": other point count");
  double pos = 0, ang = 0, rad = 0;
  for (size_t i = 0; i < ref.size(); ++i) {
    double dot = 0, la = 0, lb = 0;
    for (int k = 0; k < 3; ++k) {
      pos = std::max(
          pos, std::abs(double(tiles.position[i][k]) - ref.position[i][k]) / double(ref.radius[i]));
      dot += double(tiles.normal[i][k]) * ref.normal[i][k];
      la += double(tiles.normal[i][k]) * tiles.normal[i][k];
      lb += double(ref.normal[i][k]) * ref.normal[i][k];
    }
    ang = std::max(ang, std::acos(std::clamp(dot / std::sqrt(la * lb), -1.0, 1.0)) * 180 / M_PI);
    rad = std::max(rad, std::abs(double(tiles.radius[i]) - ref.radius[i]) / double(ref.radius[i]));
    if (tiles.level[i] != ref.level[i]) throw InvalidInput(std::string(what) + ": other levels");
  }
  std::printf(
      "against %s: position <= %.4f radius per axis, normal <= %.3f deg, radius <= %.5f "
      "of itself\n",
      what, pos, ang, rad);
}

}  // namespace

int run_tiles(const Args& args) {
  constexpr const char* kUsage =
      "usage: stipple tiles DIR [--check] [--tile-points N] [--root-points N] "
      "[--position-error F] [--normal-bits B] [--radius-error F]";
  ArgParser p(
      args,
      {"--tile-points", "--root-points", "--position-error", "--normal-bits", "--radius-error"},
      {"--check"}, kUsage);
  if (p.help_requested()) return 0;
  if (p.positional().size() != 1) throw InvalidInput(kUsage);
  const std::filesystem::path dir = p.positional()[0];
  std::error_code ec;
  if (!std::filesystem::is_directory(dir, ec)) {
    throw InvalidInput(dir.string() + ": not a build directory");
  }
  if (p.has("--check")) {
    const TileSet set = read_tiles(dir / "tiles");
    const TileIndex& ix = set.index;
    uint64_t bytes = 0;
    for (const TileEntry& e : ix.tiles) bytes += e.bytes;
    std::printf("%zu tiles, %lld points, %llu bytes (%.2f bytes/point), root %llu bytes\n",
                ix.tiles.size(), static_cast<long long>(ix.point_count),
                static_cast<unsigned long long>(bytes), double(bytes) / double(ix.point_count),
                static_cast<unsigned long long>(ix.tiles[0].bytes));
    // Tiles store no hierarchy index: the cut of the reference gives each point's place.
    if (std::filesystem::exists(dir / "hierarchy.ply", ec)) {
      const PointHierarchy ply = read_hierarchy_ply(dir / "hierarchy.ply");
      const PointHierarchy merged = merge_tiles(set, ply);
      print_errors("hierarchy.ply", merged, ply);
      if (std::filesystem::exists(dir / "hierarchy.drc", ec))
        print_errors("hierarchy.drc", merged, read_hierarchy_drc(dir / "hierarchy.drc").points);
    } else if (std::filesystem::exists(dir / "hierarchy.drc", ec)) {
      const PointHierarchy drc = read_hierarchy_drc(dir / "hierarchy.drc").points;
      print_errors("hierarchy.drc", merge_tiles(set, drc), drc);
    }
    return 0;
  }
  PointHierarchy points;
  HierarchyInfo info;
  if (std::filesystem::exists(dir / "hierarchy.ply", ec)) {
    PlyHierarchyFile f = read_hierarchy_ply_file(dir / "hierarchy.ply");
    points = std::move(f.points);
    info = std::move(f.info);
  } else {
    DecodedHierarchy d = read_hierarchy_drc(dir / "hierarchy.drc");
    points = std::move(d.points);
    info = std::move(d.info);
  }
  if (points.size() == 0) throw InvalidInput(dir.string() + ": the hierarchy has no points");
  TileParams tp;  // the defaults are what `stipple build` writes
  tp.tile_points = p.get_int("--tile-points", tp.tile_points, 1, kMaxTilePoints);
  tp.root_points = p.get_int("--root-points", tp.root_points, 1, kMaxTilePoints);
  tp.position_error = p.get_double("--position-error", tp.position_error, 1e-6, 1.0);
  tp.normal_bits = int(p.get_int("--normal-bits", tp.normal_bits, 2, 24));
  tp.radius_error = p.get_double("--radius-error", tp.radius_error, 1e-6, 1.0);
  const TileSetResult tiles = build_tiles(points, info, tp);
  write_tiles(tiles, dir / "tiles");
  uint64_t bytes = 0;
  for (const TileFile& f : tiles.files) bytes += f.bytes.size();
  std::printf("%zu tiles, %zu points, %.2f bytes/point written to %s\n", tiles.files.size(),
              points.size(), double(bytes) / double(points.size()),
              (dir / "tiles").string().c_str());
  return 0;
}

}  // namespace stipple::cli
