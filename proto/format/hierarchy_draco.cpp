#include "format/hierarchy_draco.h"

#include <charconv>
#include <limits>
#include <memory>
#include <new>
#include <string_view>

#include <draco/compression/decode.h>
#include <draco/compression/expert_encode.h>
#include <draco/metadata/geometry_metadata.h>
#include <draco/point_cloud/point_cloud.h>
#include <draco/point_cloud/point_cloud_builder.h>

#include "errors/errors.h"
#include "format/draco_codec.h"
#include "format/hierarchy_common.h"

namespace stipple {
namespace {

using namespace draco_codec;

// Attribute layout of hierarchy.drc; the index is the unique id.
constexpr int kPosition = 0, kNormal = 1, kRadius = 2, kLevel = 3, kFace = 4, kUv = 5;
constexpr int kAttributeCount = 6;
const AttributeSpec kAttributes[kAttributeCount] = {
    {draco::GeometryAttribute::POSITION, draco::DT_FLOAT32, 3, "position"},
    {draco::GeometryAttribute::NORMAL, draco::DT_FLOAT32, 3, "normal"},
    {draco::GeometryAttribute::GENERIC, draco::DT_FLOAT32, 1, "radius"},
    {draco::GeometryAttribute::GENERIC, draco::DT_INT32, 1, "level"},
    {draco::GeometryAttribute::GENERIC, draco::DT_INT32, 1, "face"},
    {draco::GeometryAttribute::GENERIC, draco::DT_FLOAT32, 2, "uv"},
};
// Attributes after the six above are optional (proto/hierarchy-format.md): named by their metadata,
// unknown names ignored by this reader.
constexpr int kMaxOptionalAttributes = 8;

// ---- Optional colour attributes (issue 11): `albedo` uint8 x1, `colour` uint8 x3 --------------

struct OptionalAttribute {
  const char* name;
  int components;
  const void* data;
};

// The optional attributes `h` carries, in the order they get unique ids 6, 7, ...
std::vector<OptionalAttribute> colour_attributes(const PointHierarchy& h) {
  std::vector<OptionalAttribute> out;
  if (!h.albedo.empty()) out.push_back({"albedo", 1, h.albedo.data()});
  if (!h.colour.empty()) out.push_back({"colour", 3, h.colour.data()});
  return out;
}

void precheck_point_cloud(std::span<const char> bytes) {
  ByteReader r(bytes);
  read_draco_header(r, 0);
  const int32_t n = r.fixed<int32_t>("point count");
  if (n < 0) corrupt("negative Draco point count");
  read_attribute_header(r, kAttributes, kMaxOptionalAttributes);
  // radius is stored raw (4 bytes a point) in every hierarchy.drc, which bounds the count.
  if (static_cast<uint64_t>(n) > r.remaining() / 4) {
    corrupt("truncated Draco data: " + std::to_string(n) + " points do not fit in " +
            std::to_string(r.remaining()) + " bytes");
  }
}

std::unique_ptr<draco::PointCloud> decode_point_cloud(std::span<const char> bytes) {
  precheck_point_cloud(bytes);
  return decode_point_cloud_checked(bytes);
}

// The geometry metadata of hierarchy.drc (proto/hierarchy-format.md).
std::unique_ptr<draco::GeometryMetadata> geometry_metadata(const HierarchyInfo& info,
                                                           const std::vector<int64_t>& counts,
                                                           size_t n, bool lossless) {
  auto md = std::make_unique<draco::GeometryMetadata>();
  md->AddEntryString("format", std::string(kHierarchyFormatName));
  md->AddEntryInt("version", kHierarchyFormatVersion);
  md->AddEntryInt("point_count", static_cast<int32_t>(n));
  md->AddEntryIntArray("level_counts", std::vector<int32_t>(counts.begin(), counts.end()));
  md->AddEntryDouble("surface_area", info.surface_area);
  // Scalar entries: draco3d's JavaScript MetadataQuerier has no double-array getter.
  for (int k = 0; k < 3; ++k) {
    md->AddEntryDouble(std::string("bbox_min_") + "xyz"[k], info.bbox_min[k]);
    md->AddEntryDouble(std::string("bbox_max_") + "xyz"[k], info.bbox_max[k]);
  }
  // Draco refuses empty values; "{}" stands for "no options".
  md->AddEntryString("options_json", info.options_json.empty() ? "{}" : info.options_json);
  md->AddEntryString("seed", std::to_string(info.seed));
  md->AddEntryInt("lossless", lossless ? 1 : 0);
  return md;
}

}  // namespace

// ---- hierarchy.drc -----------------------------------------------------------------------------

std::vector<char> encode_hierarchy_drc(const PointHierarchy& h, const HierarchyInfo& info,
                                       const DracoParams& p) {
  check_bits("position_bits", p.position_bits);
  check_bits("normal_bits", p.normal_bits);
  check_bits("uv_bits", p.uv_bits);
  check_hierarchy_arrays(h);
  const std::string problem = find_hierarchy_problem(h, /*check_order=*/true);
  if (!problem.empty()) throw Internal("cannot encode hierarchy.drc: " + problem);
  const size_t n = h.size();
  // Draco 1.5 writes empty point clouds that it cannot decode.
  if (n == 0) throw Internal("cannot encode hierarchy.drc: the hierarchy is empty");
  if (n > static_cast<size_t>(std::numeric_limits<int32_t>::max())) {
    throw Internal("cannot encode hierarchy.drc: too many points");
  }
  const std::vector<int64_t> counts = count_levels(h);
  if (!info.level_counts.empty() && trim_level_counts(info.level_counts) != counts) {
    throw Internal("cannot encode hierarchy.drc: HierarchyInfo.level_counts does not match");
  }

  draco::PointCloudBuilder builder;
  builder.Start(static_cast<draco::PointIndex::ValueType>(n));
  int ids[kAttributeCount];
  for (int a = 0; a < kAttributeCount; ++a) {
    ids[a] =
        builder.AddAttribute(kAttributes[a].type, static_cast<int8_t>(kAttributes[a].components),
                             kAttributes[a].data_type);
  }
  builder.SetAttributeValuesForAllPoints(ids[kPosition], h.position.data(), 0);
  builder.SetAttributeValuesForAllPoints(ids[kNormal], h.normal.data(), 0);
  builder.SetAttributeValuesForAllPoints(ids[kRadius], h.radius.data(), 0);
  builder.SetAttributeValuesForAllPoints(ids[kLevel], h.level.data(), 0);
  builder.SetAttributeValuesForAllPoints(ids[kFace], h.face.data(), 0);
  builder.SetAttributeValuesForAllPoints(ids[kUv], h.uv.data(), 0);
  const std::vector<OptionalAttribute> extra = colour_attributes(h);
  std::vector<int> extra_ids;
  for (const OptionalAttribute& o : extra) {
    extra_ids.push_back(builder.AddAttribute(draco::GeometryAttribute::GENERIC,
                                             static_cast<int8_t>(o.components), draco::DT_UINT8));
    builder.SetAttributeValuesForAllPoints(extra_ids.back(), o.data, 0);
  }
  std::unique_ptr<draco::PointCloud> pc = builder.Finalize(/*deduplicate_points=*/false);
  if (!pc) throw Internal("Draco could not build the point cloud");
  for (int a = 0; a < kAttributeCount; ++a) pc->attribute(ids[a])->set_unique_id(a);
  for (size_t e = 0; e < extra.size(); ++e)
    pc->attribute(extra_ids[e])->set_unique_id(static_cast<uint32_t>(kAttributeCount + e));

  // Geometry metadata first: AddAttributeMetadata creates an empty one otherwise, and a later
  // AddMetadata would replace it, losing the attribute names.
  pc->AddMetadata(geometry_metadata(info, counts, n, p.lossless));
  for (int a = 0; a < kAttributeCount; ++a) {
    auto am = std::make_unique<draco::AttributeMetadata>();
    am->AddEntryString("name", kAttributes[a].name);
    pc->AddAttributeMetadata(ids[a], std::move(am));
  }
  for (size_t e = 0; e < extra.size(); ++e) {
    auto am = std::make_unique<draco::AttributeMetadata>();
    am->AddEntryString("name", extra[e].name);
    pc->AddAttributeMetadata(extra_ids[e], std::move(am));
  }

  draco::ExpertEncoder encoder(*pc);
  encoder.SetEncodingMethod(draco::POINT_CLOUD_SEQUENTIAL_ENCODING);
  // Speed 0: best entropy coding; the sequential decoder's speed hardly depends on it.
  encoder.SetSpeedOptions(0, 0);
  if (!p.lossless) {
    encoder.SetAttributeQuantization(ids[kPosition], p.position_bits);
    encoder.SetAttributeQuantization(ids[kNormal], p.normal_bits);
    encoder.SetAttributeQuantization(ids[kUv], p.uv_bits);
  }
  draco::EncoderBuffer out;
  const draco::Status status = encoder.EncodeToBuffer(&out);
  if (!status.ok()) {
    throw Internal("Draco cannot encode hierarchy.drc: " + status.error_msg_string());
  }
  return to_bytes(out);
}

DecodedHierarchy decode_hierarchy_drc(std::span<const char> bytes) {
  std::unique_ptr<draco::PointCloud> pc = decode_point_cloud(bytes);
  const draco::GeometryMetadata* md = pc->GetMetadata();
  if (!md) corrupt("Draco file has no metadata (not a hierarchy.drc)");

  DecodedHierarchy d;
  d.format = need_string(*md, "format");
  if (d.format != kHierarchyFormatName) corrupt("Draco file is not a stipple hierarchy");
  d.version = need_int(*md, "version");
  if (d.version < 1 || d.version > kHierarchyFormatVersion) {
    corrupt("unsupported hierarchy format version " + std::to_string(d.version));
  }

  // Attributes by unique id, each checked against the layout and its metadata name.
  const draco::PointAttribute* att[kAttributeCount];
  for (int a = 0; a < kAttributeCount; ++a) {
    att[a] = pc->GetAttributeByUniqueId(static_cast<uint32_t>(a));
    const AttributeSpec& s = kAttributes[a];
    if (!att[a] || att[a]->attribute_type() != s.type || att[a]->data_type() != s.data_type ||
        att[a]->num_components() != s.components) {
      corrupt(std::string("Draco attribute ") + std::to_string(a) + " is not '" + s.name + "'");
    }
    const draco::AttributeMetadata* am = md->GetAttributeMetadataByUniqueId(a);
    std::string name;
    if (!am || !am->GetEntryString("name", &name) || name != s.name) {
      corrupt(std::string("Draco attribute ") + std::to_string(a) + " is not named '" + s.name +
              "'");
    }
  }

  const size_t n = pc->num_points();
  if (need_int(*md, "point_count") != static_cast<int64_t>(n)) {
    corrupt("metadata point_count does not match the points");
  }
  PointHierarchy& h = d.points;
  h.resize(n);
  for (int a = 0; a < kAttributeCount; ++a) {
    // Draco's sequential decoder maps point i to value i; check rather than trust.
    if (att[a]->size() < n) corrupt("Draco attribute has too few values");
  }
  for (size_t i = 0; i < n; ++i) {
    const draco::PointIndex pi(static_cast<uint32_t>(i));
    att[kPosition]->GetMappedValue(pi, h.position[i].data());
    att[kNormal]->GetMappedValue(pi, h.normal[i].data());
    att[kRadius]->GetMappedValue(pi, &h.radius[i]);
    att[kLevel]->GetMappedValue(pi, &h.level[i]);
    att[kFace]->GetMappedValue(pi, &h.face[i]);
    att[kUv]->GetMappedValue(pi, h.uv[i].data());
  }
  const std::string problem = find_hierarchy_problem(h, /*check_order=*/true);
  if (!problem.empty()) corrupt("not a valid hierarchy: " + problem);
  read_colour_attributes(*pc, *md, uint32_t(kAttributeCount), h);

  HierarchyInfo& info = d.info;
  std::vector<int32_t> counts;
  if (!md->GetEntryIntArray("level_counts", &counts)) corrupt("missing metadata 'level_counts'");
  info.level_counts.assign(counts.begin(), counts.end());
  if (trim_level_counts(info.level_counts) != count_levels(h)) {
    corrupt("metadata level_counts does not match the points");
  }
  info.surface_area = need_double(*md, "surface_area");
  for (int k = 0; k < 3; ++k) {
    const std::string axis(1, "xyz"[k]);
    info.bbox_min[k] = static_cast<float>(need_double(*md, ("bbox_min_" + axis).c_str()));
    info.bbox_max[k] = static_cast<float>(need_double(*md, ("bbox_max_" + axis).c_str()));
  }
  info.options_json = need_string(*md, "options_json");
  const std::string seed = need_string(*md, "seed");
  auto r = std::from_chars(seed.data(), seed.data() + seed.size(), info.seed);
  if (r.ec != std::errc() || r.ptr != seed.data() + seed.size())
    corrupt("malformed metadata 'seed'");
  int32_t lossless = 0;
  md->GetEntryInt("lossless", &lossless);  // optional
  d.lossless = lossless != 0;
  return d;
}

std::vector<AttributeBytes> measure_hierarchy_drc(const PointHierarchy& h, const DracoParams& p) {
  check_hierarchy_arrays(h);
  const size_t n = h.size();
  if (n == 0) return {};
  const void* data[kAttributeCount] = {h.position.data(), h.normal.data(), h.radius.data(),
                                       h.level.data(),    h.face.data(),   h.uv.data()};
  const int bits[kAttributeCount] = {p.position_bits, p.normal_bits, 0, 0, 0, p.uv_bits};
  auto encoded_size = [&](int a) {
    draco::PointCloudBuilder builder;
    builder.Start(static_cast<draco::PointIndex::ValueType>(n));
    const int id =
        builder.AddAttribute(kAttributes[a].type, static_cast<int8_t>(kAttributes[a].components),
                             kAttributes[a].data_type);
    builder.SetAttributeValuesForAllPoints(id, data[a], 0);
    auto pc = builder.Finalize(false);
    draco::ExpertEncoder encoder(*pc);
    encoder.SetEncodingMethod(draco::POINT_CLOUD_SEQUENTIAL_ENCODING);
    encoder.SetSpeedOptions(0, 0);
    if (!p.lossless && bits[a] > 0) encoder.SetAttributeQuantization(id, bits[a]);
    draco::EncoderBuffer out;
    if (!encoder.EncodeToBuffer(&out).ok()) throw Internal("Draco cannot encode an attribute");
    return out.size();
  };
  std::vector<AttributeBytes> result;
  result.reserve(kAttributeCount);
  for (int a = 0; a < kAttributeCount; ++a)
    result.push_back({kAttributes[a].name, encoded_size(a)});
  for (const OptionalAttribute& o : colour_attributes(h)) {
    draco::PointCloudBuilder builder;
    builder.Start(static_cast<draco::PointIndex::ValueType>(n));
    const int id = builder.AddAttribute(draco::GeometryAttribute::GENERIC,
                                        static_cast<int8_t>(o.components), draco::DT_UINT8);
    builder.SetAttributeValuesForAllPoints(id, o.data, 0);
    auto pc = builder.Finalize(false);
    draco::ExpertEncoder encoder(*pc);
    encoder.SetEncodingMethod(draco::POINT_CLOUD_SEQUENTIAL_ENCODING);
    encoder.SetSpeedOptions(0, 0);
    draco::EncoderBuffer out;
    if (!encoder.EncodeToBuffer(&out).ok()) throw Internal("Draco cannot encode an attribute");
    result.push_back({o.name, out.size()});
  }
  return result;
}
// ---- Files -------------------------------------------------------------------------------------

void write_hierarchy_drc(const PointHierarchy& h, const HierarchyInfo& info,
                         const std::filesystem::path& path, const DracoParams& p) {
  write_file_atomically(path, encode_hierarchy_drc(h, info, p));
}

DecodedHierarchy read_hierarchy_drc(const std::filesystem::path& path) {
  const std::vector<char> bytes = read_whole_file(path);
  try {
    return decode_hierarchy_drc(bytes);
  } catch (const InvalidInput& e) {
    throw InvalidInput(path.string() + ": " + e.what());
  }
}

}  // namespace stipple
