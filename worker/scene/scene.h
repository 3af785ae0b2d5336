#pragma once
// A scene as the engine sees it, independent of any renderer and of the file it came from:
// objects of triangles in their mesh space, the node hierarchy that places them, skins, morph
// targets and animation clips. Structs of arrays; every index is into the arrays of this Scene.
//
// Conventions (shared by gltf_reader, obj_groups and scene_eval):
// - nodes keep the file's numbering; `order` lists every node parents-first;
// - an object's vertices are positions[vertex_begin, vertex_begin + vertex_count), in the space of
//   its mesh; its triangles are triangles[triangle_begin, ...), whose indices are into `positions`
//   (global, not object-local);
// - the rest pose is every node at its file transform and every morph weight at its default;
//   `rest_area` is each triangle's area in that pose (scene_eval computes it).
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "mesh/surface_colour.h"
#include "scene/transform.h"

namespace stipple {

enum class ChannelPath : uint8_t { Translation, Rotation, Scale, Weights };
enum class Interpolation : uint8_t { Linear, Step, CubicSpline };

struct SceneNodes {
  std::vector<std::string> name;
  std::vector<int32_t> parent;  // -1 for a root
  // Rest local transform: `matrix` when has_matrix (such a node is never animated), else T * R * S.
  std::vector<std::array<double, 3>> translation;
  std::vector<Quat> rotation;
  std::vector<std::array<double, 3>> scale;
  std::vector<uint8_t> has_matrix;
  std::vector<Mat4> matrix;
  std::vector<int32_t> order;  // every node, each parent before its children

  size_t size() const { return name.size(); }
};

struct SceneObjects {
  std::vector<std::string> name;  // unique within the scene
  std::vector<int32_t> node;      // the node that places the object (ignored when skinned)
  std::vector<int32_t> skin;      // -1: rigid, placed by its node's world transform
  std::vector<uint32_t> vertex_begin, vertex_count;
  std::vector<uint32_t> triangle_begin, triangle_count;
  // Morph targets: delta of target k at object vertex v is morph_deltas[morph_begin + k *
  // vertex_count + v]; default weight k is default_weights[weight_begin + k].
  std::vector<uint32_t> morph_begin, morph_count, weight_begin;

  size_t size() const { return name.size(); }
};

struct SceneSkins {
  std::vector<std::string> name;
  std::vector<uint32_t> joint_begin, joint_count;  // into joints / inverse_bind
  std::vector<int32_t> joints;                     // node indices
  std::vector<Mat4> inverse_bind;                  // one per entry of `joints`

  size_t size() const { return name.size(); }
};

struct SceneChannels {
  std::vector<int32_t> node;
  std::vector<ChannelPath> path;
  std::vector<Interpolation> interpolation;
  std::vector<uint32_t> key_begin, key_count;  // into key_times
  // Values of key i start at value_begin + i * stride, where stride = width (3 for CUBICSPLINE:
  // in-tangent, value, out-tangent, each `width` floats); width is 3, 4 or the morph target count.
  std::vector<uint32_t> value_begin, width;

  size_t size() const { return node.size(); }
};

struct SceneClips {
  std::vector<std::string> name;  // unique within the scene
  std::vector<double> duration;   // seconds: the latest key time of its channels
  std::vector<uint32_t> channel_begin, channel_count;

  size_t size() const { return name.size(); }
};

struct Scene {
  SceneNodes nodes;
  SceneObjects objects;
  SceneSkins skins;
  SceneClips clips;
  SceneChannels channels;

  // Per vertex (all objects).
  std::vector<std::array<float, 3>> positions;
  std::vector<std::array<uint16_t, 4>> joints;  // into the object's skin; empty if no skin at all
  std::vector<std::array<float, 4>> weights;    // likewise
  std::vector<std::array<float, 3>> morph_deltas;
  std::vector<float> default_weights;

  // Per triangle (all objects, counter-clockwise).
  std::vector<std::array<uint32_t, 3>> triangles;
  // Where each triangle comes from: its primitive's number within the object's mesh and its
  // number within that primitive's triangle list (as the primitive's mode numbers triangles).
  std::vector<uint32_t> source_primitive, source_triangle;
  std::vector<double> rest_area;
  // Base colour per triangle corner (issue 11; glTF materials and COLOR_0), aligned with
  // `triangles`; empty when the scene has no colour.
  SurfaceColour colour;

  // Animation keys (all channels).
  std::vector<float> key_times;
  std::vector<float> key_values;
};

// What a reader skipped or changed, for stats.json.
struct SceneReadStats {
  int64_t primitives_read = 0;        // triangle primitives (triangles, strips, fans)
  int64_t point_primitives_skipped = 0;
  int64_t line_primitives_skipped = 0;  // lines, line loops, line strips
  int64_t degenerate_dropped = 0;     // triangles with a repeated corner index
  int64_t images_ignored = 0;         // images no primitive's base colour uses
  int64_t images_used = 0;            // images decoded for a baseColorTexture
};

struct SceneReadResult {
  Scene scene;
  SceneReadStats stats;
};

}  // namespace stipple
