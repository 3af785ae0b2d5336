#pragma once
// Internal to the Draco codecs (hierarchy_draco.cpp, mesh_draco.cpp): the pre-parser that bounds
// every count of a Draco file by the bytes left before Draco allocates anything, and metadata
// access.
#include <cstdint>
#include <cstring>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include <draco/attributes/geometry_attribute.h>
#include <draco/core/encoder_buffer.h>
#include <draco/mesh/mesh.h>
#include <draco/metadata/geometry_metadata.h>
#include <draco/metadata/metadata.h>

#include "errors/errors.h"
#include "format/hierarchy.h"

namespace stipple::draco_codec {

[[noreturn]] inline void corrupt(const std::string& problem) { throw InvalidInput(problem); }

// InvalidInput unless `bits` (a quantization parameter called `name`) is in [2, 24].
void check_bits(const char* name, int bits);

std::vector<char> to_bytes(const draco::EncoderBuffer& buf);

// Draco trusts several counts in its input (metadata entry sizes, attribute and point counts) and
// allocates them before reading the data, so a corrupt file can ask for gigabytes. We walk the
// header, the metadata and the counts ourselves first, bounding every count by the bytes left,
// and only then hand the bytes to Draco. Every read past the end is InvalidInput.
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

// One attribute of a file layout; its index in the layout is its unique id.
struct AttributeSpec {
  draco::GeometryAttribute::Type type;
  draco::DataType data_type;
  int components;
  const char* name;
};

struct DracoHeaderInfo {
  uint8_t encoder_type = 0;
  uint8_t encoder_method = 0;
};

// Reads the header and walks the metadata. InvalidInput unless a sequentially encoded Draco 2.2/2.3
// file of `expected_type` (0 point cloud, 1 mesh); with `sequential_only` false, an edgebreaker
// file (encoder method 1) is accepted too.
DracoHeaderInfo read_draco_header(ByteReader& r, uint8_t expected_type,
                                  bool sequential_only = true);

// The connectivity counts of any Draco 2.2 mesh (sequential or edgebreaker), read before anything
// is decoded, so a caller can check them against what it expects: Draco allocates them unchecked.
struct DracoMeshCounts {
  uint8_t encoder_method = 0;  // 0 sequential, 1 edgebreaker
  uint32_t faces = 0;
  // Sequential: the points. Edgebreaker: the encoded vertices; the decoded points can be more
  // (attribute seams split vertices), never fewer.
  uint32_t vertices = 0;
};
DracoMeshCounts read_mesh_counts(std::span<const char> bytes);

// Reads the attribute-decoder header: one decoder whose attributes are `required` in order (unique
// ids 0, 1, ...), then at most `max_optional` more GENERIC attributes of at most 4 components
// (optional attributes, identified later by their metadata name). InvalidInput otherwise.
void read_attribute_header(ByteReader& r, std::span<const AttributeSpec> required,
                           int max_optional = 0);

// Metadata entries a file must have; InvalidInput "missing metadata '<key>'" otherwise.
std::string need_string(const draco::Metadata& md, const char* key);
int32_t need_int(const draco::Metadata& md, const char* key);
double need_double(const draco::Metadata& md, const char* key);

// Draco's decoder on bytes a precheck has walked: its errors, and the allocation failures a corrupt
// file can still cause, become InvalidInput "corrupt Draco data ...".
std::unique_ptr<draco::PointCloud> decode_point_cloud_checked(std::span<const char> bytes);
std::unique_ptr<draco::Mesh> decode_mesh_checked(std::span<const char> bytes);

// Fills h.albedo / h.colour (h.size() values each) from the optional attributes of `pc` whose
// metadata name in `md` says so (unique ids from `first_optional` on); other names are ignored.
// InvalidInput when such an attribute is not uint8 of 1 / 3 components or has too few values.
void read_colour_attributes(const draco::PointCloud& pc, const draco::GeometryMetadata& md,
                            uint32_t first_optional, PointHierarchy& h);

}  // namespace stipple::draco_codec
