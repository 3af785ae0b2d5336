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
#include "format/ply_header.h"

namespace stipple {
namespace {

using Type = PlyType;
using Property = PlyProperty;
using Element = PlyElement;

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

  void parse_header() {
    PlyHeader h = read_ply_header(data_, path_);
    format_ = h.encoding;
    elements_ = std::move(h.elements);
    pos_ = h.body_offset;
  }

  // One value of type t at the read position (binary) or the next token (ascii).
  double value(Type t) {
    if (format_ == PlyEncoding::Ascii) {
      while (pos_ < data_.size() && std::isspace(static_cast<unsigned char>(data_[pos_]))) ++pos_;
      if (pos_ >= data_.size()) fail("truncated data");
      const char* begin = data_.c_str() + pos_;
      char* end = nullptr;
      const double v = std::strtod(begin, &end);
      if (end == begin) fail("bad number in the data");
      pos_ += size_t(end - begin);
      return v;
    }
    const size_t n = ply_type_size(t);
    if (data_.size() - pos_ < n) fail("truncated data");
    const double v = ply_binary_value(t, data_.data() + pos_, format_ == PlyEncoding::BinaryBigEndian);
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
      if (format_ != PlyEncoding::Ascii) {
        const uint64_t bytes = k * ply_type_size(p.type);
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
      record += ply_type_size(p.type);
      if (p.name == "x") ix = int(i);
      if (p.name == "y") iy = int(i);
      if (p.name == "z") iz = int(i);
      if (p.name == "level") il = int(i);
    }
    if (ix < 0 || iy < 0 || iz < 0) fail("the vertex element has no x, y, z");
    // Never trust the count: each record takes at least `record` bytes (binary) or two characters
    // per value (ascii), so more records than that cannot be in the file.
    const uint64_t per =
        format_ == PlyEncoding::Ascii ? 2 * e.properties.size() : std::max<size_t>(record, 1);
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
  PlyEncoding format_ = PlyEncoding::Ascii;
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
