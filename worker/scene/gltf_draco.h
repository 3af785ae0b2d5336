#pragma once
// KHR_draco_mesh_compression for glTF triangle primitives: the encoder scene.glb uses
// (proto/scene-format.md, "scene.glb"). The reader's side, which decodes such primitives of any
// input file, is internal to read_gltf (gltf_draco.cpp, gltf_internal.h).
#include <array>
#include <cstdint>
#include <span>
#include <vector>

namespace stipple {

struct DracoPrimitiveParams {
  // Quantization of POSITION: every coordinate is restored within half a step, L / (2^bits - 1) / 2
  // where L is the largest side of the primitive's bounding box (20 bits: 4.8e-7 L). In [2, 24].
  int position_bits = 20;
  // MESH_SEQUENTIAL_ENCODING keeps vertex i as vertex i and triangle f as triangle f (what
  // scene.glb needs: `face` numbers the triangles, morph targets stay aligned). false: edgebreaker,
  // smaller, but it reorders both (the tests use it, as most exporters do).
  bool sequential = true;
};

struct DracoPrimitiveInput {
  std::span<const std::array<float, 3>> positions;
  std::span<const std::array<uint32_t, 3>> triangles;  // indices into positions
  std::span<const std::array<uint16_t, 4>> joints;     // empty, or one per position
  std::span<const std::array<float, 4>> weights;       // empty, or one per position
};

// The attribute ids of the payload (the extension's `attributes`).
inline constexpr int kDracoPositionId = 0, kDracoJointsId = 1, kDracoWeightsId = 2;

struct DracoPrimitiveResult {
  std::vector<uint8_t> bytes;  // the Draco mesh: the extension's buffer view
  // The payload as a decoder gives it back (what the primitive's accessors must describe; the
  // input's counts and order when sequential):
  std::vector<std::array<float, 3>> positions;  // quantized
  std::vector<std::array<uint32_t, 3>> triangles;
  std::vector<std::array<uint16_t, 4>> joints;  // exact
  std::vector<std::array<float, 4>> weights;    // exact (not quantized)
};

// Encodes one primitive: POSITION (FLOAT VEC3, id 0), and when given JOINTS_0 (UNSIGNED_SHORT VEC4,
// id 1) and WEIGHTS_0 (FLOAT VEC4, id 2). Throws Internal when the input is inconsistent (sizes,
// an index out of range, a non-finite position) or Draco fails.
DracoPrimitiveResult encode_draco_primitive(const DracoPrimitiveInput& in,
                                            const DracoPrimitiveParams& params = {});

}  // namespace stipple
