#include "format/ply_header.h"

#include <bit>
#include <charconv>
#include <cstring>
#include <system_error>
#include <utility>

#include "errors/errors.h"

namespace stipple {
namespace {

constexpr std::pair<std::string_view, PlyType> kTypeNames[] = {
    {"char", PlyType::Int8},       {"int8", PlyType::Int8},       {"uchar", PlyType::Uint8},
    {"uint8", PlyType::Uint8},     {"short", PlyType::Int16},     {"int16", PlyType::Int16},
    {"ushort", PlyType::Uint16},   {"uint16", PlyType::Uint16},   {"int", PlyType::Int32},
    {"int32", PlyType::Int32},     {"uint", PlyType::Uint32},     {"uint32", PlyType::Uint32},
    {"float", PlyType::Float32},   {"float32", PlyType::Float32}, {"double", PlyType::Float64},
    {"float64", PlyType::Float64},
};

bool parse_type(std::string_view s, PlyType& out) {
  for (const auto& [name, type] : kTypeNames)
    if (s == name) {
      out = type;
      return true;
    }
  return false;
}

// Up to `max` words of `line` separated by spaces or tabs; returns how many were found and
// whether more followed.
size_t split(std::string_view line, std::string_view* out, size_t max, bool& more) {
  size_t n = 0, i = 0;
  more = false;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) ++i;
    if (i >= line.size()) break;
    size_t j = i;
    while (j < line.size() && line[j] != ' ' && line[j] != '\t') ++j;
    if (n == max) {
      more = true;
      break;
    }
    out[n++] = line.substr(i, j - i);
    i = j;
  }
  return n;
}

// At most `max` bytes of `s` for a message, every byte outside printable ASCII as '?' (messages
// become JSON, which must be valid UTF-8).
std::string excerpt(std::string_view s, size_t max) {
  std::string out(s.substr(0, max));
  for (char& c : out)
    if (c < 0x20 || c > 0x7e) c = '?';
  return out;
}

class HeaderParser {
 public:
  HeaderParser(std::string_view data, std::string_view source, const PlyHeaderParams& params)
      : data_(data.substr(0, std::min(data.size(), params.max_header_bytes))),
        source_(source),
        params_(params) {}

  PlyHeader parse() {
    std::string_view line;
    if (!next_line(line) || line != "ply") fail("is not a PLY file (no 'ply' magic line)");
    bool ended = false;
    while (!ended && next_line(line)) ended = parse_line(line);
    if (!ended) {
      fail(data_.size() == params_.max_header_bytes ? "has a PLY header longer than the limit"
                                                    : "has no end_header line");
    }
    if (!have_format_) fail("has no format line in its PLY header");
    header_.body_offset = pos_;
    return std::move(header_);
  }

 private:
  [[noreturn]] void fail(const std::string& problem) const {
    throw InvalidInput(std::string(source_) + ": " + problem);
  }
  [[noreturn]] void bad_line(std::string_view line) const {
    fail("has a malformed PLY header line " + std::to_string(line_) + " '" + excerpt(line, 60) +
         "'");
  }

  // The next line without its break; false at the end of the data (a last line without a break
  // does not count: the header always ends with one).
  bool next_line(std::string_view& line) {
    if (pos_ >= data_.size()) return false;
    const void* nl = std::memchr(data_.data() + pos_, '\n', data_.size() - pos_);
    if (!nl) return false;
    const size_t end = size_t(static_cast<const char*>(nl) - data_.data());
    line = data_.substr(pos_, end - pos_);
    pos_ = end + 1;
    ++line_;
    if (!line.empty() && line.back() == '\r') {
      if (!params_.allow_crlf) fail("has CRLF line ends in its PLY header");
      line.remove_suffix(1);
    }
    return true;
  }

  // One header line; true at end_header.
  bool parse_line(std::string_view line) {
    std::string_view w[6];
    bool more = false;
    const size_t n = split(line, w, 6, more);
    if (n == 0) return false;
    const std::string_view kw = w[0];
    if (kw == "comment") {
      const size_t at = line.find("comment") + 7;
      std::string_view rest = line.substr(at);
      if (!rest.empty() && (rest[0] == ' ' || rest[0] == '\t')) rest.remove_prefix(1);
      header_.comments.emplace_back(rest);
      return false;
    }
    if (kw == "obj_info") return false;
    if (kw == "end_header") {
      if (n != 1) bad_line(line);
      return true;
    }
    if (kw == "format") {
      parse_format(line, w, n, more);
    } else if (kw == "element") {
      parse_element(line, w, n, more);
    } else if (kw == "property") {
      parse_property(line, w, n, more);
    } else {
      fail("has an unknown PLY header keyword '" + excerpt(kw, 40) + "'");
    }
    return false;
  }

  void parse_format(std::string_view line, const std::string_view* w, size_t n, bool more) {
    if (n != 3 || more) bad_line(line);
    if (have_format_) fail("has two format lines in its PLY header");
    if (w[1] == "ascii") {
      header_.encoding = PlyEncoding::Ascii;
    } else if (w[1] == "binary_little_endian") {
      header_.encoding = PlyEncoding::BinaryLittleEndian;
    } else if (w[1] == "binary_big_endian") {
      header_.encoding = PlyEncoding::BinaryBigEndian;
    } else {
      fail("has an unknown PLY format '" + excerpt(w[1], 40) + "'");
    }
    header_.version = std::string(w[2]);
    have_format_ = true;
  }

  void parse_element(std::string_view line, const std::string_view* w, size_t n, bool more) {
    if (n != 3 || more) bad_line(line);
    PlyElement el;
    el.name = std::string(w[1]);
    const auto [p, ec] = std::from_chars(w[2].data(), w[2].data() + w[2].size(), el.count);
    if (ec != std::errc() || p != w[2].data() + w[2].size())
      fail("has a malformed element count '" + excerpt(w[2], 40) + "'");
    header_.elements.push_back(std::move(el));
  }

  void parse_property(std::string_view line, const std::string_view* w, size_t n, bool more) {
    if (header_.elements.empty()) fail("has a PLY property before any element");
    PlyProperty p;
    if (n >= 2 && w[1] == "list") {
      if (n != 5 || more) bad_line(line);
      p.is_list = true;
      if (!parse_type(w[2], p.count_type) || !parse_type(w[3], p.type))
        fail("has an unknown property type in PLY header line " + std::to_string(line_));
      if (!ply_type_is_integer(p.count_type))
        fail("has a list whose count is not an integer type in PLY header line " +
             std::to_string(line_));
      p.name = std::string(w[4]);
    } else {
      if (n != 3 || more) bad_line(line);
      if (!parse_type(w[1], p.type))
        fail("has an unknown property type '" + excerpt(w[1], 40) + "'");
      p.name = std::string(w[2]);
    }
    PlyElement& el = header_.elements.back();
    if (el.find(p.name) >= 0)
      fail("declares the property '" + excerpt(p.name, 40) + "' twice in element '" +
           excerpt(el.name, 40) + "'");
    el.properties.push_back(std::move(p));
  }

  std::string_view data_;
  std::string_view source_;
  const PlyHeaderParams& params_;
  size_t pos_ = 0;
  size_t line_ = 0;
  bool have_format_ = false;
  PlyHeader header_;
};

}  // namespace

size_t ply_type_size(PlyType t) {
  switch (t) {
    case PlyType::Int8:
    case PlyType::Uint8:
      return 1;
    case PlyType::Int16:
    case PlyType::Uint16:
      return 2;
    case PlyType::Int32:
    case PlyType::Uint32:
    case PlyType::Float32:
      return 4;
    case PlyType::Float64:
      return 8;
  }
  return 0;
}

namespace {

template <typename T>
T load(const char* p, bool swap) {
  unsigned char b[sizeof(T)];
  std::memcpy(b, p, sizeof(T));
  if (swap)
    for (size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(b[i], b[sizeof(T) - 1 - i]);
  T v;
  std::memcpy(&v, b, sizeof(T));
  return v;
}

}  // namespace

double ply_binary_value(PlyType t, const char* p, bool big_endian) {
  const bool swap = big_endian != (std::endian::native == std::endian::big);
  switch (t) {
    case PlyType::Int8:
      return load<int8_t>(p, false);
    case PlyType::Uint8:
      return load<uint8_t>(p, false);
    case PlyType::Int16:
      return load<int16_t>(p, swap);
    case PlyType::Uint16:
      return load<uint16_t>(p, swap);
    case PlyType::Int32:
      return load<int32_t>(p, swap);
    case PlyType::Uint32:
      return load<uint32_t>(p, swap);
    case PlyType::Float32:
      return load<float>(p, swap);
    case PlyType::Float64:
      return load<double>(p, swap);
  }
  return 0;
}

bool ply_type_is_integer(PlyType t) { return t != PlyType::Float32 && t != PlyType::Float64; }

int PlyElement::find(std::string_view property) const {
  for (size_t i = 0; i < properties.size(); ++i)
    if (properties[i].name == property) return int(i);
  return -1;
}

const PlyElement* PlyHeader::find(std::string_view element) const {
  for (const PlyElement& e : elements)
    if (e.name == element) return &e;
  return nullptr;
}

PlyHeader read_ply_header(std::string_view data, std::string_view source,
                          const PlyHeaderParams& params) {
  return HeaderParser(data, source, params).parse();
}

}  // namespace stipple
