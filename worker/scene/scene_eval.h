#pragma once
// Scene evaluation on the CPU: the reference pose of every object's triangles at time t of a clip,
// against which renderers are tested. Double precision throughout.
#include <array>
#include <string_view>
#include <vector>

#include "scene/scene.h"

namespace stipple {

struct PoseParams {
  int clip = -1;      // index into scene.clips; -1: the rest pose (no animation)
  double time = 0.0;  // seconds; clamped to each channel's first and last key, as glTF specifies
};

struct ScenePose {
  std::vector<Mat4> node_world;                        // per node
  std::vector<float> weights;                          // morph weights, as scene.default_weights
  std::vector<std::array<double, 3>> positions;        // per vertex, world space
  std::vector<std::array<double, 3>> face_normals;     // per triangle, unit; zero if degenerate
  std::vector<double> area_stretch;                    // per triangle sqrt(A_now / A_rest)
};

// The pose at `params.time` of clip `params.clip`:
// - node transforms: the rest TRS, with every animated property replaced by its channel's sample
//   (STEP: the key at or before t; LINEAR: lerp, slerp for rotations; CUBICSPLINE: the Hermite
//   spline of glTF's appendix C, rotations normalized); world = parent world * local;
// - vertices: rest position plus the weighted morph deltas, then skinned with the joint matrices
//   world(joint) * inverse_bind (weights as stored) or, when rigid, moved by the node's world;
// - per triangle the unit normal of the deformed triangle and sqrt(A_now / A_rest), 1 where the
//   rest area is zero.
// Precondition: `scene` as a reader returns it (rest_area filled). Throws InvalidInput for a clip
// index out of range.
ScenePose evaluate_scene(const Scene& scene, const PoseParams& params = {});

// Fills scene.rest_area from the rest pose. The readers call it last.
void compute_rest_areas(Scene& scene);

// The index of the clip named `name`; InvalidInput naming the known clips if there is none.
int find_clip(const Scene& scene, std::string_view name);

// Samples channel `c` of scene.channels at `time` into out[0 .. width).
void sample_channel(const Scene& scene, size_t c, double time, double* out);

}  // namespace stipple
