#include "mesh/obj_appearance.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <map>
#include <optional>
#include <system_error>

#include "errors/errors.h"
#include "mesh/asset_path.h"
#include "mesh/mesh_prescan.h"

namespace stipple::mesh_input {
namespace {

namespace fs = std::filesystem;

bool parse_float(std::string_view tok, float& out) {
  const char* b = tok.data() + (tok.starts_with('+') ? 1 : 0);
  const auto r = std::from_chars(b, tok.data() + tok.size(), out);
  return r.ec == std::errc() && r.ptr == tok.data() + tok.size() && std::isfinite(out);
}

std::string line_at(const fs::path& path, int64_t line_no) {
  return path.string() + ": line " + std::to_string(line_no);
}

// True when the text has a mtllib line or a vertex with colour values (six or seven numbers).
bool has_colour(std::string_view d) {
  if (d.find("mtllib") != std::string_view::npos) return true;
  size_t pos = 0;
  std::string_view tok[8], key, rest;
  while (pos < d.size()) {
    const std::string_view line = next_line(d, pos);
    if (!obj_keyword(line, key, rest) || key != "v") continue;
    return tokenize(rest, tok, 8) >= 6;  // vertex colours come on every vertex or none
  }
  return false;
}

std::string read_text(const fs::path& p, const std::string& source, uint64_t max_bytes) {
  std::error_code ec;
  const auto size = fs::file_size(p, ec);
  if (ec) throw InvalidInput(source + ": cannot be read: " + ec.message());
  if (size > max_bytes)
    throw InvalidInput(source + ": is " + std::to_string(size) + " bytes, more than the limit of " +
                       std::to_string(max_bytes));
  std::ifstream in(p, std::ios::binary);
  std::string text(static_cast<size_t>(size), '\0');
  if (!in || !in.read(text.data(), std::streamsize(size)))
    throw InvalidInput(source + ": cannot be read");
  return text;
}

class Reader {
 public:
  Reader(const fs::path& path, const ObjAppearanceParams& p)
      : path_(path),
        base_(path.parent_path().empty() ? fs::path(".") : path.parent_path()),
        params_(p) {}

  ObjAppearance read(std::string_view d) {
    a_.present = true;
    a_.face_begin.push_back(0);
    size_t pos = 0;
    std::string_view key, rest;
    while (pos < d.size()) {
      const std::string_view line = next_line(d, pos);
      ++line_no_;
      if (!obj_keyword(line, key, rest)) continue;
      if (key == "v") {
        vertex(rest);
      } else if (key == "vt") {
        texcoord(rest);
      } else if (key == "f") {
        face(rest);
      } else if (key == "usemtl") {
        use_material(rest);
      } else if (key == "mtllib") {
        library(rest);
      }
    }
    finish_vertex_colours();
    return std::move(a_);
  }

 private:
  [[noreturn]] void bad(const std::string& problem) const {
    throw InvalidInput(line_at(path_, line_no_) + ": " + problem);
  }

  void vertex(std::string_view rest) {
    ++vertices_;
    std::string_view tok[8];
    const int n = tokenize(rest, tok, 8);
    if (n < 6) {
      if (!a_.vertex_rgb.empty()) a_.vertex_rgb.push_back({1, 1, 1});
      return;
    }
    if (a_.vertex_rgb.empty()) a_.vertex_rgb.assign(size_t(vertices_ - 1), {1, 1, 1});
    std::array<float, 3> c{};
    for (int k = 0; k < 3; ++k)
      if (!parse_float(tok[3 + k], c[size_t(k)]) || c[size_t(k)] < 0)
        bad("vertex colour '" + excerpt(tok[3 + k], 20) + "' is not a number >= 0");
    for (float x : c) max_colour_ = std::max(max_colour_, x);
    a_.vertex_rgb.push_back(c);
  }

  void finish_vertex_colours() {
    if (a_.vertex_rgb.empty()) return;
    a_.vertex_rgb.resize(size_t(vertices_), {1, 1, 1});
    const float scale = max_colour_ > 1.0f ? 1.0f / 255.0f : 1.0f;
    for (auto& c : a_.vertex_rgb)
      for (float& x : c) {
        const float s = std::clamp(x * scale, 0.0f, 1.0f);
        x = srgb_to_linear(uint8_t(std::lround(s * 255.0f)));
      }
  }

  void texcoord(std::string_view rest) {
    std::string_view tok[3];
    std::array<float, 2> st{0, 0};
    if (tokenize(rest, tok, 3) < 1 || !parse_float(tok[0], st[0]))
      bad("texture coordinate is malformed");
    if (!tok[1].empty() && !parse_float(tok[1], st[1])) bad("texture coordinate is malformed");
    a_.texcoords.push_back(st);
  }

  int64_t index(std::string_view s, int64_t count, const char* what) const {
    int64_t i = 0;
    const auto r = std::from_chars(s.data(), s.data() + s.size(), i);
    if (r.ec != std::errc() || r.ptr != s.data() + s.size() || i == 0)
      bad(std::string("face corner has a malformed ") + what + " index");
    const int64_t zero = i < 0 ? count + i : i - 1;
    if (zero < 0 || zero >= count) bad(std::string("face corner refers to a missing ") + what);
    return zero;
  }

  void face(std::string_view rest) {
    size_t j = 0;
    std::string_view word;
    const size_t first = a_.corner_v.size();
    while (next_word(rest, j, word)) {
      const size_t slash = word.find('/');
      a_.corner_v.push_back(index(word.substr(0, slash), vertices_, "vertex"));
      int64_t vt = -1;
      if (slash != std::string_view::npos) {
        std::string_view t = word.substr(slash + 1);
        t = t.substr(0, t.find('/'));
        if (!t.empty()) vt = index(t, int64_t(a_.texcoords.size()), "texture coordinate");
      }
      a_.corner_vt.push_back(vt);
    }
    // OpenMesh hands on only faces with three distinct corners (as the prescan counts them).
    std::vector<int64_t> v(a_.corner_v.begin() + std::ptrdiff_t(first), a_.corner_v.end());
    std::sort(v.begin(), v.end());
    if (std::unique(v.begin(), v.end()) - v.begin() < 3) {
      a_.corner_v.resize(first);
      a_.corner_vt.resize(first);
      return;
    }
    a_.face_begin.push_back(a_.corner_v.size());
    a_.face_material.push_back(material_);
  }

  void use_material(std::string_view rest) {
    std::string_view name;
    size_t j = 0;
    material_ = -1;
    if (!next_word(rest, j, name)) return;
    for (size_t m = 0; m < a_.materials.size(); ++m)
      if (a_.materials[m].name == name) material_ = int32_t(m);
    // A name no library defines draws white, as most viewers do.
  }

  void library(std::string_view rest) {
    size_t j = 0;
    std::string_view name;
    while (next_word(rest, j, name)) {
      const std::string source = path_.string();
      // A missing library is common (an OBJ sent without its .mtl) and costs only the colour, as
      // in every viewer; a name that leaves the folder is still refused by find_asset.
      const std::optional<fs::path> found = find_asset(base_, name, "material library", source);
      if (!found) continue;
      const fs::path& p = *found;
      const std::string text = read_text(p, p.string(), params_.max_mtl_bytes);
      read_mtl(p, text);
    }
  }

  void read_mtl(const fs::path& mtl, std::string_view d) {
    size_t pos = 0;
    int64_t line_no = 0;
    std::string_view key, rest, tok[4];
    ObjMaterial* m = nullptr;
    while (pos < d.size()) {
      const std::string_view line = next_line(d, pos);
      ++line_no;
      if (!obj_keyword(line, key, rest)) continue;
      if (key == "newmtl") {
        size_t j = 0;
        std::string_view name;
        next_word(rest, j, name);
        a_.materials.push_back({std::string(name), {1, 1, 1}, -1});
        m = &a_.materials.back();
      } else if (key == "Kd" && m) {
        if (tokenize(rest, tok, 4) < 3)
          throw InvalidInput(line_at(mtl, line_no) + ": Kd needs r g b");
        for (int k = 0; k < 3; ++k)
          if (!parse_float(tok[k], m->kd[size_t(k)]))
            throw InvalidInput(line_at(mtl, line_no) + ": Kd has a malformed value");
        for (float& x : m->kd) x = std::clamp(x, 0.0f, 1.0f);
      } else if (key == "map_Kd" && m) {
        m->texture = texture(mtl, rest);
      }
    }
  }

  // The texture of a map_Kd line (its last word: options such as -s come before the name).
  int32_t texture(const fs::path& mtl, std::string_view rest) {
    size_t j = 0;
    std::string_view word, name;
    while (next_word(rest, j, word)) name = word;
    const fs::path p = resolve_asset(mtl.parent_path(), name, "texture", mtl.string());
    const auto known = loaded_.find(p.string());
    if (known != loaded_.end()) return known->second;
    TextureImage img = read_texture(p, p.string(), params_.texture);
    total_pixels_ += uint64_t(img.width) * img.height;
    if (total_pixels_ > params_.max_total_pixels)
      throw InvalidInput(p.string() + ": the mesh's textures hold more than " +
                         std::to_string(params_.max_total_pixels) + " pixels together");
    a_.textures.push_back(std::move(img));
    const auto id = int32_t(a_.textures.size() - 1);
    loaded_.emplace(p.string(), id);
    return id;
  }

  const fs::path& path_;
  fs::path base_;
  const ObjAppearanceParams& params_;
  ObjAppearance a_;
  int64_t line_no_ = 0, vertices_ = 0;
  int32_t material_ = -1;
  float max_colour_ = 0;
  uint64_t total_pixels_ = 0;
  std::map<std::string, int32_t> loaded_;
};

}  // namespace

ObjAppearance read_obj_appearance(const fs::path& path, std::string_view data,
                                  const ObjAppearanceParams& params) {
  if (!has_colour(data)) return {};
  try {
    ObjAppearance a = Reader(path, params).read(data);
    // Only missing libraries and no vertex colours: no colour at all (the bytes of before).
    if (a.vertex_rgb.empty() && a.materials.empty()) return {};
    return a;
  } catch (const InvalidInput& e) {
    // Problems of a MTL file or texture are named by that file; lead with the mesh.
    const std::string m = e.what();
    if (m.rfind(path.string() + ": ", 0) == 0) throw;
    throw InvalidInput(path.string() + ": " + m);
  }
}

SurfaceColour obj_surface_colour(ObjAppearance&& a, const std::vector<int64_t>& source_face,
                                 const std::vector<std::array<uint32_t, 3>>& source_vertex) {
  SurfaceColour c;
  const size_t nt = source_face.size();
  c.corner_rgb.resize(nt * 3);
  const bool textured = !a.textures.empty();
  if (textured) {
    c.corner_st.assign(nt * 3, {0, 0});
    c.triangle_texture.assign(nt, -1);
  }
  for (size_t t = 0; t < nt; ++t) {
    const auto f = size_t(source_face[t]);
    const int32_t mat = f < a.face_material.size() ? a.face_material[f] : -1;
    const ObjMaterial* m = mat >= 0 ? &a.materials[size_t(mat)] : nullptr;
    bool has_st = m && m->texture >= 0;
    for (int k = 0; k < 3; ++k) {
      const uint32_t v = source_vertex[t][size_t(k)];
      std::array<float, 3> rgb =
          v < a.vertex_rgb.size() ? a.vertex_rgb[v] : std::array<float, 3>{1, 1, 1};
      if (m && m->texture < 0)
        for (int i = 0; i < 3; ++i) rgb[size_t(i)] *= m->kd[size_t(i)];
      c.corner_rgb[t * 3 + size_t(k)] = rgb;
      if (!has_st) continue;
      int64_t vt = -1;  // the corner of the file face at this vertex
      for (uint64_t i = a.face_begin[f]; i < a.face_begin[f + 1]; ++i)
        if (a.corner_v[i] == int64_t(v)) {
          vt = a.corner_vt[i];
          break;
        }
      if (vt < 0) {
        has_st = false;  // a textured material on a face without coordinates: its colour only
        continue;
      }
      c.corner_st[t * 3 + size_t(k)] = a.texcoords[size_t(vt)];
    }
    if (has_st) c.triangle_texture[t] = m->texture;
  }
  c.textures = std::move(a.textures);
  return c;
}

}  // namespace stipple::mesh_input
