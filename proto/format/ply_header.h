#pragma once
// The one PLY header reader: the mesh loader (worker/mesh), the baseline's point-cloud reader
// (worker/baseline) and the hierarchy PLY reader (proto/format) all parse headers through it, so
// a header means the same to each of them. Each caller then reads the body it understands.
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace stipple {

enum class PlyEncoding { Ascii, BinaryLittleEndian, BinaryBigEndian };

enum class PlyType : uint8_t { Int8, Uint8, Int16, Uint16, Int32, Uint32, Float32, Float64 };

// Bytes of one binary value of `t` (1, 2, 4 or 8).
size_t ply_type_size(PlyType t);
// The binary value of type `t` at `p` (ply_type_size(t) bytes, in the file's byte order).
double ply_binary_value(PlyType t, const char* p, bool big_endian);
// True for the integer types (list counts and indices must be one of them).
bool ply_type_is_integer(PlyType t);

struct PlyProperty {
  std::string name;
  PlyType type = PlyType::Float32;  // the value's type; for a list, each item's type
  bool is_list = false;
  PlyType count_type = PlyType::Uint8;  // lists only: the type of the item count
};

struct PlyElement {
  std::string name;
  uint64_t count = 0;  // as declared: check it against the bytes present before trusting it
  std::vector<PlyProperty> properties;

  // Index of the property called `name`, or -1.
  int find(std::string_view property) const;
};

struct PlyHeader {
  PlyEncoding encoding = PlyEncoding::Ascii;
  std::string version;                // the format line's version ("1.0")
  std::vector<PlyElement> elements;   // in file order
  std::vector<std::string> comments;  // the text after "comment ", in order
  size_t body_offset = 0;             // the first byte after the end_header line

  // The first element called `name`, or nullptr.
  const PlyElement* find(std::string_view element) const;
};

struct PlyHeaderParams {
  // A header is a few hundred bytes; past this the input is refused as garbage.
  size_t max_header_bytes = size_t(1) << 20;
  // Accept "\r\n" line ends in the header (scanners on Windows write them).
  bool allow_crlf = true;
};

// Parses the header at the start of `data` (the whole file, or at least its first
// max_header_bytes). Accepted lines: "ply", "format ascii|binary_little_endian|binary_big_endian
// VERSION", "comment ...", "obj_info ...", "element NAME COUNT", "property TYPE NAME",
// "property list COUNT_TYPE TYPE NAME" (list counts of an integer type), "end_header"; blank
// lines are ignored. Types: char uchar short ushort int uint float double and the sized names
// (int8 ... float64).
//
// Throws InvalidInput("<source>: <problem>", one line) for anything else: no "ply" magic, no or
// two format lines, an unknown type or keyword, a malformed count, a property before any
// element, a property name used twice in an element, no end_header within max_header_bytes.
PlyHeader read_ply_header(std::string_view data, std::string_view source,
                          const PlyHeaderParams& params = {});

}  // namespace stipple
