// The base colour of glTF primitives (issue 11): the material's baseColorFactor, its
// baseColorTexture (TEXCOORD_n, KHR_texture_transform; images from a buffer view, a data: URI or
// a file beside the glTF) and the COLOR_0 attribute, as per-corner colour of Scene::triangles.
#include <algorithm>
#include <cmath>

#include "mesh/asset_path.h"
#include "scene/gltf_internal.h"

namespace stipple::gltf_detail {
namespace {

// The component types of colours and texture coordinates (named apart from gltf_animation.cpp's
// constants: the sanitizer's unity build puts both files in one translation unit).
const std::vector<int> kColourComponents = {TINYGLTF_COMPONENT_TYPE_FLOAT,
                                            TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE,
                                            TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT};

// The KHR_texture_transform of a texture reference: uv' = T * R * S * uv (the extension's order).
struct UvTransform {
  double offset[2] = {0, 0};
  double rotation = 0;
  double scale[2] = {1, 1};
  int tex_coord = -1;  // the extension's texCoord override, -1: none
};

double number(const tinygltf::Value& v, const std::string& at) {
  if (!v.IsNumber() || !std::isfinite(v.GetNumberAsDouble()))
    throw InvalidInput(at + " is not a finite number");
  return v.GetNumberAsDouble();
}

void pair(const tinygltf::Value& o, const char* key, double out[2], const std::string& at) {
  if (!o.Has(key)) return;
  const tinygltf::Value& v = o.Get(key);
  if (!v.IsArray() || v.ArrayLen() != 2) throw InvalidInput(at + " " + key + " is not 2 numbers");
  for (int i = 0; i < 2; ++i) out[i] = number(v.Get(i), at + " " + key);
}

UvTransform uv_transform(const tinygltf::TextureInfo& info, std::string_view name,
                         const std::string& at) {
  UvTransform t;
  auto it = info.extensions.find("KHR_texture_transform");
  if (it == info.extensions.end()) return t;
  const tinygltf::Value& o = it->second;
  const std::string where = std::string(name) + ": " + at + " KHR_texture_transform";
  if (!o.IsObject()) throw InvalidInput(where + " is not an object");
  pair(o, "offset", t.offset, where);
  pair(o, "scale", t.scale, where);
  if (o.Has("rotation")) t.rotation = number(o.Get("rotation"), where + " rotation");
  if (o.Has("texCoord")) {
    const double c = number(o.Get("texCoord"), where + " texCoord");
    if (c < 0 || c > 31 || c != std::floor(c)) throw InvalidInput(where + " texCoord is invalid");
    t.tex_coord = int(c);
  }
  return t;
}

bool is_white(const std::array<float, 3>& c) { return c[0] == 1 && c[1] == 1 && c[2] == 1; }

}  // namespace

std::string percent_decoded(const std::string& uri) {
  std::string out;
  for (size_t i = 0; i < uri.size(); ++i) {
    const auto hex = [](char c) {
      return c >= '0' && c <= '9'                     ? c - '0'
             : (c | 0x20) >= 'a' && (c | 0x20) <= 'f' ? (c | 0x20) - 'a' + 10
                                                      : -1;
    };
    if (uri[i] == '%' && i + 2 < uri.size() && hex(uri[i + 1]) >= 0 && hex(uri[i + 2]) >= 0) {
      out += char(hex(uri[i + 1]) * 16 + hex(uri[i + 2]));
      i += 2;
    } else {
      out += uri[i];
    }
  }
  return out;
}

ColourReader::ColourReader(const tinygltf::Model& m, std::string_view name,
                           const GltfReadParams& params)
    : m_(m), name_(name), params_(params), texture_of_image_(m.images.size(), -1) {}

TextureImage ColourReader::decode_image(int image) const {
  const tinygltf::Image& img = m_.images[size_t(image)];
  const std::string what = "image " + std::to_string(image);
  const std::string source = std::string(name_) + ": " + what;
  if (img.bufferView >= 0) {  // GLB or buffer: checked here, tinygltf does not
    if (size_t(img.bufferView) >= m_.bufferViews.size())
      fail(name_, what + " names a buffer view that does not exist");
    const tinygltf::BufferView& bv = m_.bufferViews[size_t(img.bufferView)];
    if (bv.buffer < 0 || size_t(bv.buffer) >= m_.buffers.size())
      fail(name_, what + ": its buffer view names a buffer that does not exist");
    const std::vector<unsigned char>& b = m_.buffers[size_t(bv.buffer)].data;
    if (bv.byteOffset > b.size() || bv.byteLength > b.size() - bv.byteOffset)
      fail(name_, what + ": its buffer view lies beyond its buffer");
    return decode_texture({reinterpret_cast<const char*>(b.data() + bv.byteOffset), bv.byteLength},
                          source, params_.texture);
  }
  if (!img.uri.empty()) {  // an external file: only beside the glTF, by the map_Kd rules
    if (params_.asset_dir.empty())
      fail(name_, what + " names the external file '" + img.uri.substr(0, 120) +
                      "'; only embedded images can be read here");
    const auto path = mesh_input::resolve_asset(params_.asset_dir, percent_decoded(img.uri), what,
                                                std::string(name_));
    return read_texture(path, source + " '" + img.uri.substr(0, 120) + "'", params_.texture);
  }
  // A data: URI, decoded by tinygltf and kept as is by the image callback (gltf_container.cpp).
  return decode_texture({reinterpret_cast<const char*>(img.image.data()), img.image.size()}, source,
                        params_.texture);
}

int32_t ColourReader::texture(int index, SurfaceColour& c) {
  if (index < 0 || size_t(index) >= m_.textures.size())
    fail(name_,
         "baseColorTexture names texture " + std::to_string(index) + ", which does not exist");
  const int image = m_.textures[size_t(index)].source;
  if (image < 0 || size_t(image) >= m_.images.size())
    fail(name_, "texture " + std::to_string(index) +
                    " has no PNG or JPEG image (its source is missing or out of range)");
  int32_t& slot = texture_of_image_[size_t(image)];
  if (slot >= 0) return slot;
  TextureImage t = decode_image(image);
  total_pixels_ += uint64_t(t.width) * t.height;
  if (total_pixels_ > params_.max_texture_pixels)
    fail(name_, "its textures hold more than " + std::to_string(params_.max_texture_pixels) +
                    " pixels together");
  slot = int32_t(c.textures.size());
  c.textures.push_back(std::move(t));
  ++images_used_;
  return slot;
}

std::vector<std::array<float, 2>> ColourReader::texcoords(const tinygltf::Primitive& p,
                                                          const tinygltf::TextureInfo& info,
                                                          size_t n, const std::string& at) {
  const UvTransform tr = uv_transform(info, name_, at);
  const int set = tr.tex_coord >= 0 ? tr.tex_coord : info.texCoord;
  const std::string key = "TEXCOORD_" + std::to_string(set);
  auto it = p.attributes.find(key);
  if (set < 0 || it == p.attributes.end())
    fail(name_, at + " has a baseColorTexture on " + key + ", which the primitive lacks");
  const auto uv = read_floats(m_, it->second, {key.c_str(), 2, kColourComponents}, name_);
  if (uv.size() != 2 * n) fail(name_, at + ": " + key + " count differs from POSITION");
  const double c = std::cos(tr.rotation), s = std::sin(tr.rotation);
  std::vector<std::array<float, 2>> st(n);
  for (size_t v = 0; v < n; ++v) {
    const double u0 = uv[2 * v] * tr.scale[0], v0 = uv[2 * v + 1] * tr.scale[1];
    const double u1 = tr.offset[0] + c * u0 + s * v0, v1 = tr.offset[1] - s * u0 + c * v0;
    st[v] = {float(u1), float(1.0 - v1)};  // glTF's v runs down the image, our t up
  }
  return st;
}

void ColourReader::add_primitive(const tinygltf::Primitive& p, const std::string& at, size_t n,
                                 const std::vector<std::array<uint32_t, 3>>& kept,
                                 size_t triangles_before, SurfaceColour& c) {
  if (p.material >= 0 && size_t(p.material) >= m_.materials.size())
    fail(name_, at + " names material " + std::to_string(p.material) + ", which does not exist");
  std::array<float, 3> factor{1, 1, 1};
  const tinygltf::TextureInfo* info = nullptr;
  if (p.material >= 0) {
    const tinygltf::PbrMetallicRoughness& pbr =
        m_.materials[size_t(p.material)].pbrMetallicRoughness;
    if (pbr.baseColorFactor.size() != 4) fail(name_, at + ": baseColorFactor is not 4 numbers");
    for (size_t k = 0; k < 3; ++k) {
      if (!std::isfinite(pbr.baseColorFactor[k]))
        fail(name_, at + ": baseColorFactor is not finite");
      factor[k] = float(std::clamp(pbr.baseColorFactor[k], 0.0, 1.0));
    }
    if (pbr.baseColorTexture.index >= 0) info = &pbr.baseColorTexture;
  }
  const int ca = p.attributes.count("COLOR_0") ? p.attributes.at("COLOR_0") : -1;
  if (ca < 0 && info == nullptr && is_white(factor) && c.empty()) return;  // no colour so far
  std::vector<float> rgb;
  int comps = 3;
  if (ca >= 0) {
    accessor_count(m_, ca, "COLOR_0", name_);
    comps = m_.accessors[size_t(ca)].type == TINYGLTF_TYPE_VEC4 ? 4 : 3;
    rgb = read_floats(m_, ca, {"COLOR_0", comps, kColourComponents}, name_);
    if (rgb.size() != size_t(comps) * n) fail(name_, at + ": COLOR_0 count differs from POSITION");
  }
  int32_t tex = -1;
  std::vector<std::array<float, 2>> st;
  if (info != nullptr) {
    st = texcoords(p, *info, n, at);
    tex = texture(info->index, c);
  }
  if (c.empty()) c.corner_rgb.assign(3 * triangles_before, {1, 1, 1});  // earlier: uncoloured
  const bool with_texture = tex >= 0 || !c.triangle_texture.empty();
  if (tex >= 0 && c.triangle_texture.empty()) {  // earlier triangles: untextured
    c.triangle_texture.assign(triangles_before, -1);
    c.corner_st.assign(3 * triangles_before, {0, 0});
  }
  for (const auto& t : kept) {
    for (uint32_t v : t) {
      std::array<float, 3> corner = factor;
      for (size_t k = 0; k < 3 && ca >= 0; ++k)
        corner[k] *= std::clamp(rgb[size_t(comps) * v + k], 0.0f, 1.0f);
      c.corner_rgb.push_back(corner);
      if (with_texture) c.corner_st.push_back(tex >= 0 ? st[v] : std::array<float, 2>{0, 0});
    }
    if (with_texture) c.triangle_texture.push_back(tex);
  }
}

}  // namespace stipple::gltf_detail
