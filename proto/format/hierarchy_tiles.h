#pragma once
// `tiles/`: a built hierarchy cut into small self-describing Draco point clouds plus an index, so a
// renderer fetches only what it sees at the density it needs (issue 13; proto/hierarchy-format.md,
// section "Tiles").
//
// The root tile holds the coarsest whole levels (a prefix of the hierarchy). Every finer point is
// in exactly one tile that holds points of one level only: the points of that level inside one
// node of a kd-tree over the finer points (median splits on the longest axis), at the shallowest
// node where they are at most `tile_points`. Coarse levels therefore get few large-area tiles and
// fine levels many small-area tiles, all nested in the same tree. Each tile keeps its points in
// hierarchy order (radius non-increasing). Tiles do not store the hierarchy index of a point (its
// interleaving with the other tiles of its level costs log2(tiles) bits a point, which a viewer
// never needs): the cut is a deterministic function of the hierarchy and the two point counts the
// index records, so a tool that has the hierarchy recomputes it (cut_tiles, merge_tiles).
#include <array>
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "format/hierarchy.h"

namespace stipple {

struct TileParams {
  // The root tile: the coarsest whole levels while they total at most this many points (when the
  // coarsest level alone is larger, its first root_points points).
  int64_t root_points = 4096;
  // A finer tile holds at most this many points (of one level); median splits leave 1/2 to 1 of
  // it in each (8192: at most ~50 KB a tile; 4096 costs 0.2 B/point more in hierarchy indices).
  int64_t tile_points = 8192;
  // Per-axis position error bound as a fraction of the tile's smallest radius (1/8: a stipple is
  // never off by more than 1/8 of its own radius along any axis). 1/16 costs 0.37 B/point more.
  double position_error = 1.0 / 8.0;
  int normal_bits = 7;  // octahedral normal quantization bits (bound 2.4 degrees; 8: 1.2)
  // Radius error bound as a fraction of the tile's smallest radius (bits chosen per tile).
  double radius_error = 1.0 / 256.0;
};

// The largest point count a tile may have (readers refuse more; bounds allocation).
inline constexpr int64_t kMaxTilePoints = int64_t{1} << 20;

// One line of tiles/index.json.
struct TileEntry {
  std::string id;  // "root" or "L<level>-k<kd path of 0/1>"
  int level_min = 0, level_max = 0;
  int64_t points = 0;
  std::array<float, 3> bbox_min{}, bbox_max{};  // of the tile's (exact) points
  float radius_min = 0, radius_max = 0;
  double position_error = 0;  // per-axis bound of this tile's decoded positions
  double radius_error = 0;    // bound of this tile's decoded radii
  uint64_t bytes = 0;         // size of <id>.drc
  std::string sha256;         // of <id>.drc, lowercase hex
  std::string file() const { return id + ".drc"; }
};

struct TileIndex {
  int64_t point_count = 0;
  int64_t root_points = 0, tile_points = 0;  // the cut's TileParams (cut_tiles recomputes it)
  std::vector<int64_t> level_counts;
  HierarchyInfo info;            // surface area, bbox, seed, options (level_counts unused)
  double normal_error_deg = 0;   // bound of every decoded normal's angle error
  std::vector<TileEntry> tiles;  // root first, then by level (coarse first), then kd path
};

// One tile of the cut: its id and the hierarchy indices of its points, ascending.
struct TileCut {
  std::string id;
  std::vector<uint32_t> points;
};

struct TileFile {
  std::string name;  // "<id>.drc"
  std::vector<char> bytes;
};

struct TileSetResult {
  TileIndex index;
  std::vector<TileFile> files;  // same order as index.tiles
  std::string index_json;       // the content of index.json
};

// The cut of `h` (only p.root_points and p.tile_points matter), in index.json order. Deterministic.
// Errors: Internal for an empty or invalid hierarchy.
std::vector<TileCut> cut_tiles(const PointHierarchy& h, const TileParams& p = {});

// Cuts `h` into tiles. Deterministic: the same hierarchy and params give the same bytes.
// Errors: InvalidInput for params out of range; Internal for an empty or invalid hierarchy.
TileSetResult build_tiles(const PointHierarchy& h, const HierarchyInfo& info,
                          const TileParams& p = {});

struct DecodedTile {
  std::string id;
  PointHierarchy points;  // position, normal, radius, level (+ albedo/colour); no face/uv
  double position_error = 0, radius_error = 0;
};

// Decodes one tile. Errors: InvalidInput for anything truncated, corrupt or not a tile.
DecodedTile decode_tile(std::span<const char> bytes);

// index.json text <-> TileIndex. parse: InvalidInput "<problem>" for anything malformed or
// inconsistent (ids, counts, ranges, level_counts against the tiles).
std::string tile_index_json(const TileIndex& ix);
TileIndex parse_tile_index(std::string_view text);

// True for a tile id a writer can produce ("root", "L<0..1023>-k<0/1 x 0..64>").
bool is_valid_tile_id(std::string_view id);

// Writes `dir`/index.json and `dir`/<id>.drc (each through a temporary name, index.json last) and
// removes other *.drc files there. Internal on I/O failure.
void write_tiles(const TileSetResult& tiles, const std::filesystem::path& dir);

struct TileSet {
  TileIndex index;
  std::vector<DecodedTile> tiles;  // same order as index.tiles
};

// Reads `dir`/index.json and every tile, checks each file's size and SHA-256 and each tile's id,
// point count and levels against the index. InvalidInput "<path>: <problem>" on any mismatch.
TileSet read_tiles(const std::filesystem::path& dir);

// The tiles' points in hierarchy order: `h` is the hierarchy they were cut from (its positions,
// levels and count decide the cut; the decoded values come from the tiles). InvalidInput when the
// cut of `h` is not the tile set's (other ids or point counts).
PointHierarchy merge_tiles(const TileSet& tiles, const PointHierarchy& h);

}  // namespace stipple
