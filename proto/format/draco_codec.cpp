#include "format/draco_codec.h"

#include <new>
#include <stdexcept>

#include <draco/compression/decode.h>
#include <draco/metadata/geometry_metadata.h>

namespace stipple::draco_codec {

void check_bits(const char* name, int bits) {
  if (bits < 2 || bits > 24) {
    throw InvalidInput(std::string("Draco ") + name + " must be in [2, 24], got " +
                       std::to_string(bits));
  }
}

std::vector<char> to_bytes(const draco::EncoderBuffer& buf) {
  return std::vector<char>(buf.data(), buf.data() + buf.size());
}

DracoHeaderInfo read_draco_header(ByteReader& r, uint8_t expected_type, bool sequential_only) {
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
  if (h.encoder_method != 0 && (sequential_only || h.encoder_method != 1))
    corrupt("Draco file is not sequentially encoded");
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

DracoMeshCounts read_mesh_counts(std::span<const char> bytes) {
  ByteReader r(bytes);
  DracoMeshCounts c;
  c.encoder_method = read_draco_header(r, 1, /*sequential_only=*/false).encoder_method;
  if (c.encoder_method == 0) {  // MeshSequentialDecoder::DecodeConnectivity (2.2)
    c.faces = r.varint("face count");
    c.vertices = r.varint("vertex count");
  } else {  // MeshEdgebreakerDecoder: traversal type, then DecodeConnectivity (2.2)
    r.u8("edgebreaker traversal");
    c.vertices = r.varint("vertex count");
    c.faces = r.varint("face count");
  }
  if (static_cast<uint64_t>(c.vertices) > 3ull * c.faces)
    corrupt("corrupt Draco mesh (vertex count)");
  return c;
}

void read_attribute_header(ByteReader& r, std::span<const AttributeSpec> required,
                           int max_optional) {
  if (r.u8("attribute decoders") != 1) corrupt("unexpected number of Draco attribute decoders");
  const uint32_t n = r.varint("attribute count");
  if (n < required.size() || n > required.size() + static_cast<uint32_t>(max_optional)) {
    corrupt("unexpected number of Draco attributes");
  }
  for (uint32_t i = 0; i < n; ++i) {
    const uint8_t type = r.u8("attribute");
    const uint8_t data_type = r.u8("attribute");
    const uint8_t components = r.u8("attribute");
    r.u8("attribute");  // normalized
    const uint32_t unique_id = r.varint("attribute");
    if (i >= required.size()) {
      if (type != draco::GeometryAttribute::GENERIC || components < 1 || components > 4 ||
          data_type < draco::DT_INT8 || data_type > draco::DT_FLOAT32 || unique_id != i) {
        corrupt("Draco attribute " + std::to_string(i) + " is not a valid optional attribute");
      }
      continue;
    }
    const AttributeSpec& s = required[i];
    if (type != s.type || data_type != s.data_type || components != s.components ||
        unique_id != i) {
      corrupt(std::string("Draco attribute ") + std::to_string(i) + " is not '" + s.name + "'");
    }
  }
}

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

namespace {

template <class Decode>
auto run_decoder(std::span<const char> bytes, Decode decode) {
  draco::DecoderBuffer buf;
  buf.Init(bytes.data(), bytes.size());
  draco::Decoder decoder;
  try {
    auto result = decode(decoder, buf);
    if (!result.ok()) corrupt("corrupt Draco data: " + result.status().error_msg_string());
    return std::move(result).value();
  } catch (const std::bad_alloc&) {
    corrupt("corrupt Draco data (allocation failed)");
  } catch (const std::length_error&) {
    corrupt("corrupt Draco data (bad length)");
  }
}

}  // namespace

std::unique_ptr<draco::PointCloud> decode_point_cloud_checked(std::span<const char> bytes) {
  return run_decoder(bytes, [](draco::Decoder& d, draco::DecoderBuffer& b) {
    return d.DecodePointCloudFromBuffer(&b);
  });
}

std::unique_ptr<draco::Mesh> decode_mesh_checked(std::span<const char> bytes) {
  return run_decoder(
      bytes, [](draco::Decoder& d, draco::DecoderBuffer& b) { return d.DecodeMeshFromBuffer(&b); });
}

void read_colour_attributes(const draco::PointCloud& pc, const draco::GeometryMetadata& md,
                            uint32_t first_optional, PointHierarchy& h) {
  const size_t n = h.size();
  for (int32_t a = 0; a < pc.num_attributes(); ++a) {
    const draco::PointAttribute* att = pc.attribute(a);
    if (!att || att->unique_id() < first_optional) continue;
    const draco::AttributeMetadata* am =
        md.GetAttributeMetadataByUniqueId(static_cast<int32_t>(att->unique_id()));
    std::string name;
    if (!am || !am->GetEntryString("name", &name)) continue;
    const int comps = name == "albedo" ? 1 : name == "colour" ? 3 : 0;
    if (comps == 0) continue;
    if (att->data_type() != draco::DT_UINT8 || att->num_components() != comps)
      corrupt("Draco attribute '" + name + "' is not uint8 x" + std::to_string(comps));
    if (att->size() < n) corrupt("Draco attribute has too few values");
    uint8_t* dst = nullptr;
    if (comps == 1) {
      h.albedo.resize(n);
      dst = h.albedo.data();
    } else {
      h.colour.resize(n);
      dst = h.colour.data()->data();
    }
    for (size_t i = 0; i < n; ++i)
      att->GetMappedValue(draco::PointIndex(static_cast<uint32_t>(i)), dst + i * size_t(comps));
  }
}

}  // namespace stipple::draco_codec
