#pragma once
// A small glTF 2.0 writer for the tests: the tests build their assets (and, by editing the JSON or
// the bytes, their hostile variants) in code. One buffer; every accessor has its own buffer view,
// 4-byte aligned, with min/max where the validator asks for them.
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "format/triangle_mesh.h"

namespace stipple::test {

constexpr int kGlFloat = 5126, kGlUbyte = 5121, kGlUshort = 5123, kGlUint = 5125;
constexpr int kArrayBuffer = 34962, kElementArrayBuffer = 34963;

struct GltfDoc {
  nlohmann::json json;       // the asset; edit freely before writing
  std::vector<uint8_t> bin;  // the one buffer's bytes

  GltfDoc();
  // An accessor over `count` elements of `type` ("SCALAR", "VEC3", ...) taken from `bytes`;
  // `target` 0 gives a buffer view without a target. Returns the accessor index.
  int add_accessor(const void* bytes, size_t size, int component_type, const std::string& type,
                   size_t count, int target);
  // FLOAT accessors; with_min_max adds the bounds (POSITION and animation inputs need them).
  int add_floats(const std::vector<float>& v, const std::string& type, int target,
                 bool with_min_max);
  int add_indices(const std::vector<uint32_t>& v);  // UNSIGNED_INT, ELEMENT_ARRAY_BUFFER
  int add_node(const nlohmann::json& node);         // returns the node index
  int add_mesh(const nlohmann::json& mesh);
  // A mesh of one TRIANGLES primitive from `m` (positions, indices) with optional extra attributes.
  int add_triangle_mesh(const TriangleMesh& m, const std::string& name,
                        const nlohmann::json& extra_attributes = nlohmann::json::object());
  // An animation channel sampling `path` of `node`: times (SCALAR) and values (flat floats).
  void add_channel(nlohmann::json& animation, int node, const std::string& path,
                   const std::vector<float>& times, const std::vector<float>& values,
                   const std::string& interpolation, const std::string& value_type);
  void set_scene_roots(const std::vector<int>& roots);
  // An image held in the buffer (a buffer view without target) with its MIME type; returns the
  // image index.
  int add_image(const std::string& bytes, const std::string& mime_type);

  std::vector<uint8_t> to_glb() const;
  // The buffer as a base64 data: URI, or, given a buffer_uri, as that file (write `bin` there).
  std::string to_gltf(const std::string& buffer_uri = {}) const;
};

// "data:<mime_type>;base64,..." of `bytes`.
std::string data_uri(const std::string& mime_type, const std::string& bytes);

void write_bytes(const std::filesystem::path& path, const std::vector<uint8_t>& bytes);
void write_text(const std::filesystem::path& path, const std::string& text);

}  // namespace stipple::test
