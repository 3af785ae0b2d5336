#pragma once
// `scene.glb` of a scene result (proto/scene-format.md, version 1): the objects' rest triangles as
// the hierarchies' `face` numbers them, with the node hierarchy, skins, morph targets and clips as
// the reader understood them, so that a renderer plays the scene from this file alone (the C++
// renderer reads it back with read_gltf, the viewer with three.js).
#include <cstdint>
#include <vector>

#include "scene/scene.h"

namespace stipple {

struct SceneGlbParams {
  // asset.generator of the file.
  const char* generator = "stippler scene_build";
  // KHR_draco_mesh_compression of every object's primitive (POSITION, JOINTS_0, WEIGHTS_0 and the
  // indices; morph targets stay uncompressed, as the extension defines no compression for them),
  // sequentially encoded so that vertex and triangle order are kept. false: plain accessors.
  bool draco = true;
  // POSITION quantization: each coordinate within L / (2^bits - 1) / 2, L the largest side of the
  // object's mesh-space bounding box (20 bits: 4.8e-7 L). Joints and weights are exact.
  int position_bits = 20;
};

struct SceneGlbResult {
  std::vector<uint8_t> bytes;  // the GLB file
};

// Encodes `scene` with only the triangles `kept[k]` of object k (object-local triangle numbers, in
// the order given: the hierarchy's face f of object k is triangle kept[k][f] of the scene's object
// k). Object k becomes mesh k (one TRIANGLES primitive, named after the object) on its node, which
// is renamed after the object; vertices the kept triangles do not use are left out. Every node
// keeps its index, transform and parent; nodes without an object have no mesh. Skins keep their
// joints and inverse bind matrices, clips their channels (weights channels of nodes that have no
// object with that many targets are left out). read_gltf of the result gives the same objects, in
// order with the same names, and the same pose at every time of every clip (float positions as
// stored). Throws Internal when `kept` does not have one list per object or names a triangle out of
// range.
SceneGlbResult build_scene_glb(const Scene& scene, const std::vector<std::vector<uint32_t>>& kept,
                               const SceneGlbParams& params = {});

}  // namespace stipple
