#include "mesh/ply_mesh_reader.h"

#include <array>
#include <charconv>
#include <cmath>
#include <cstring>
#include <limits>
#include <string>
#include <system_error>
#include <vector>

#include "errors/errors.h"
#include "format/ply_header.h"
#include "mesh/mesh_prescan.h"
#include "mesh/surface_colour.h"

namespace stipple::mesh_input {
namespace {

namespace fs = std::filesystem;

// The values of a PLY body, ascii tokens or binary fields, with every read bounds-checked.
class PlyBody {
 public:
  PlyBody(const fs::path& path, std::string_view d, size_t pos, PlyEncoding enc)
      : path_(path),
        d_(d),
        pos_(pos),
        ascii_(enc == PlyEncoding::Ascii),
        big_(enc == PlyEncoding::BinaryBigEndian) {}

  // Where the next values belong, for messages: record `index` (0-based) of element `name`.
  void at(const std::string& name, uint64_t index) {
    element_ = &name;
    record_ = index;
  }
  [[noreturn]] void fail(const std::string& problem) const {
    throw InvalidInput(path_.string() + ": " + excerpt(*element_, 40) + " " +
                       std::to_string(record_ + 1) + " " + problem);
  }
  uint64_t left() const { return d_.size() - pos_; }

  double real(PlyType t) {
    if (!ascii_) return binary_value(t);
    const std::string_view tok = token();
    const char* b = tok.data() + (tok.starts_with('+') ? 1 : 0);
    const char* e = tok.data() + tok.size();
    std::from_chars_result r{};
    double v = 0;
    if (t == PlyType::Float32) {
      float f = 0;  // parsed as a float, as OpenMesh's reader did: no double rounding
      r = std::from_chars(b, e, f);
      v = f;
    } else if (t == PlyType::Float64) {
      r = std::from_chars(b, e, v);
    } else {
      return double(integer(t, tok));
    }
    if (r.ec != std::errc() || r.ptr != e) bad_token(tok);
    return v;
  }

  int64_t integer(PlyType t) {
    if (ascii_) return integer(t, token());
    if (!ply_type_is_integer(t)) fail("has a non-integer where an index or count belongs");
    return int64_t(binary_value(t));
  }

  // The item count of a list whose items are of type `item`, checked against the bytes left.
  uint64_t list_count(const PlyProperty& p) {
    const int64_t n = integer(p.count_type);
    if (n < 0) fail("has a negative list length");
    // Binary items take their size; ascii items a character and a separator.
    const uint64_t per = ascii_ ? 2 : ply_type_size(p.type);
    if (uint64_t(n) > (left() + 1) / per)
      fail("declares a list of " + std::to_string(n) + " items but only " +
           std::to_string(left()) + " bytes follow");
    return uint64_t(n);
  }

  void skip(const PlyProperty& p) {
    const uint64_t n = p.is_list ? list_count(p) : 1;
    for (uint64_t i = 0; i < n; ++i) real(p.type);
  }

 private:
  [[noreturn]] void bad_token(std::string_view tok) const {
    fail("has a malformed value '" + excerpt(tok, 20) + "'");
  }

  std::string_view token() {
    while (pos_ < d_.size() && is_space(d_[pos_])) ++pos_;
    if (pos_ >= d_.size()) fail("is cut off (the file ends inside it)");
    const size_t start = pos_;
    while (pos_ < d_.size() && !is_space(d_[pos_])) ++pos_;
    return d_.substr(start, pos_ - start);
  }

  int64_t integer(PlyType t, std::string_view tok) const {
    if (!ply_type_is_integer(t)) fail("has a non-integer where an index or count belongs");
    int64_t v = 0;
    const char* b = tok.data() + (tok.starts_with('+') ? 1 : 0);
    const auto r = std::from_chars(b, tok.data() + tok.size(), v);
    if (r.ec != std::errc() || r.ptr != tok.data() + tok.size()) bad_token(tok);
    const size_t bits = 8 * ply_type_size(t);
    const bool is_signed =
        t == PlyType::Int8 || t == PlyType::Int16 || t == PlyType::Int32;
    const int64_t lo = is_signed ? -(int64_t(1) << (bits - 1)) : 0;
    const int64_t hi = is_signed ? (int64_t(1) << (bits - 1)) - 1 : (int64_t(1) << bits) - 1;
    if (v < lo || v > hi) fail("has a value out of its type's range ('" +
                               excerpt(tok, 20) + "')");
    return v;
  }

  double binary_value(PlyType t) {
    const size_t n = ply_type_size(t);
    if (left() < n) fail("is cut off (the file ends inside it)");
    const double v = ply_binary_value(t, d_.data() + pos_, big_);
    pos_ += n;
    return v;
  }

  const fs::path& path_;
  std::string_view d_;
  size_t pos_;
  bool ascii_;
  bool big_;
  const std::string* element_ = nullptr;
  uint64_t record_ = 0;
};

// The corner list of a face or strip element: its property index, or -1.
int corner_list(const PlyElement& el, bool strips) {
  for (size_t i = 0; i < el.properties.size(); ++i) {
    const PlyProperty& p = el.properties[i];
    const bool named = p.name == "vertex_indices" || (!strips && p.name == "vertex_index");
    if (named && p.is_list && ply_type_is_integer(p.type)) return int(i);
  }
  return -1;
}

// Refuses declared record counts the bytes after the header cannot hold, before reading any.
void check_counts(const fs::path& path, const PlyHeader& h, uint64_t body) {
  const bool binary = h.encoding != PlyEncoding::Ascii;
  uint64_t remaining = body + (binary ? 0 : 1);  // the last ascii value needs no separator
  for (const PlyElement& el : h.elements) {
    if (el.count > 0 && el.properties.empty())
      fail(path, "declares " + std::to_string(el.count) + " " + excerpt(el.name, 40) +
                     " elements without properties");
    const bool faces = el.name == "face" && corner_list(el, false) >= 0;
    uint64_t per = 0;
    for (const PlyProperty& p : el.properties) {
      if (binary) {
        per += p.is_list ? ply_type_size(p.count_type) : ply_type_size(p.type);
      } else {
        per += 2;
      }
    }
    if (faces) per += binary ? 3 * ply_type_size(el.properties[size_t(corner_list(el, false))].type)
                             : 6;  // a face holds at least three corners
    require_bytes(path, el.count, per, remaining, excerpt(el.name, 40) + " elements");
  }
}

class MeshBodyReader {
 public:
  MeshBodyReader(const fs::path& path, const PlyHeader& h, PlyBody& body, MeshImporter& importer)
      : path_(path), header_(h), body_(body), importer_(importer) {}

  PlyMeshCounts read() {
    for (const PlyElement& el : header_.elements) {
      if (el.name == "vertex" && !seen_vertices_) {
        read_vertices(el);
      } else if (el.name == "face" && corner_list(el, false) >= 0) {
        read_faces(el, false);
      } else if (el.name == "tristrips" && corner_list(el, true) >= 0) {
        read_faces(el, true);
      } else {
        for (uint64_t r = 0; r < el.count; ++r) {
          body_.at(el.name, r);
          for (const PlyProperty& p : el.properties) body_.skip(p);
        }
      }
    }
    return counts_;
  }

 private:
  void read_vertices(const PlyElement& el) {
    seen_vertices_ = true;
    const int ix = el.find("x"), iy = el.find("y"), iz = el.find("z");
    for (int i : {ix, iy, iz})
      if (i < 0 || el.properties[size_t(i)].is_list)
        fail(path_, "has no x, y and z properties in its vertex element");
    const std::array<int, 3> rgb = colour_properties(el);
    const bool coloured = rgb[0] >= 0;
    if (coloured) {
      importer_.record_sources = true;
      importer_.vertex_rgb.reserve(size_t(el.count));
    }
    double v[6] = {0, 0, 0, 1, 1, 1};
    for (uint64_t r = 0; r < el.count; ++r) {
      body_.at(el.name, r);
      for (size_t i = 0; i < el.properties.size(); ++i) {
        const PlyProperty& p = el.properties[i];
        const int slot = int(i) == ix       ? 0
                         : int(i) == iy     ? 1
                         : int(i) == iz     ? 2
                         : int(i) == rgb[0] ? 3
                         : int(i) == rgb[1] ? 4
                         : int(i) == rgb[2] ? 5
                                            : -1;
        if (slot < 0) {
          body_.skip(p);
          continue;
        }
        v[slot] = body_.real(p.type);
        if (slot >= 3) {
          v[slot] = colour_value(p.type, v[slot]);
        } else if (!std::isfinite(v[slot]) ||
                   std::fabs(v[slot]) > std::numeric_limits<float>::max()) {
          body_.fail("has a non-finite coordinate");
        }
      }
      importer_.add_vertex(OpenMesh::Vec3f(float(v[0]), float(v[1]), float(v[2])));
      if (coloured)
        importer_.vertex_rgb.push_back({srgb_to_linear(uint8_t(std::lround(v[3] * 255))),
                                        srgb_to_linear(uint8_t(std::lround(v[4] * 255))),
                                        srgb_to_linear(uint8_t(std::lround(v[5] * 255)))});
      ++counts_.vertices;
    }
  }

  // red, green, blue (or diffuse_red, ...) scalar properties, or {-1, -1, -1}.
  static std::array<int, 3> colour_properties(const PlyElement& el) {
    for (const char* prefix : {"", "diffuse_"}) {
      const std::string pre(prefix);
      const std::array<int, 3> i{el.find(pre + "red"), el.find(pre + "green"),
                                 el.find(pre + "blue")};
      bool ok = true;
      for (int k : i) ok = ok && k >= 0 && !el.properties[size_t(k)].is_list;
      if (ok) return i;
    }
    return {-1, -1, -1};
  }

  // A colour value in [0, 1]: integers over their type's maximum, reals clamped (NaN: 0).
  static double colour_value(PlyType t, double x) {
    if (t == PlyType::Uint8 || t == PlyType::Int8) x /= 255.0;
    if (t == PlyType::Uint16 || t == PlyType::Int16) x /= 65535.0;
    if (t == PlyType::Uint32 || t == PlyType::Int32) x /= 4294967295.0;
    if (!(x > 0)) return 0;
    return x > 1 ? 1 : x;
  }

  void read_faces(const PlyElement& el, bool strips) {
    const int list = corner_list(el, strips);
    for (uint64_t r = 0; r < el.count; ++r) {
      body_.at(el.name, r);
      for (size_t i = 0; i < el.properties.size(); ++i) {
        const PlyProperty& p = el.properties[i];
        if (int(i) != list) {
          body_.skip(p);
          continue;
        }
        read_corners(p, strips);
        if (strips) {
          add_strips();
        } else {
          ++counts_.faces;
          importer_.add_face(corners_);
        }
      }
    }
  }

  void read_corners(const PlyProperty& p, bool strips) {
    const uint64_t n = body_.list_count(p);
    corners_.clear();
    for (uint64_t k = 0; k < n; ++k) {
      const int64_t idx = body_.integer(p.type);
      if (strips && idx == -1) {
        corners_.push_back(OpenMesh::VertexHandle());  // a restart
        continue;
      }
      if (idx < 0 || idx >= counts_.vertices)
        body_.fail("refers to vertex " + std::to_string(idx) + ", which does not exist");
      corners_.push_back(OpenMesh::VertexHandle(int(idx)));
    }
  }

  // Triangles of the strips in corners_ (restarts are invalid handles).
  void add_strips() {
    size_t run = 0;  // corners since the strip's start
    for (size_t k = 0; k < corners_.size(); ++k) {
      if (!corners_[k].is_valid()) {
        run = 0;
        continue;
      }
      if (++run < 3) continue;
      const auto a = corners_[k - 2], b = corners_[k - 1], c = corners_[k];
      if (a == b || b == c || a == c) {
        ++counts_.strip_joiners;
        continue;
      }
      // Triangle j = run - 3 of the strip: odd ones reversed to keep the orientation.
      tri_ = (run - 3) % 2 == 0 ? OpenMesh::IO::BaseImporter::VHandles{a, b, c}
                                : OpenMesh::IO::BaseImporter::VHandles{b, a, c};
      ++counts_.faces;
      importer_.add_face(tri_);
    }
  }

  const fs::path& path_;
  const PlyHeader& header_;
  PlyBody& body_;
  MeshImporter& importer_;
  bool seen_vertices_ = false;
  PlyMeshCounts counts_;
  OpenMesh::IO::BaseImporter::VHandles corners_, tri_;  // reused: no allocation per face
};

}  // namespace

PlyMeshCounts read_ply_mesh(const fs::path& path, std::string_view data, MeshImporter& importer) {
  const PlyHeader h = read_ply_header(data, path.string());
  if (!h.find("vertex")) fail(path, "has no vertex element");
  const PlyElement* faces = h.find("face");
  const PlyElement* strips = h.find("tristrips");
  if ((!faces || corner_list(*faces, false) < 0) && (!strips || corner_list(*strips, true) < 0))
    fail(path, "has no face element (a face or tristrips element with a vertex_indices list)");
  check_counts(path, h, data.size() - h.body_offset);
  PlyBody body(path, data, h.body_offset, h.encoding);
  return MeshBodyReader(path, h, body, importer).read();
}

}  // namespace stipple::mesh_input
