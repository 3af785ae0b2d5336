#include "gltf_writer.h"

#include <algorithm>
#include <cstring>
#include <fstream>
#include <stdexcept>

namespace stipple::test {
namespace {

std::string base64(const std::vector<uint8_t>& b) {
  static const char* k = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  for (size_t i = 0; i < b.size(); i += 3) {
    const uint32_t n = uint32_t(b[i]) << 16 | (i + 1 < b.size() ? uint32_t(b[i + 1]) << 8 : 0) |
                       (i + 2 < b.size() ? b[i + 2] : 0);
    out += k[n >> 18 & 63];
    out += k[n >> 12 & 63];
    out += i + 1 < b.size() ? k[n >> 6 & 63] : '=';
    out += i + 2 < b.size() ? k[n & 63] : '=';
  }
  return out;
}

void put_u32(std::vector<uint8_t>& out, uint32_t v) {
  for (int i = 0; i < 4; ++i) out.push_back(uint8_t(v >> (8 * i)));
}

int components(const std::string& type) {
  if (type == "SCALAR") return 1;
  if (type == "VEC2") return 2;
  if (type == "VEC3") return 3;
  if (type == "VEC4") return 4;
  return 16;  // MAT4
}

}  // namespace

GltfDoc::GltfDoc() {
  json = {{"asset", {{"version", "2.0"}, {"generator", "stippler tests"}}},
          {"scene", 0},
          {"scenes",
           nlohmann::json::array({nlohmann::json::object({{"nodes", nlohmann::json::array()}})})},
          {"nodes", nlohmann::json::array()},
          {"meshes", nlohmann::json::array()},
          {"accessors", nlohmann::json::array()},
          {"bufferViews", nlohmann::json::array()}};
}

int GltfDoc::add_accessor(const void* bytes, size_t size, int component_type,
                          const std::string& type, size_t count, int target) {
  while (bin.size() % 4 != 0) bin.push_back(0);
  nlohmann::json view = {{"buffer", 0}, {"byteOffset", bin.size()}, {"byteLength", size}};
  if (target != 0) view["target"] = target;
  const auto* p = static_cast<const uint8_t*>(bytes);
  bin.insert(bin.end(), p, p + size);
  json["bufferViews"].push_back(view);
  json["accessors"].push_back({{"bufferView", json["bufferViews"].size() - 1},
                               {"componentType", component_type},
                               {"count", count},
                               {"type", type}});
  return int(json["accessors"].size()) - 1;
}

int GltfDoc::add_floats(const std::vector<float>& v, const std::string& type, int target,
                        bool with_min_max) {
  const size_t c = size_t(components(type));
  const int a = add_accessor(v.data(), v.size() * 4, kGlFloat, type, v.size() / c, target);
  if (with_min_max) {
    std::vector<float> lo(c, 1e30f), hi(c, -1e30f);
    for (size_t i = 0; i < v.size(); ++i) {
      lo[i % c] = std::min(lo[i % c], v[i]);
      hi[i % c] = std::max(hi[i % c], v[i]);
    }
    json["accessors"][size_t(a)]["min"] = lo;
    json["accessors"][size_t(a)]["max"] = hi;
  }
  return a;
}

int GltfDoc::add_indices(const std::vector<uint32_t>& v) {
  return add_accessor(v.data(), v.size() * 4, kGlUint, "SCALAR", v.size(), kElementArrayBuffer);
}

int GltfDoc::add_node(const nlohmann::json& node) {
  json["nodes"].push_back(node);
  return int(json["nodes"].size()) - 1;
}

int GltfDoc::add_mesh(const nlohmann::json& mesh) {
  json["meshes"].push_back(mesh);
  return int(json["meshes"].size()) - 1;
}

int GltfDoc::add_triangle_mesh(const TriangleMesh& m, const std::string& name,
                               const nlohmann::json& extra_attributes) {
  std::vector<float> pos;
  for (const auto& p : m.positions) pos.insert(pos.end(), p.begin(), p.end());
  std::vector<uint32_t> idx;
  for (const auto& t : m.triangles) idx.insert(idx.end(), t.begin(), t.end());
  nlohmann::json attributes = extra_attributes;
  attributes["POSITION"] = add_floats(pos, "VEC3", kArrayBuffer, true);
  nlohmann::json primitive = {{"attributes", attributes}, {"indices", add_indices(idx)}};
  nlohmann::json mesh = {{"primitives", nlohmann::json::array({primitive})}};
  if (!name.empty()) mesh["name"] = name;
  return add_mesh(mesh);
}

void GltfDoc::add_channel(nlohmann::json& animation, int node, const std::string& path,
                          const std::vector<float>& times, const std::vector<float>& values,
                          const std::string& interpolation, const std::string& value_type) {
  const int in = add_floats(times, "SCALAR", 0, true);
  const int out = add_floats(values, value_type, 0, false);
  if (!animation.contains("samplers")) animation["samplers"] = nlohmann::json::array();
  if (!animation.contains("channels")) animation["channels"] = nlohmann::json::array();
  animation["samplers"].push_back(
      {{"input", in}, {"output", out}, {"interpolation", interpolation}});
  animation["channels"].push_back({{"sampler", animation["samplers"].size() - 1},
                                   {"target", {{"node", node}, {"path", path}}}});
}

void GltfDoc::set_scene_roots(const std::vector<int>& roots) { json["scenes"][0]["nodes"] = roots; }

int GltfDoc::add_image(const std::string& bytes, const std::string& mime_type) {
  while (bin.size() % 4 != 0) bin.push_back(0);
  json["bufferViews"].push_back(
      {{"buffer", 0}, {"byteOffset", bin.size()}, {"byteLength", bytes.size()}});
  bin.insert(bin.end(), bytes.begin(), bytes.end());
  if (!json.contains("images")) json["images"] = nlohmann::json::array();
  json["images"].push_back(
      {{"bufferView", json["bufferViews"].size() - 1}, {"mimeType", mime_type}});
  return int(json["images"].size()) - 1;
}

std::string data_uri(const std::string& mime_type, const std::string& bytes) {
  return "data:" + mime_type + ";base64," +
         base64(std::vector<uint8_t>(bytes.begin(), bytes.end()));
}

std::vector<uint8_t> GltfDoc::to_glb() const {
  nlohmann::json j = json;
  std::vector<uint8_t> data = bin;
  while (data.size() % 4 != 0) data.push_back(0);
  j["buffers"] = nlohmann::json::array({nlohmann::json::object({{"byteLength", data.size()}})});
  std::string text = j.dump();
  while (text.size() % 4 != 0) text += ' ';
  std::vector<uint8_t> out;
  put_u32(out, 0x46546C67);
  put_u32(out, 2);
  put_u32(out, uint32_t(12 + 8 + text.size() + 8 + data.size()));
  put_u32(out, uint32_t(text.size()));
  put_u32(out, 0x4E4F534A);
  out.insert(out.end(), text.begin(), text.end());
  put_u32(out, uint32_t(data.size()));
  put_u32(out, 0x004E4942);
  out.insert(out.end(), data.begin(), data.end());
  return out;
}

std::string GltfDoc::to_gltf(const std::string& buffer_uri) const {
  nlohmann::json j = json;
  const std::string uri =
      buffer_uri.empty() ? "data:application/octet-stream;base64," + base64(bin) : buffer_uri;
  j["buffers"] =
      nlohmann::json::array({nlohmann::json::object({{"byteLength", bin.size()}, {"uri", uri}})});
  return j.dump();
}

void write_bytes(const std::filesystem::path& path, const std::vector<uint8_t>& bytes) {
  std::ofstream out(path, std::ios::binary);
  out.write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
  if (!out) throw std::runtime_error("cannot write " + path.string());
}

void write_text(const std::filesystem::path& path, const std::string& text) {
  write_bytes(path, std::vector<uint8_t>(text.begin(), text.end()));
}

}  // namespace stipple::test
