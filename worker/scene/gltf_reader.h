#pragma once
// Reading glTF 2.0 (`.gltf` with data: URIs, `.glb`) into a Scene, with tinygltf, as untrusted
// input: nothing outside the given bytes is ever opened and every size is checked before use.
#include <cstdint>
#include <filesystem>
#include <span>
#include <string_view>

#include "mesh/texture_image.h"

#include "scene/scene.h"

namespace stipple {

struct GltfReadParams {
  // Largest file read_gltf() accepts; larger files are refused before reading (InvalidInput).
  uint64_t max_file_bytes = uint64_t(1) << 30;
  // Largest JSON text: a whole `.gltf`, or a `.glb`'s JSON chunk.
  uint64_t max_json_bytes = uint64_t(256) << 20;
  // Deepest nesting of JSON arrays and objects (a glTF needs about 8; extras may add some).
  int max_json_depth = 64;
  // Most triangles in the whole scene, after strips and fans are converted.
  uint64_t max_triangles = uint64_t(1) << 28;
  // The Scene may hold at most this many bytes per input byte, plus 16 MiB, as projected from the
  // accessor counts before anything is copied: glTF lets many nodes share one mesh, many morph
  // targets or channels share one accessor, so a small file could otherwise ask for terabytes.
  uint64_t max_bytes_per_input_byte = 32;
  // KHR_draco_mesh_compression: all compressed primitives together may decode to at most this
  // many bytes of vertices and indices per byte of their Draco data, plus 16 MiB (Draco at its
  // densest stores a vertex in well over 1/20 byte); decoded bytes then count as input bytes above.
  uint64_t max_bytes_per_draco_byte = 1024;
  // Colour (issue 11): baseColorFactor, baseColorTexture and COLOR_0 into Scene::colour. false:
  // colour is ignored, as before.
  bool read_colour = true;
  TextureParams texture;                            // limits of each image
  uint64_t max_texture_pixels = uint64_t(1) << 25;  // all images of one file together
  // Where external image and buffer files (a URI that is not data:) are looked up, by the rules
  // of MTL's map_Kd (mesh/asset_path.h: nothing absolute, no `..`, no symbolic links). read_gltf()
  // uses the file's folder when this is empty; read_gltf_from_bytes() with it empty refuses them.
  // Buffer files count as input bytes for max_bytes_per_input_byte; each is at most
  // max_file_bytes.
  std::filesystem::path asset_dir;
};

// Reads the default scene (scene 0 when none is named) of a glTF 2.0 asset:
// - every triangle primitive (TRIANGLES, TRIANGLE_STRIP, TRIANGLE_FAN) of every node that has a
//   mesh becomes part of that node's object; strips and fans are converted to triangles, and
//   triangles that repeat a corner index are dropped and counted; points and lines are skipped and
//   counted;
// - colour (when read_colour): each primitive's material baseColorFactor (linear RGB) times its
//   COLOR_0 (VEC3 or VEC4, float or normalized unsigned byte/short; alpha ignored), per corner,
//   and its baseColorTexture (PNG or JPEG, sRGB; TEXCOORD_<texCoord>, KHR_texture_transform's
//   offset, rotation, scale and texCoord; sampled with REPEAT wrapping whatever the sampler says)
//   into Scene::colour; empty when no primitive of the scene has any of them (or only white
//   factors). Images no primitive uses are never decoded and are counted as ignored;
// - objects are named after their node, else their mesh, else "object<node index>"; a repeated
//   name gets a suffix "_2", "_3", ...;
// - skins (JOINTS_0 / WEIGHTS_0, inverse bind matrices), morph targets (POSITION deltas, default
//   weights from the node or else the mesh) and every animation (node translation, rotation,
//   scale and morph weights; LINEAR, STEP, CUBICSPLINE) as a clip named after the animation
//   (else "clip<index>", made unique like objects).
// Refused (InvalidInput, one line "<name>: <problem>"): a buffer with any URI but a data: URI
// (the message names the URI), an accessor whose offset, count, stride or component type does not
// fit its buffer view, buffer or use, JSON deeper than max_json_depth or larger than
// max_json_bytes, GLB chunk lengths that disagree with the file, a node cycle or a node with two
// parents, a skin joint or JOINTS_0 value out of range, a scene without triangles; for colour, a
// material, texture or image index out of range, a texture coordinate set the primitive lacks,
// an image over the texture limits (by its declared size, before decoding), truncated or not PNG
// or JPEG, an external image that is missing or escapes asset_dir. Sparse accessors are
// Unsupported.
SceneReadResult read_gltf(const std::filesystem::path& path, const GltfReadParams& params = {});

// The same on bytes in memory: a GLB when they start with "glTF", else glTF JSON. `name` is only
// used in messages. Safe to call on arbitrary bytes (the fuzzing entry point): every failure is a
// stipple::Error.
SceneReadResult read_gltf_from_bytes(std::span<const uint8_t> bytes, std::string_view name,
                                     const GltfReadParams& params = {});

}  // namespace stipple
