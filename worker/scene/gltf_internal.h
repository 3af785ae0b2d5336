#pragma once
// Internals of the glTF reader shared by its source files (not part of the engine's interface).
#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <unordered_set>
#include <vector>

#include "scene/tiny_gltf_private.h"

#include "errors/errors.h"
#include "mesh/texture_image.h"
#include "scene/gltf_reader.h"

namespace stipple::gltf_detail {

// Every refusal of the reader: InvalidInput "<name>: <problem>".
[[noreturn]] inline void fail(std::string_view name, const std::string& problem) {
  throw InvalidInput(std::string(name) + ": " + problem);
}

// "%20" and the like decoded (glTF URIs are URI references); malformed escapes are kept as is.
std::string percent_decoded(const std::string& uri);

// Checks the container (GLB chunks, JSON size and depth, buffer URIs, image buffer views) and
// parses it with tinygltf, whose file system callbacks open only the external buffer files found
// in params.asset_dir (none without one) and whose image callback decodes nothing.
tinygltf::Model load_model(std::span<const uint8_t> bytes, std::string_view name,
                           const GltfReadParams& params, SceneReadStats& stats);

// Replaces the accessors of every KHR_draco_mesh_compression primitive by accessors over its
// decoded Draco data (in a new buffer), after checking every count of the payload against them;
// the extension is then removed from the primitive (gltf_draco.cpp). Returns the bytes decoded.
uint64_t expand_draco_primitives(tinygltf::Model& m, std::string_view name,
                                 const GltfReadParams& params);

// What a use of an accessor accepts.
struct AccessorUse {
  const char* what;                  // for messages, e.g. "POSITION"
  int components;                    // 1 (SCALAR), 3 (VEC3), 4 (VEC4 or quaternion), 16 (MAT4)
  std::vector<int> component_types;  // TINYGLTF_COMPONENT_TYPE_*
};

// Reads accessor `index` as floats (count * components, normalized integers dequantized as glTF
// specifies) after checking it against its buffer view and buffer.
std::vector<float> read_floats(const tinygltf::Model& model, int index, const AccessorUse& use,
                               std::string_view name);
// Reads an accessor of unsigned integers (indices, joints) as uint32.
std::vector<uint32_t> read_uints(const tinygltf::Model& model, int index, const AccessorUse& use,
                                 std::string_view name);
// The element count of accessor `index` (checked to exist).
size_t accessor_count(const tinygltf::Model& model, int index, const char* what,
                      std::string_view name);

// Animations into scene.clips / channels / key arrays; call after objects are read.
void read_animations(const tinygltf::Model& model, std::string_view name, Scene& scene);

// The base colour of primitives (gltf_colour.cpp, issue 11): baseColorFactor times COLOR_0 per
// corner, and baseColorTexture (TEXCOORD_n after KHR_texture_transform) with its image decoded
// once, whatever number of textures and primitives share it.
class ColourReader {
 public:
  ColourReader(const tinygltf::Model& m, std::string_view name, const GltfReadParams& params);
  // Appends the colour of primitive `p` (n vertices; `kept` its triangles in primitive-local
  // vertex indices, as they enter Scene::triangles) to `c`, aligned with Scene::triangles:
  // nothing while no primitive so far had colour, else white and untextured corners for the
  // primitives without (filled in for the `triangles_before` earlier triangles on first colour).
  void add_primitive(const tinygltf::Primitive& p, const std::string& at, size_t n,
                     const std::vector<std::array<uint32_t, 3>>& kept, size_t triangles_before,
                     SurfaceColour& c);
  int64_t images_used() const { return images_used_; }

 private:
  TextureImage decode_image(int image) const;
  int32_t texture(int index, SurfaceColour& c);
  std::vector<std::array<float, 2>> texcoords(const tinygltf::Primitive& p,
                                              const tinygltf::TextureInfo& info, size_t n,
                                              const std::string& at);

  const tinygltf::Model& m_;
  std::string_view name_;
  const GltfReadParams& params_;
  std::vector<int32_t> texture_of_image_;  // per image: index into SurfaceColour::textures, or -1
  uint64_t total_pixels_ = 0;
  int64_t images_used_ = 0;
};

// `base` if unused, else base_2, base_3, ...; records the result in `used`.
std::string unique_name(const std::string& base, std::unordered_set<std::string>& used);

}  // namespace stipple::gltf_detail
