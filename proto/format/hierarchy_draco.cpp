#include "format/hierarchy_draco.h"

#include <unistd.h>

#include <array>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <memory>
#include <new>
#include <string_view>

#include <draco/compression/decode.h>
#include <draco/compression/expert_encode.h>
#include <draco/mesh/mesh.h>
#include <draco/metadata/geometry_metadata.h>
#include <draco/point_cloud/point_cloud.h>
#include <draco/point_cloud/point_cloud_builder.h>

#include "errors/errors.h"
#include "format/hierarchy_common.h"

namespace stipple {
namespace {

constexpr std::string_view kMeshFormatName = "stipple-mesh";
constexpr int kMeshFormatVersion = 1;

// Attribute layout of hierarchy.drc; the index is the unique id.
struct AttributeSpec {
  draco::GeometryAttribute::Type type;
  draco::DataType data_type;
  int components;
  const char* name;
};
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

void check_bits(const char* name, int bits) {
  if (bits < 2 || bits > 24) {
    throw InvalidInput(std::string("Draco ") + name + " must be in [2, 24], got " +
                       std::to_string(bits));
  }
}

std::vector<char> to_bytes(const draco::EncoderBuffer& buf) {
  return std::vector<char>(buf.data(), buf.data() + buf.size());
}

[[noreturn]] void corrupt(const std::string& problem) { throw InvalidInput(problem); }

// ---- Pre-parsing -------------------------------------------------------------------------------
// Draco trusts several counts in its input (metadata entry sizes, attribute and point counts) and
// allocates them before reading the data, so a corrupt file can ask for gigabytes. We walk the
// header, the metadata and the counts ourselves first, bounding every count by the bytes left,
// and only then hand the bytes to Draco.
class ByteReader {
 public:
  explicit ByteReader(std::span<const char> b) : b_(b) {}
  size_t remaining() const { return b_.size() - pos_; }
  void need(size_t n, const char* what) const {
    if (n > remaining()) corrupt(std::string("truncated Draco data (") + what + ")");
  }
  uint8_t u8(const char* what) {
    need(1, what);
    return static_cast<uint8_t>(b_[pos_++]);
  }
  template <typename T>
  T fixed(const char* what) {
    need(sizeof(T), what);
    T v;
    std::memcpy(&v, b_.data() + pos_, sizeof(T));
    pos_ += sizeof(T);
    return v;
  }
  // Draco's unsigned varint (little-endian base 128, at most 5 bytes for 32 bits).
  uint32_t varint(const char* what) {
    uint64_t v = 0;
    for (int i = 0; i < 5; ++i) {
      const uint8_t byte = u8(what);
      v |= static_cast<uint64_t>(byte & 0x7f) << (7 * i);
      if (!(byte & 0x80)) return static_cast<uint32_t>(v);
    }
    corrupt(std::string("malformed Draco varint (") + what + ")");
  }
  void skip(size_t n, const char* what) {
    need(n, what);
    pos_ += n;
  }

 private:
  std::span<const char> b_;
  size_t pos_ = 0;
};

struct DracoHeaderInfo {
  uint8_t encoder_type = 0;
  uint8_t encoder_method = 0;
};

DracoHeaderInfo read_draco_header(ByteReader& r, uint8_t expected_type) {
  char magic[5];
  for (char& c : magic) c = static_cast<char>(r.u8("header"));
  if (std::memcmp(magic, "DRACO", 5) != 0) corrupt("not a Draco file");
  const uint8_t major = r.u8("header");
  const uint8_t minor = r.u8("header");
  DracoHeaderInfo h;
  h.encoder_type = r.u8("header");
  h.encoder_method = r.u8("header");
  const uint16_t flags = r.fixed<uint16_t>("header");
  // Draco 1.5 writes 2.3 (point clouds) and 2.2 (meshes); the layouts read here exist since 2.2.
  if (major != 2 || minor < 2 || minor > 3) {
    corrupt("unsupported Draco bitstream version " + std::to_string(major) + "." +
            std::to_string(minor));
  }
  if (h.encoder_type != expected_type) {
    corrupt(expected_type == 0 ? "Draco file is a mesh, not a point cloud"
                               : "Draco file is a point cloud, not a mesh");
  }
  if (h.encoder_method != 0) corrupt("Draco file is not sequentially encoded");
  if (flags & 0x8000) {
    // Geometry metadata: attribute metadata list, then the geometry's own metadata.
    const uint32_t num_att = r.varint("metadata");
    if (num_att > r.remaining()) corrupt("corrupt Draco metadata (attribute count)");
    auto walk = [&r](auto& self, int depth) -> void {
      if (depth > 4) corrupt("corrupt Draco metadata (nesting)");
      const uint32_t entries = r.varint("metadata");
      if (entries > r.remaining()) corrupt("corrupt Draco metadata (entry count)");
      for (uint32_t i = 0; i < entries; ++i) {
        r.skip(r.u8("metadata name"), "metadata name");
        const uint32_t size = r.varint("metadata value size");
        if (size == 0) corrupt("corrupt Draco metadata (empty value)");
        r.skip(size, "metadata value");
      }
      const uint32_t subs = r.varint("metadata");
      if (subs > r.remaining()) corrupt("corrupt Draco metadata (sub-metadata count)");
      for (uint32_t i = 0; i < subs; ++i) {
        r.skip(r.u8("metadata name"), "metadata name");
        self(self, depth + 1);
      }
    };
    for (uint32_t i = 0; i < num_att; ++i) {
      r.varint("metadata");
      walk(walk, 1);
    }
    walk(walk, 0);
  }
  return h;
}

// The attribute-decoder header: one decoder with the expected attribute descriptors.
void read_attribute_header(ByteReader& r, std::span<const AttributeSpec> expected) {
  if (r.u8("attribute decoders") != 1) corrupt("unexpected number of Draco attribute decoders");
  const uint32_t n = r.varint("attribute count");
  if (n != expected.size()) corrupt("unexpected number of Draco attributes");
  for (uint32_t i = 0; i < n; ++i) {
    const uint8_t type = r.u8("attribute");
    const uint8_t data_type = r.u8("attribute");
    const uint8_t components = r.u8("attribute");
    r.u8("attribute");  // normalized
    const uint32_t unique_id = r.varint("attribute");
    const AttributeSpec& s = expected[i];
    if (type != s.type || data_type != s.data_type || components != s.components ||
        unique_id != i) {
      corrupt(std::string("Draco attribute ") + std::to_string(i) + " is not '" + s.name + "'");
    }
  }
}

void precheck_point_cloud(std::span<const char> bytes) {
  ByteReader r(bytes);
  read_draco_header(r, 0);
  const int32_t n = r.fixed<int32_t>("point count");
  if (n < 0) corrupt("negative Draco point count");
  read_attribute_header(r, kAttributes);
  // radius is stored raw (4 bytes a point) in every hierarchy.drc, which bounds the count.
  if (static_cast<uint64_t>(n) > r.remaining() / 4) {
    corrupt("truncated Draco data: " + std::to_string(n) + " points do not fit in " +
            std::to_string(r.remaining()) + " bytes");
  }
}

const AttributeSpec kMeshAttributes[1] = {
    {draco::GeometryAttribute::POSITION, draco::DT_FLOAT32, 3, "position"}};

void precheck_mesh(std::span<const char> bytes) {
  ByteReader r(bytes);
  read_draco_header(r, 1);
  const uint32_t faces = r.varint("face count");
  const uint32_t points = r.varint("vertex count");
  if (faces > r.remaining() / 3) corrupt("truncated Draco data (faces)");
  if (static_cast<uint64_t>(points) > 3ull * faces) corrupt("corrupt Draco mesh (vertex count)");
  if (r.u8("connectivity") != 1) corrupt("unsupported Draco mesh connectivity coding");
  // Raw indices, width chosen by the vertex count (see Draco's MeshSequentialDecoder).
  if (points < 256) {
    r.skip(3ull * faces, "faces");
  } else if (points < (1u << 16)) {
    r.skip(6ull * faces, "faces");
  } else if (points < (1u << 21)) {
    for (uint64_t i = 0; i < 3ull * faces; ++i) r.varint("faces");
  } else {
    r.skip(12ull * faces, "faces");
  }
  read_attribute_header(r, kMeshAttributes);
}

// ---- Metadata access ---------------------------------------------------------------------------
std::string need_string(const draco::Metadata& md, const char* key) {
  std::string v;
  if (!md.GetEntryString(key, &v)) corrupt(std::string("missing metadata '") + key + "'");
  return v;
}
int32_t need_int(const draco::Metadata& md, const char* key) {
  int32_t v = 0;
  if (!md.GetEntryInt(key, &v)) corrupt(std::string("missing metadata '") + key + "'");
  return v;
}
double need_double(const draco::Metadata& md, const char* key) {
  double v = 0;
  if (!md.GetEntryDouble(key, &v)) corrupt(std::string("missing metadata '") + key + "'");
  return v;
}

std::unique_ptr<draco::PointCloud> decode_point_cloud(std::span<const char> bytes) {
  precheck_point_cloud(bytes);
  draco::DecoderBuffer buf;
  buf.Init(bytes.data(), bytes.size());
  draco::Decoder decoder;
  try {
    auto result = decoder.DecodePointCloudFromBuffer(&buf);
    if (!result.ok()) corrupt("corrupt Draco data: " + result.status().error_msg_string());
    return std::move(result).value();
  } catch (const std::bad_alloc&) {
    corrupt("corrupt Draco data (allocation failed)");
  } catch (const std::length_error&) {
    corrupt("corrupt Draco data (bad length)");
  }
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
  std::unique_ptr<draco::PointCloud> pc = builder.Finalize(/*deduplicate_points=*/false);
  if (!pc) throw Internal("Draco could not build the point cloud");
  for (int a = 0; a < kAttributeCount; ++a) pc->attribute(ids[a])->set_unique_id(a);

  // Geometry metadata first: AddAttributeMetadata creates an empty one otherwise, and a later
  // AddMetadata would replace it, losing the attribute names.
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
  md->AddEntryInt("lossless", p.lossless ? 1 : 0);
  pc->AddMetadata(std::move(md));
  for (int a = 0; a < kAttributeCount; ++a) {
    auto am = std::make_unique<draco::AttributeMetadata>();
    am->AddEntryString("name", kAttributes[a].name);
    pc->AddAttributeMetadata(ids[a], std::move(am));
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
  return result;
}

// ---- mesh.drc ----------------------------------------------------------------------------------

std::vector<char> encode_mesh_drc(const TriangleMesh& m, const DracoParams& p) {
  check_bits("mesh_position_bits", p.mesh_position_bits);
  const size_t nv = m.positions.size();
  const size_t nf = m.triangles.size();
  if (nf == 0) throw Internal("cannot encode mesh.drc: the mesh has no faces");
  if (nf > static_cast<size_t>(std::numeric_limits<int32_t>::max())) {
    throw Internal("cannot encode mesh.drc: too many faces");
  }
  // Keep the used vertices in order; drop unused ones (usually none: then indices are unchanged).
  std::vector<uint32_t> remap(nv, UINT32_MAX);
  for (const auto& t : m.triangles) {
    for (uint32_t v : t) {
      if (v >= nv) throw Internal("cannot encode mesh.drc: vertex index out of range");
      remap[v] = 0;
    }
  }
  uint32_t used = 0;
  for (size_t v = 0; v < nv; ++v) {
    if (remap[v] == 0) remap[v] = used++;
  }
  draco::Mesh mesh;
  draco::GeometryAttribute ga;
  ga.Init(draco::GeometryAttribute::POSITION, nullptr, 3, draco::DT_FLOAT32, false, 12, 0);
  const int pos = mesh.AddAttribute(ga, /*identity_mapping=*/true, used);
  draco::PointAttribute* att = mesh.attribute(pos);
  att->set_unique_id(0);
  for (size_t v = 0; v < nv; ++v) {
    if (remap[v] == UINT32_MAX) continue;
    const auto& q = m.positions[v];
    if (!std::isfinite(q[0]) || !std::isfinite(q[1]) || !std::isfinite(q[2])) {
      throw Internal("cannot encode mesh.drc: non-finite vertex position");
    }
    att->SetAttributeValue(draco::AttributeValueIndex(remap[v]), q.data());
  }
  mesh.set_num_points(used);
  mesh.SetNumFaces(nf);
  for (size_t f = 0; f < nf; ++f) {
    const auto& t = m.triangles[f];
    draco::Mesh::Face face{draco::PointIndex(remap[t[0]]), draco::PointIndex(remap[t[1]]),
                           draco::PointIndex(remap[t[2]])};
    mesh.SetFace(draco::FaceIndex(static_cast<uint32_t>(f)), face);
  }
  auto md = std::make_unique<draco::GeometryMetadata>();
  md->AddEntryString("format", std::string(kMeshFormatName));
  md->AddEntryInt("version", kMeshFormatVersion);
  md->AddEntryInt("face_count", static_cast<int32_t>(nf));
  mesh.AddMetadata(std::move(md));
  auto am = std::make_unique<draco::AttributeMetadata>();
  am->AddEntryString("name", "position");
  mesh.AddAttributeMetadata(pos, std::move(am));

  draco::ExpertEncoder encoder(mesh);
  // Edgebreaker visits faces in traversal order; the sequential coder keeps face i as face i.
  encoder.SetEncodingMethod(draco::MESH_SEQUENTIAL_ENCODING);
  encoder.SetSpeedOptions(0, 0);
  if (!p.lossless) encoder.SetAttributeQuantization(pos, p.mesh_position_bits);
  draco::EncoderBuffer out;
  const draco::Status status = encoder.EncodeToBuffer(&out);
  if (!status.ok()) throw Internal("Draco cannot encode mesh.drc: " + status.error_msg_string());
  return to_bytes(out);
}

TriangleMesh decode_mesh_drc(std::span<const char> bytes) {
  precheck_mesh(bytes);
  draco::DecoderBuffer buf;
  buf.Init(bytes.data(), bytes.size());
  draco::Decoder decoder;
  std::unique_ptr<draco::Mesh> mesh;
  try {
    auto result = decoder.DecodeMeshFromBuffer(&buf);
    if (!result.ok()) corrupt("corrupt Draco data: " + result.status().error_msg_string());
    mesh = std::move(result).value();
  } catch (const std::bad_alloc&) {
    corrupt("corrupt Draco data (allocation failed)");
  } catch (const std::length_error&) {
    corrupt("corrupt Draco data (bad length)");
  }
  const draco::GeometryMetadata* md = mesh->GetMetadata();
  if (!md) corrupt("Draco file has no metadata (not a mesh.drc)");
  if (need_string(*md, "format") != kMeshFormatName) corrupt("Draco file is not a stipple mesh");
  const int version = need_int(*md, "version");
  if (version < 1 || version > kMeshFormatVersion) {
    corrupt("unsupported mesh format version " + std::to_string(version));
  }
  const draco::PointAttribute* att = mesh->GetAttributeByUniqueId(0);
  if (!att || att->attribute_type() != draco::GeometryAttribute::POSITION ||
      att->data_type() != draco::DT_FLOAT32 || att->num_components() != 3) {
    corrupt("Draco mesh has no float POSITION attribute");
  }
  const uint32_t np = mesh->num_points();
  if (need_int(*md, "face_count") != static_cast<int64_t>(mesh->num_faces())) {
    corrupt("metadata face_count does not match the faces");
  }
  TriangleMesh m;
  m.positions.resize(np);
  for (uint32_t v = 0; v < np; ++v) {
    const draco::AttributeValueIndex avi = att->mapped_index(draco::PointIndex(v));
    if (avi.value() >= att->size()) corrupt("Draco mesh vertex without a position");
    att->GetValue(avi, m.positions[v].data());
    const auto& q = m.positions[v];
    if (!std::isfinite(q[0]) || !std::isfinite(q[1]) || !std::isfinite(q[2])) {
      corrupt("Draco mesh has a non-finite vertex position");
    }
  }
  m.triangles.resize(mesh->num_faces());
  for (uint32_t f = 0; f < mesh->num_faces(); ++f) {
    const auto& face = mesh->face(draco::FaceIndex(f));
    for (int k = 0; k < 3; ++k) {
      if (face[k].value() >= np) corrupt("Draco mesh face index out of range");
      m.triangles[f][k] = face[k].value();
    }
  }
  return m;
}

// ---- Files -------------------------------------------------------------------------------------

void write_file_atomically(const std::filesystem::path& path, std::span<const char> bytes) {
  write_atomically(path, [&](std::ostream& out) {
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  });
}

std::vector<char> read_whole_file(const std::filesystem::path& path, uint64_t max_bytes) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    throw InvalidInput(path.string() + ": no such file");
  }
  const uint64_t size = std::filesystem::file_size(path, ec);
  if (ec) throw InvalidInput(path.string() + ": cannot read file size");
  if (size > max_bytes) throw InvalidInput(path.string() + ": file too large");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InvalidInput(path.string() + ": cannot open file");
  std::vector<char> bytes(size);
  if (!in.read(bytes.data(), static_cast<std::streamsize>(size))) {
    throw InvalidInput(path.string() + ": read failed");
  }
  return bytes;
}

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

void write_mesh_drc(const TriangleMesh& m, const std::filesystem::path& path,
                    const DracoParams& p) {
  write_file_atomically(path, encode_mesh_drc(m, p));
}

TriangleMesh read_mesh_drc(const std::filesystem::path& path) {
  const std::vector<char> bytes = read_whole_file(path);
  try {
    return decode_mesh_drc(bytes);
  } catch (const InvalidInput& e) {
    throw InvalidInput(path.string() + ": " + e.what());
  }
}

}  // namespace stipple
