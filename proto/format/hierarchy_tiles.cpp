// Writing tiles/: the partition along a kd-tree and the Draco encoding of each tile
// (proto/hierarchy-format.md, "Tiles").
#include "format/hierarchy_tiles.h"

#include <algorithm>
#include <cmath>
#include <memory>
#include <system_error>

#include <draco/compression/expert_encode.h>
#include <draco/metadata/geometry_metadata.h>
#include <draco/point_cloud/point_cloud_builder.h>

#include "errors/errors.h"
#include "format/draco_codec.h"
#include "format/file_io.h"
#include "format/hierarchy_common.h"
#include "format/hierarchy_tiles_internal.h"
#include "queue/content_hash.h"

namespace stipple {
namespace {

namespace fs = std::filesystem;
using namespace draco_codec;

// Length of the root prefix: whole coarsest levels while they fit in root_points.
size_t root_length(const std::vector<int64_t>& counts, int64_t root_points) {
  int64_t total = 0;
  for (size_t l = counts.size(); l-- > 0;) {
    if (total + counts[l] > root_points) break;
    total += counts[l];
  }
  if (total == 0) total = root_points;
  return size_t(total);
}

// Splits `idx` (ascending) at the median of the longest axis of its bounding box; both halves
// stay ascending. Ties on the coordinate go by index, so the split is a total order.
void split_median(const PointHierarchy& h, const std::vector<uint32_t>& idx,
                  std::vector<uint32_t>& lo, std::vector<uint32_t>& hi) {
  std::array<float, 3> mn = h.position[idx[0]], mx = mn;
  for (uint32_t i : idx) {
    for (int k = 0; k < 3; ++k) {
      mn[k] = std::min(mn[k], h.position[i][k]);
      mx[k] = std::max(mx[k], h.position[i][k]);
    }
  }
  int axis = 0;
  for (int k = 1; k < 3; ++k)
    if (mx[k] - mn[k] > mx[axis] - mn[axis]) axis = k;
  auto less = [&](uint32_t a, uint32_t b) {
    const float pa = h.position[a][axis], pb = h.position[b][axis];
    return pa < pb || (pa == pb && a < b);
  };
  std::vector<uint32_t> sorted = idx;
  const size_t half = sorted.size() / 2;
  std::nth_element(sorted.begin(), sorted.begin() + std::ptrdiff_t(half), sorted.end(), less);
  const uint32_t pivot = sorted[half];
  lo.clear();
  hi.clear();
  for (uint32_t i : idx) (less(i, pivot) ? lo : hi).push_back(i);
}

// The kd-tree walk: at each node the levels with at most tile_points points there become tiles,
// the other points are split further.
void cut_node(const PointHierarchy& h, const std::vector<uint32_t>& idx, const std::string& path,
              int64_t tile_points, std::vector<TileCut>& out) {
  std::vector<int64_t> count(size_t(kMaxTileLevel) + 1, 0);
  for (uint32_t i : idx) ++count[size_t(h.level[i])];
  std::vector<uint32_t> rest;
  std::vector<std::vector<uint32_t>> by_level(count.size());
  for (uint32_t i : idx) {
    const auto l = size_t(h.level[i]);
    (count[l] <= tile_points ? by_level[l] : rest).push_back(i);
  }
  for (size_t l = by_level.size(); l-- > 0;) {
    if (by_level[l].empty()) continue;
    // Appended piecewise: GCC 12 warns falsely (-Wrestrict) on "L" + s + "-k" + path.
    std::string id(1, 'L');
    id.append(std::to_string(l)).append("-k").append(path);
    out.push_back({std::move(id), std::move(by_level[l])});
  }
  if (rest.empty()) return;
  std::vector<uint32_t> lo, hi;
  split_median(h, rest, lo, hi);
  rest = {};
  std::string child = path;
  child.push_back('0');
  cut_node(h, lo, child, tile_points, out);
  child.back() = '1';
  cut_node(h, hi, child, tile_points, out);
}

// Smallest quantization bits with range / (2 (2^q - 1)) <= err, in [2, 24].
int bits_for(double range, double err) {
  for (int q = 2; q < 24; ++q) {
    if (range / (2.0 * (std::ldexp(1.0, q) - 1.0)) <= err) return q;
  }
  return 24;
}

double quantization_error(double range, int q) {
  return range / (2.0 * (std::ldexp(1.0, q) - 1.0));
}

std::unique_ptr<draco::PointCloud> tile_cloud(const PointHierarchy& h, const TileCut& cut,
                                              const TileEntry& e, int ids[]) {
  const size_t n = cut.points.size();
  std::vector<std::array<float, 3>> pos(n), nor(n);
  std::vector<float> rad(n);
  std::vector<int32_t> lev(n);
  std::vector<uint8_t> alb(h.albedo.empty() ? 0 : n);
  std::vector<std::array<uint8_t, 3>> col(h.colour.empty() ? 0 : n);
  for (size_t j = 0; j < n; ++j) {
    const uint32_t i = cut.points[j];
    pos[j] = h.position[i];
    nor[j] = h.normal[i];
    rad[j] = h.radius[i];
    lev[j] = h.level[i];
    if (!alb.empty()) alb[j] = h.albedo[i];
    if (!col.empty()) col[j] = h.colour[i];
  }
  draco::PointCloudBuilder b;
  b.Start(static_cast<draco::PointIndex::ValueType>(n));
  const void* data[kTileAttributeCount] = {pos.data(), nor.data(), rad.data(), lev.data()};
  for (int a = 0; a < kTileAttributeCount; ++a) {
    ids[a] =
        b.AddAttribute(kTileAttributes[a].type, static_cast<int8_t>(kTileAttributes[a].components),
                       kTileAttributes[a].data_type);
    b.SetAttributeValuesForAllPoints(ids[a], data[a], 0);
  }
  std::vector<std::pair<const char*, int>> extra;
  if (!alb.empty()) extra.emplace_back("albedo", 1);
  if (!col.empty()) extra.emplace_back("colour", 3);
  for (size_t x = 0; x < extra.size(); ++x) {
    ids[kTileAttributeCount + x] = b.AddAttribute(
        draco::GeometryAttribute::GENERIC, static_cast<int8_t>(extra[x].second), draco::DT_UINT8);
    const void* d = extra[x].second == 1 ? static_cast<const void*>(alb.data()) : col.data();
    b.SetAttributeValuesForAllPoints(ids[kTileAttributeCount + x], d, 0);
  }
  std::unique_ptr<draco::PointCloud> pc = b.Finalize(/*deduplicate_points=*/false);
  if (!pc) throw Internal("Draco could not build tile " + e.id);
  const int total = kTileAttributeCount + int(extra.size());
  for (int a = 0; a < total; ++a) pc->attribute(ids[a])->set_unique_id(uint32_t(a));
  auto md = std::make_unique<draco::GeometryMetadata>();
  md->AddEntryString("format", kTileFormatName);
  md->AddEntryInt("version", kTileFormatVersion);
  md->AddEntryString("tile", e.id);
  md->AddEntryInt("point_count", int32_t(n));
  md->AddEntryInt("level_min", e.level_min);
  md->AddEntryInt("level_max", e.level_max);
  md->AddEntryDouble("position_error", e.position_error);
  md->AddEntryDouble("radius_error", e.radius_error);
  pc->AddMetadata(std::move(md));
  for (int a = 0; a < total; ++a) {
    auto am = std::make_unique<draco::AttributeMetadata>();
    am->AddEntryString("name", a < kTileAttributeCount
                                   ? kTileAttributes[a].name
                                   : extra[size_t(a - kTileAttributeCount)].first);
    pc->AddAttributeMetadata(ids[a], std::move(am));
  }
  return pc;
}

// The index entry (bounds, errors) and the bytes of one tile.
TileFile encode_tile(const PointHierarchy& h, const TileCut& cut, const TileParams& p,
                     TileEntry& e) {
  e.id = cut.id;
  e.points = int64_t(cut.points.size());
  e.level_min = h.level[cut.points.back()];
  e.level_max = h.level[cut.points.front()];
  e.radius_max = h.radius[cut.points.front()];
  e.radius_min = h.radius[cut.points.back()];
  e.bbox_min = e.bbox_max = h.position[cut.points.front()];
  for (uint32_t i : cut.points) {
    for (int k = 0; k < 3; ++k) {
      e.bbox_min[k] = std::min(e.bbox_min[k], h.position[i][k]);
      e.bbox_max[k] = std::max(e.bbox_max[k], h.position[i][k]);
    }
  }
  double range = 0;
  for (int k = 0; k < 3; ++k) range = std::max(range, double(e.bbox_max[k]) - e.bbox_min[k]);
  const int qp = bits_for(range, p.position_error * e.radius_min);
  e.position_error = short_bound(quantization_error(range, qp) + kFloatSlack * (range + 1e-30));
  const double rrange = double(e.radius_max) - e.radius_min;
  const int qr = bits_for(rrange, p.radius_error * e.radius_min);
  e.radius_error = short_bound(quantization_error(rrange, qr) + kFloatSlack * e.radius_max);

  int ids[kTileAttributeCount + 2];
  std::unique_ptr<draco::PointCloud> pc = tile_cloud(h, cut, e, ids);
  draco::ExpertEncoder enc(*pc);
  enc.SetEncodingMethod(draco::POINT_CLOUD_SEQUENTIAL_ENCODING);
  enc.SetSpeedOptions(0, 0);
  enc.SetAttributeQuantization(ids[0], qp);
  enc.SetAttributeQuantization(ids[1], p.normal_bits);
  if (rrange > 0) enc.SetAttributeQuantization(ids[2], qr);
  draco::EncoderBuffer out;
  const draco::Status st = enc.EncodeToBuffer(&out);
  if (!st.ok()) throw Internal("Draco cannot encode tile " + e.id + ": " + st.error_msg_string());
  TileFile f{e.file(), to_bytes(out)};
  e.bytes = f.bytes.size();
  e.sha256 = queue::sha256_hex(std::string_view(f.bytes.data(), f.bytes.size()));
  return f;
}

bool tile_before(const TileCut& a, const TileCut& b, const PointHierarchy& h) {
  if (a.id == "root" || b.id == "root") return a.id == "root" && b.id != "root";
  const int la = h.level[a.points[0]], lb = h.level[b.points[0]];
  if (la != lb) return la > lb;
  return a.id < b.id;
}

}  // namespace

std::vector<TileCut> cut_tiles(const PointHierarchy& h, const TileParams& p) {
  check_hierarchy_arrays(h);
  const std::string problem = find_hierarchy_problem(h, /*check_order=*/true);
  if (!problem.empty()) throw Internal("cannot cut tiles: " + problem);
  if (h.size() == 0 || h.size() > size_t(INT32_MAX)) {
    throw Internal("cannot cut tiles: the hierarchy is empty or too large");
  }
  const std::vector<int64_t> counts = count_levels(h);
  if (counts.size() > size_t(kMaxTileLevel) + 1) throw Internal("cannot cut tiles: level");
  std::vector<TileCut> cuts;
  const size_t root = std::min(h.size(), root_length(counts, p.root_points));
  TileCut r{"root", {}};
  for (size_t i = 0; i < root; ++i) r.points.push_back(uint32_t(i));
  cuts.push_back(std::move(r));
  std::vector<uint32_t> rest;
  for (size_t i = root; i < h.size(); ++i) rest.push_back(uint32_t(i));
  cut_node(h, rest, "", p.tile_points, cuts);
  std::sort(cuts.begin(), cuts.end(),
            [&](const TileCut& a, const TileCut& b) { return tile_before(a, b, h); });
  return cuts;
}

TileSetResult build_tiles(const PointHierarchy& h, const HierarchyInfo& info, const TileParams& p) {
  if (p.root_points < 1 || p.root_points > kMaxTilePoints || p.tile_points < 1 ||
      p.tile_points > kMaxTilePoints) {
    throw InvalidInput("tile and root point counts must be in [1, " +
                       std::to_string(kMaxTilePoints) + "]");
  }
  if (!(p.position_error > 0 && p.position_error <= 1) ||
      !(p.radius_error > 0 && p.radius_error <= 1)) {
    throw InvalidInput("tile position_error and radius_error must be in (0, 1]");
  }
  check_bits("normal_bits", p.normal_bits);
  const std::vector<TileCut> cuts = cut_tiles(h, p);
  TileSetResult out;
  out.index.point_count = int64_t(h.size());
  out.index.root_points = p.root_points;
  out.index.tile_points = p.tile_points;
  out.index.level_counts = count_levels(h);
  out.index.info = info;
  out.index.info.level_counts.clear();
  out.index.normal_error_deg = normal_error_bound_deg(p.normal_bits);
  for (const TileCut& c : cuts) {
    TileEntry e;
    out.files.push_back(encode_tile(h, c, p, e));
    out.index.tiles.push_back(std::move(e));
  }
  out.index_json = tile_index_json(out.index);
  return out;
}

void write_tiles(const TileSetResult& tiles, const fs::path& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw Internal(dir.string() + ": cannot create: " + ec.message());
  std::vector<std::string> keep;
  for (const TileFile& f : tiles.files) {
    write_file_atomically(dir / f.name, f.bytes);
    keep.push_back(f.name);
  }
  write_file_atomically(dir / "index.json",
                        std::span<const char>(tiles.index_json.data(), tiles.index_json.size()));
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    const std::string name = entry.path().filename().string();
    if (name.ends_with(".drc") && std::find(keep.begin(), keep.end(), name) == keep.end())
      fs::remove(entry.path(), ec);
  }
}

}  // namespace stipple
