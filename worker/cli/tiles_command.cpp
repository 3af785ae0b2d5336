// `stipple tiles DIR [--check]`: (re)writes DIR/tiles/ (index.json and one Draco file per tile,
// proto/hierarchy-format.md "Tiles") from the build in DIR: from hierarchy.ply when present (the
// exact values, so the bytes equal those `stipple build` wrote), else from hierarchy.drc.
// --check instead reads DIR/tiles/, verifies sizes, hashes and every tile, and prints a summary.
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

int run_tiles(const Args& args) {
  constexpr const char* kUsage = "usage: stipple tiles DIR [--check]";
  ArgParser p(args, {}, {"--check"}, kUsage);
  if (p.help_requested()) return 0;
  if (p.positional().size() != 1) throw InvalidInput(kUsage);
  const std::filesystem::path dir = p.positional()[0];
  std::error_code ec;
  if (!std::filesystem::is_directory(dir, ec)) {
    throw InvalidInput(dir.string() + ": not a build directory");
  }
  if (p.has("--check")) {
    TileIndex ix;
    const PointHierarchy merged = read_tiles_merged(dir / "tiles", &ix);
    uint64_t bytes = 0;
    for (const TileEntry& e : ix.tiles) bytes += e.bytes;
    std::printf("%zu tiles, %zu points, %llu bytes (%.2f bytes/point), root %llu bytes\n",
                ix.tiles.size(), merged.size(), static_cast<unsigned long long>(bytes),
                double(bytes) / double(merged.size()),
                static_cast<unsigned long long>(ix.tiles[0].bytes));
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
  const TileSetResult tiles = build_tiles(points, info);
  write_tiles(tiles, dir / "tiles");
  uint64_t bytes = 0;
  for (const TileFile& f : tiles.files) bytes += f.bytes.size();
  std::printf("%zu tiles, %zu points, %.2f bytes/point written to %s\n", tiles.files.size(),
              points.size(), double(bytes) / double(points.size()),
              (dir / "tiles").string().c_str());
  return 0;
}

}  // namespace stipple::cli
