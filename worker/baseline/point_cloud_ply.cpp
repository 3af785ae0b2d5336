#include "baseline/point_cloud_ply.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <string_view>

#include "baseline/baseline_support.h"
#include "errors/errors.h"

namespace stipple {
namespace {

enum class Type { kInt8, kUint8, kInt16, kUint16, kInt32, kUint32, kFloat32, kFloat64 };

struct Property {
  std::string name;
  Type type = Type::kFloat32;
  bool is_list = false;
  Type count_type = Type::kUint8;
};

struct Element {
  std::string name;
  uint64_t count = 0;
  std::vector<Property> properties;
};

enum class Format { kAscii, kLittle, kBig };

size_t type_size(Type t) {
  switch (t) {
    case Type::kInt8:
    case Type::kUint8:
      return 1;
    case Type::kInt16:
    case Type::kUint16:
      return 2;
    case Type::kInt32:
    case Type::kUint32:
    case Type::kFloat32:
      return 4;
    case Type::kFloat64:
      return 8;
  }
  return 0;
}

bool parse_type(const std::string& s, Type& t) {
  static const std::pair<const char*, Type> kNames[] = {
      {"char", Type::kInt8},      {"int8", Type::kInt8},       {"uchar", Type::kUint8},
      {"uint8", Type::kUint8},    {"short", Type::kInt16},     {"int16", Type::kInt16},
      {"ushort", Type::kUint16},  {"uint16", Type::kUint16},   {"int", Type::kInt32},
      {"int32", Type::kInt32},    {"uint", Type::kUint32},     {"uint32", Type::kUint32},
      {"float", Type::kFloat32},  {"float32", Type::kFloat32}, {"double", Type::kFloat64},
      {"float64", Type::kFloat64}};
  for (const auto& [name, type] : kNames)
    if (s == name) {
      t = type;
      return true;
    }
  return false;
}

double decode(Type t, const char* p, bool big_endian) {
  unsigned char b[8];
  const size_t n = type_size(t);
  std::memcpy(b, p, n);
  if (big_endian)
    for (size_t i = 0; i < n / 2; ++i) std::swap(b[i], b[n - 1 - i]);
  switch (t) {
    case Type::kInt8: {
      int8_t v;
      std::memcpy(&v, b, 1);
      return v;
    }
    case Type::kUint8:
      return b[0];
    case Type::kInt16: {
      int16_t v;
      std::memcpy(&v, b, 2);
      return v;
    }
    case Type::kUint16: {
      uint16_t v;
      std::memcpy(&v, b, 2);
      return v;
    }
    case Type::kInt32: {
      int32_t v;
      std::memcpy(&v, b, 4);
      return v;
    }
    case Type::kUint32: {
      uint32_t v;
      std::memcpy(&v, b, 4);
      return v;
    }
    case Type::kFloat32: {
      float v;
      std::memcpy(&v, b, 4);
      return v;
    }
    case Type::kFloat64: {
      double v;
      std::memcpy(&v, b, 8);
      return v;
    }
  }
  return 0;
}

class Reader {
 public:
  Reader(std::string path, std::string data) : path_(std::move(path)), data_(std::move(data)) {}

  PointCloud read() {
    parse_header();
    bool found = false;
    for (const Element& e : elements_) {
      if (e.name == "vertex") {
        read_vertices(e);
        found = true;
        break;  // nothing after the vertices is needed
      }
      for (uint64_t i = 0; i < e.count; ++i) skip_record(e);
    }
    if (!found) fail("no vertex element");
    return std::move(cloud_);
  }

 private:
  [[noreturn]] void fail(const std::string& what) const { throw InvalidInput(path_ + ": " + what); }

  std::string next_header_line() {
    const size_t end = data_.find('\n', pos_);
    if (end == std::string::npos) fail("truncated header (no end_header)");
    std::string line = data_.substr(pos_, end - pos_);
    pos_ = end + 1;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    return line;
  }

  void parse_header() {
    if (next_header_line() != "ply") fail("not a PLY file (no 'ply' magic)");
    bool have_format = false;
    for (;;) {
      const std::string line = next_header_line();
      std::istringstream in(line);
      std::string word;
      in >> word;
      if (word == "end_header") break;
      if (word == "comment" || word == "obj_info" || word.empty()) continue;
      if (word == "format") {
        std::string f;
        in >> f;
        if (f == "ascii")
          format_ = Format::kAscii;
        else if (f == "binary_little_endian")
          format_ = Format::kLittle;
        else if (f == "binary_big_endian")
          format_ = Format::kBig;
        else
          fail("unknown PLY format '" + f + "'");
        have_format = true;
      } else if (word == "element") {
        Element e;
        std::string count;
        in >> e.name >> count;
        if (e.name.empty() || count.empty() ||
            count.find_first_not_of("0123456789") != std::string::npos || count.size() > 18)
          fail("bad element line '" + line + "'");
        e.count = std::stoull(count);
        elements_.push_back(std::move(e));
      } else if (word == "property") {
        if (elements_.empty()) fail("property before any element");
        Property p;
        std::string type;
        in >> type;
        if (type == "list") {
          std::string ct, it;
          in >> ct >> it >> p.name;
          p.is_list = true;
          if (!parse_type(ct, p.count_type) || !parse_type(it, p.type) || p.name.empty())
            fail("bad property line '" + line + "'");
        } else {
          in >> p.name;
          if (!parse_type(type, p.type) || p.name.empty()) fail("bad property line '" + line + "'");
        }
        elements_.back().properties.push_back(std::move(p));
      } else {
        fail("unknown header line '" + line + "'");
      }
    }
    if (!have_format) fail("no format line in the header");
  }

  // One value of type t at the read position (binary) or the next token (ascii).
  double value(Type t) {
    if (format_ == Format::kAscii) {
      while (pos_ < data_.size() && std::isspace(static_cast<unsigned char>(data_[pos_]))) ++pos_;
      if (pos_ >= data_.size()) fail("truncated data");
      const char* begin = data_.c_str() + pos_;
      char* end = nullptr;
      const double v = std::strtod(begin, &end);
      if (end == begin) fail("bad number in the data");
      pos_ += size_t(end - begin);
      return v;
    }
    const size_t n = type_size(t);
    if (data_.size() - pos_ < n) fail("truncated data");
    const double v = decode(t, data_.data() + pos_, format_ == Format::kBig);
    pos_ += n;
    return v;
  }

  uint64_t list_count(const Property& p) {
    const double c = value(p.count_type);
    if (!(c >= 0) || c != std::floor(c) || c > double(data_.size()))
      fail("bad list count in the data");
    return uint64_t(c);
  }

  void skip_record(const Element& e) {
    for (const Property& p : e.properties) {
      const uint64_t k = p.is_list ? list_count(p) : 1;
      if (format_ != Format::kAscii) {
        const uint64_t bytes = k * type_size(p.type);
        if (data_.size() - pos_ < bytes) fail("truncated data");
        pos_ += bytes;
      } else {
        for (uint64_t i = 0; i < k; ++i) value(p.type);
      }
    }
  }

  void read_vertices(const Element& e) {
    int ix = -1, iy = -1, iz = -1, il = -1;
    size_t record = 0;
    bool fixed = true;
    for (size_t i = 0; i < e.properties.size(); ++i) {
      const Property& p = e.properties[i];
      if (p.is_list) fixed = false;
      record += type_size(p.type);
      if (p.name == "x") ix = int(i);
      if (p.name == "y") iy = int(i);
      if (p.name == "z") iz = int(i);
      if (p.name == "level") il = int(i);
    }
    if (ix < 0 || iy < 0 || iz < 0) fail("the vertex element has no x, y, z");
    // Never trust the count: each record takes at least `record` bytes (binary) or two characters
    // per value (ascii), so more records than that cannot be in the file.
    const uint64_t per =
        format_ == Format::kAscii ? 2 * e.properties.size() : std::max<size_t>(record, 1);
    if (fixed && e.count > (data_.size() - pos_) / per)
      fail("truncated data (header says " + std::to_string(e.count) + " vertices)");
    cloud_.position.reserve(size_t(std::min<uint64_t>(e.count, (data_.size() - pos_) / per)));
    if (il >= 0) cloud_.level.reserve(cloud_.position.capacity());
    std::vector<double> v(e.properties.size());
    for (uint64_t r = 0; r < e.count; ++r) {
      for (size_t i = 0; i < e.properties.size(); ++i) {
        const Property& p = e.properties[i];
        if (p.is_list) {
          const uint64_t k = list_count(p);
          for (uint64_t j = 0; j < k; ++j) value(p.type);
          v[i] = 0;
        } else {
          v[i] = value(p.type);
        }
      }
      const double x = v[size_t(ix)], y = v[size_t(iy)], z = v[size_t(iz)];
      if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z))
        fail("vertex " + std::to_string(r) + " has a non-finite coordinate");
      cloud_.position.push_back({float(x), float(y), float(z)});
      if (il >= 0) {
        const double l = v[size_t(il)];
        if (!(l >= 0 && l < 1e6) || l != std::floor(l))
          fail("vertex " + std::to_string(r) + " has a bad level");
        cloud_.level.push_back(int32_t(l));
      }
    }
  }

  std::string path_;
  std::string data_;
  size_t pos_ = 0;
  Format format_ = Format::kAscii;
  std::vector<Element> elements_;
  PointCloud cloud_;
};

}  // namespace

PointCloud read_point_cloud_ply(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InvalidInput(path.string() + ": cannot open the file");
  std::ostringstream buffer;
  buffer << in.rdbuf();
  if (in.bad()) throw InvalidInput(path.string() + ": cannot read the file");
  return Reader(path.string(), std::move(buffer).str()).read();
}

std::vector<int32_t> halving_prefix_levels(size_t n) { return baseline::halving_levels(n); }

}  // namespace stipple
