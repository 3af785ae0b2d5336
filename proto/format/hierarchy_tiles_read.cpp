// Reading tiles/: one tile's Draco point cloud, index.json, and the merge of a whole folder
// (proto/hierarchy-format.md, "Tiles"). Every input is untrusted.
#include <algorithm>
#include <cmath>
#include <memory>
#include <new>

#include <draco/compression/decode.h>
#include <draco/metadata/geometry_metadata.h>
#include <draco/point_cloud/point_cloud.h>
#include <nlohmann/json.hpp>

#include "errors/errors.h"
#include "format/file_io.h"
#include "format/hierarchy_common.h"
#include "format/hierarchy_tiles.h"
#include "format/hierarchy_tiles_internal.h"
#include "queue/content_hash.h"

namespace stipple {
namespace {

namespace fs = std::filesystem;
using namespace draco_codec;
using nlohmann::json;

std::unique_ptr<draco::PointCloud> decode_tile_cloud(std::span<const char> bytes) {
  ByteReader r(bytes);
  read_draco_header(r, 0);
  const int32_t n = r.fixed<int32_t>("point count");
  if (n < 1 || n > kMaxTilePoints) corrupt("tile point count out of range");
  read_attribute_header(r, kTileAttributes, 2);
  return decode_point_cloud_checked(bytes);
}

// ---- index.json --------------------------------------------------------------------------------

json floats3(const std::array<float, 3>& a) {
  return json::array({short_decimal(a[0]), short_decimal(a[1]), short_decimal(a[2])});
}

const json& field(const json& j, const char* key) {
  if (!j.is_object() || !j.contains(key)) corrupt(std::string("index.json: missing '") + key + "'");
  return j.at(key);
}

[[noreturn]] void wrong(const char* key) {
  corrupt(std::string("index.json: '") + key + "' has the wrong type or is out of range");
}

// Integers only (a JSON float converted to an integer could be out of range), within [lo, hi].
int64_t int_of(const json& v, const char* key, int64_t lo, int64_t hi) {
  if (!v.is_number_integer()) wrong(key);
  if (v.is_number_unsigned() && v.get<uint64_t>() > uint64_t(INT64_MAX)) wrong(key);
  const auto x = v.get<int64_t>();
  if (x < lo || x > hi) wrong(key);
  return x;
}
int64_t need_int(const json& j, const char* key, int64_t lo, int64_t hi) {
  return int_of(field(j, key), key, lo, hi);
}
std::vector<int64_t> need_ints(const json& j, const char* key, int64_t lo, int64_t hi,
                               size_t max_size) {
  const json& v = field(j, key);
  if (!v.is_array() || v.size() > max_size) wrong(key);
  std::vector<int64_t> out;
  for (const json& x : v) out.push_back(int_of(x, key, lo, hi));
  return out;
}
// Finite numbers that fit a float.
double need_number(const json& j, const char* key) {
  const json& v = field(j, key);
  if (!v.is_number()) wrong(key);
  const auto x = v.get<double>();
  if (!std::isfinite(x) || std::abs(x) > 3.0e38) wrong(key);
  return x;
}
std::vector<double> need_numbers(const json& j, const char* key, size_t size) {
  const json& v = field(j, key);
  if (!v.is_array() || v.size() != size) wrong(key);
  std::vector<double> out;
  for (size_t i = 0; i < size; ++i) {
    if (!v[i].is_number()) wrong(key);
    const auto x = v[i].get<double>();
    if (!std::isfinite(x) || std::abs(x) > 3.0e38) wrong(key);
    out.push_back(x);
  }
  return out;
}
std::string need_text(const json& j, const char* key) {
  const json& v = field(j, key);
  if (!v.is_string()) wrong(key);
  return v.get<std::string>();
}
std::array<float, 3> need3(const json& j, const char* key) {
  const auto v = need_numbers(j, key, 3);
  return {float(v[0]), float(v[1]), float(v[2])};
}

TileEntry parse_entry(const json& t, int64_t point_count) {
  TileEntry e;
  e.id = need_text(t, "id");
  if (!is_valid_tile_id(e.id)) corrupt("index.json: invalid tile id");
  if (need_text(t, "file") != e.file()) corrupt("index.json: tile file is not <id>.drc");
  const auto lv = need_ints(t, "levels", 0, kMaxTileLevel, 2);
  if (lv.size() != 2 || lv[0] > lv[1]) corrupt("index.json: bad tile levels");
  e.level_min = int(lv[0]);
  e.level_max = int(lv[1]);
  e.points = need_int(t, "points", 1, std::min<int64_t>(kMaxTilePoints, point_count));
  e.bbox_min = need3(t, "bbox_min");
  e.bbox_max = need3(t, "bbox_max");
  const auto rr = need_numbers(t, "radius", 2);
  if (!(rr[0] >= 0 && rr[0] <= rr[1])) corrupt("index.json: bad tile radius");
  e.radius_min = float(rr[0]);
  e.radius_max = float(rr[1]);
  e.position_error = need_number(t, "position_error");
  e.radius_error = need_number(t, "radius_error");
  e.bytes = uint64_t(need_int(t, "bytes", 1, int64_t{1} << 40));
  e.sha256 = need_text(t, "sha256");
  if (e.sha256.size() != 64 || e.sha256.find_first_not_of("0123456789abcdef") != std::string::npos)
    corrupt("index.json: bad tile sha256");
  return e;
}

void check_index(const TileIndex& ix) {
  if (ix.tiles.empty() || ix.tiles[0].id != "root")
    corrupt("index.json: the first tile is not the root");
  std::vector<int64_t> counts(ix.level_counts.size(), 0);
  int64_t total = 0;
  for (size_t t = 0; t < ix.tiles.size(); ++t) {
    const TileEntry& e = ix.tiles[t];
    if (t > 0 && e.id == "root") corrupt("index.json: two root tiles");
    if (size_t(e.level_max) >= counts.size()) corrupt("index.json: tile level beyond the levels");
    if (e.level_min == e.level_max) counts[size_t(e.level_min)] += e.points;
    total += e.points;
    if (total > ix.point_count) corrupt("index.json: tiles hold more than point_count points");
  }
  if (total != ix.point_count) corrupt("index.json: tiles do not hold point_count points");
  for (size_t l = 0; l < counts.size(); ++l) {
    if (counts[l] > ix.level_counts[l]) corrupt("index.json: level_counts do not match the tiles");
  }
}

}  // namespace

bool is_valid_tile_id(std::string_view id) {
  if (id == "root") return true;
  const size_t dash = id.find("-k");
  if (id.size() < 4 || id[0] != 'L' || dash == std::string_view::npos || dash < 2 || dash > 5)
    return false;
  int level = 0;
  for (size_t i = 1; i < dash; ++i) {
    if (id[i] < '0' || id[i] > '9' || (i == 1 && id[i] == '0' && dash > 2)) return false;
    level = level * 10 + (id[i] - '0');
  }
  const std::string_view path = id.substr(dash + 2);
  return level <= kMaxTileLevel && path.size() <= 64 &&
         path.find_first_not_of("01") == std::string_view::npos;
}

DecodedTile decode_tile(std::span<const char> bytes) {
  std::unique_ptr<draco::PointCloud> pc = decode_tile_cloud(bytes);
  const draco::GeometryMetadata* md = pc->GetMetadata();
  if (!md) corrupt("Draco file has no metadata (not a tile)");
  if (need_string(*md, "format") != kTileFormatName) corrupt("Draco file is not a stipple tile");
  const int version = need_int(*md, "version");
  if (version != kTileFormatVersion) corrupt("unsupported tile format version");
  DecodedTile d;
  d.id = need_string(*md, "tile");
  if (!is_valid_tile_id(d.id)) corrupt("invalid tile id in metadata");
  d.position_error = need_double(*md, "position_error");
  d.radius_error = need_double(*md, "radius_error");
  const draco::PointAttribute* att[kTileAttributeCount];
  for (int a = 0; a < kTileAttributeCount; ++a) {
    att[a] = pc->GetAttributeByUniqueId(uint32_t(a));
    const AttributeSpec& s = kTileAttributes[a];
    const draco::AttributeMetadata* am = md->GetAttributeMetadataByUniqueId(a);
    std::string name;
    if (!att[a] || att[a]->attribute_type() != s.type || att[a]->data_type() != s.data_type ||
        att[a]->num_components() != s.components || !am || !am->GetEntryString("name", &name) ||
        name != s.name)
      corrupt(std::string("tile attribute ") + std::to_string(a) + " is not '" + s.name + "'");
  }
  const size_t n = pc->num_points();
  if (need_int(*md, "point_count") != int64_t(n)) corrupt("tile point_count does not match");
  for (int a = 0; a < kTileAttributeCount; ++a)
    if (att[a]->size() < n) corrupt("tile attribute has too few values");
  PointHierarchy& h = d.points;
  h.resize(n);
  for (size_t i = 0; i < n; ++i) {
    const draco::PointIndex pi{static_cast<uint32_t>(i)};
    att[0]->GetMappedValue(pi, h.position[i].data());
    att[1]->GetMappedValue(pi, h.normal[i].data());
    att[2]->GetMappedValue(pi, &h.radius[i]);
    att[3]->GetMappedValue(pi, &h.level[i]);
  }
  h.face.clear();
  h.uv.clear();
  PointHierarchy check = h;
  check.face.assign(n, 0);
  check.uv.assign(n, {0.f, 0.f});
  const std::string problem = find_hierarchy_problem(check, /*check_order=*/false);
  if (!problem.empty()) corrupt("not a valid tile: " + problem);
  const int lmin = need_int(*md, "level_min"), lmax = need_int(*md, "level_max");
  for (int32_t l : h.level)
    if (l < lmin || l > lmax) corrupt("tile level outside its level range");
  read_colour_attributes(*pc, *md, uint32_t(kTileAttributeCount), h);
  return d;
}

std::string tile_index_json(const TileIndex& ix) {
  json tiles = json::array();
  for (const TileEntry& e : ix.tiles) {
    tiles.push_back({{"id", e.id},
                     {"file", e.file()},
                     {"levels", {e.level_min, e.level_max}},
                     {"points", e.points},
                     {"bbox_min", floats3(e.bbox_min)},
                     {"bbox_max", floats3(e.bbox_max)},
                     {"radius", {short_decimal(e.radius_min), short_decimal(e.radius_max)}},
                     {"position_error", e.position_error},
                     {"radius_error", e.radius_error},
                     {"bytes", e.bytes},
                     {"sha256", e.sha256}});
  }
  const json j = {{"format", kTileIndexFormatName},         {"version", kTileFormatVersion},
                  {"point_count", ix.point_count},          {"level_counts", ix.level_counts},
                  {"root_points", ix.root_points},          {"tile_points", ix.tile_points},
                  {"surface_area", ix.info.surface_area},   {"bbox_min", floats3(ix.info.bbox_min)},
                  {"bbox_max", floats3(ix.info.bbox_max)},  {"seed", std::to_string(ix.info.seed)},
                  {"normal_error_deg", ix.normal_error_deg}};
  // Compact, one line per tile, "tiles" last (index.json is on the path to the first stipple:
  // ~1,500 tiles at 10M points).
  std::string text = j.dump();
  text.back() = ',';
  text += "\"tiles\":[";
  for (size_t t = 0; t < tiles.size(); ++t) text += (t ? ",\n" : "\n") + tiles[t].dump();
  return text + "\n]}\n";
}

TileIndex parse_tile_index(std::string_view text) {
  const json j = json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded() || !j.is_object()) corrupt("index.json is not a JSON object");
  if (need_text(j, "format") != kTileIndexFormatName) corrupt("not a stipple tile index");
  // Version 1 (the first slice's, no cut parameters) is refused: `stipple tiles DIR` rewrites it.
  if (need_int(j, "version", 1, INT32_MAX) != kTileFormatVersion)
    corrupt("unsupported tile index version (rewrite the tiles with `stipple tiles DIR`)");
  TileIndex ix;
  ix.point_count = need_int(j, "point_count", 1, INT32_MAX);
  ix.level_counts = need_ints(j, "level_counts", 0, ix.point_count, size_t(kMaxTileLevel) + 1);
  ix.root_points = need_int(j, "root_points", 1, kMaxTilePoints);
  ix.tile_points = need_int(j, "tile_points", 1, kMaxTilePoints);
  int64_t sum = 0;
  for (int64_t c : ix.level_counts) sum += c;
  if (sum != ix.point_count) corrupt("index.json: level_counts do not sum to point_count");
  ix.info.surface_area = need_number(j, "surface_area");
  ix.info.bbox_min = need3(j, "bbox_min");
  ix.info.bbox_max = need3(j, "bbox_max");
  ix.normal_error_deg = need_number(j, "normal_error_deg");
  const json& tiles = j.contains("tiles") ? j["tiles"] : json();
  if (!tiles.is_array() || tiles.size() > size_t(ix.point_count))
    corrupt("index.json: 'tiles' is not a list of at most point_count tiles");
  for (const json& t : tiles) ix.tiles.push_back(parse_entry(t, ix.point_count));
  check_index(ix);
  return ix;
}

TileSet read_tiles(const fs::path& dir) {
  const std::vector<char> text = read_whole_file(dir / "index.json", uint64_t{1} << 30);
  TileSet out;
  try {
    out.index = parse_tile_index(std::string_view(text.data(), text.size()));
  } catch (const InvalidInput& e) {
    throw InvalidInput((dir / "index.json").string() + ": " + e.what());
  }
  for (const TileEntry& e : out.index.tiles) {
    const fs::path path = dir / e.file();
    const std::vector<char> bytes = read_whole_file(path, uint64_t{1} << 30);
    auto fail = [&](const std::string& what) { throw InvalidInput(path.string() + ": " + what); };
    if (bytes.size() != e.bytes) fail("size differs from index.json");
    if (queue::sha256_hex(std::string_view(bytes.data(), bytes.size())) != e.sha256)
      fail("sha256 differs from index.json");
    try {
      out.tiles.push_back(decode_tile(bytes));
    } catch (const InvalidInput& x) {
      fail(x.what());
    }
    const DecodedTile& d = out.tiles.back();
    if (d.id != e.id || int64_t(d.points.size()) != e.points) fail("tile differs from index.json");
    for (int32_t l : d.points.level)
      if (l < e.level_min || l > e.level_max) fail("point level outside the tile's levels");
  }
  return out;
}

PointHierarchy merge_tiles(const TileSet& tiles, const PointHierarchy& h) {
  const TileIndex& ix = tiles.index;
  if (int64_t(h.size()) != ix.point_count) corrupt("tiles: the hierarchy has another point count");
  TileParams p;
  p.root_points = ix.root_points;
  p.tile_points = ix.tile_points;
  const std::vector<TileCut> cuts = cut_tiles(h, p);
  if (cuts.size() != tiles.tiles.size()) corrupt("tiles: not the cut of this hierarchy");
  PointHierarchy out;
  out.resize(h.size());
  for (size_t t = 0; t < cuts.size(); ++t) {
    const DecodedTile& d = tiles.tiles[t];
    if (cuts[t].id != d.id || cuts[t].points.size() != d.points.size())
      corrupt("tiles: tile " + d.id + " is not the cut of this hierarchy");
    if (!d.points.albedo.empty() && out.albedo.empty()) out.albedo.resize(out.size());
    if (!d.points.colour.empty() && out.colour.empty()) out.colour.resize(out.size());
    for (size_t k = 0; k < d.points.size(); ++k) {
      const size_t i = cuts[t].points[k];
      out.position[i] = d.points.position[k];
      out.normal[i] = d.points.normal[k];
      out.radius[i] = d.points.radius[k];
      out.level[i] = d.points.level[k];
      if (!d.points.albedo.empty()) out.albedo[i] = d.points.albedo[k];
      if (!d.points.colour.empty()) out.colour[i] = d.points.colour[k];
    }
  }
  return out;
}

}  // namespace stipple
