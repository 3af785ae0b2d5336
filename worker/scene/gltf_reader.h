#pragma once
// Reading glTF 2.0 (`.gltf` with data: URIs, `.glb`) into a Scene, with tinygltf, as untrusted
// input: nothing outside the given bytes is ever opened and every size is checked before use.
#include <cstdint>
#include <filesystem>
#include <span>
#include <string_view>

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
};

// Reads the default scene (scene 0 when none is named) of a glTF 2.0 asset:
// - every triangle primitive (TRIANGLES, TRIANGLE_STRIP, TRIANGLE_FAN) of every node that has a
//   mesh becomes part of that node's object; strips and fans are converted to triangles, and
//   triangles that repeat a corner index are dropped and counted; points and lines are skipped and
//   counted; images are ignored and counted;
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
// parents, a skin joint or JOINTS_0 value out of range, a scene without triangles. Sparse
// accessors are Unsupported.
SceneReadResult read_gltf(const std::filesystem::path& path, const GltfReadParams& params = {});

// The same on bytes in memory: a GLB when they start with "glTF", else glTF JSON. `name` is only
// used in messages. Safe to call on arbitrary bytes (the fuzzing entry point): every failure is a
// stipple::Error.
SceneReadResult read_gltf_from_bytes(std::span<const uint8_t> bytes, std::string_view name,
                                     const GltfReadParams& params = {});

}  // namespace stipple
