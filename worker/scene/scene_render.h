#pragma once
// Drawing a scene result (proto/scene-format.md) at a time of a clip: the CPU evaluates the pose of
// scene.glb (scene_eval, the reference), the GPU moves every hierarchy point onto its deformed face
// (preview::PointDeformer, proto/shaders/deform.vert), and the shared stipple shaders draw them
// over a depth pass of the deformed triangles.
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "format/hierarchy.h"
#include "format/triangle_mesh.h"
#include "scene/scene.h"
#include "scene/scene_eval.h"

namespace stipple {

// A scene build folder as read back: scene.glb and each object's hierarchy.
struct SceneResult {
  Scene scene;                          // read_gltf of scene.glb
  std::vector<PointHierarchy> objects;  // objects/<k>/hierarchy.drc, positions at rest
  // scene.json objects[k].style: the object's default style from the build options (one of
  // stippled, transparent, shaded, hidden), empty when the build named none.
  std::vector<std::string> styles;
};

// Reads `dir`/scene.json (format "stipple-scene", version 1 or 2), scene.glb and every object's
// hierarchy.drc. Throws InvalidInput "<path>: <problem>" for a missing or foreign file, a version
// it does not know, a style that is none of the four, or a hierarchy whose faces scene.glb does
// not have.
SceneResult read_scene_result(const std::filesystem::path& dir);

// True when `dir` holds a scene result (has scene.json).
bool is_scene_result(const std::filesystem::path& dir);

// One frame of every object, in object order.
struct SceneFrame {
  PointHierarchy points;              // deformed, objects one after another
  std::vector<uint32_t> point_begin;  // object k's points: [point_begin[k], point_begin[k+1])
  TriangleMesh mesh;                  // deformed triangles of all objects, in face order
  std::vector<uint32_t> face_begin;   // likewise for the triangles
};

class SceneAnimator {
 public:
  // Uploads the points of `result` to the GPU deformation pass. Throws Internal without GL.
  explicit SceneAnimator(const SceneResult& result);
  ~SceneAnimator();
  SceneAnimator(const SceneAnimator&) = delete;
  SceneAnimator& operator=(const SceneAnimator&) = delete;

  // The frame at `pose` (clip index and seconds; scene_eval's rules).
  SceneFrame frame(const PoseParams& pose);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// The same frame computed on the CPU in double precision (scene_eval: the reference `stipple
// export` writes); `mesh` as in SceneAnimator::frame.
SceneFrame reference_frame(const SceneResult& result, const PoseParams& pose);

// Writes `frame`'s points as a binary little-endian PLY: float x y z nx ny nz radius, int object,
// int level, int face, float u v (`face` object-local, as in the hierarchy), with `comment` lines
// naming the clip and time. Internal when the file cannot be written.
void write_frame_ply(const SceneFrame& frame, const std::filesystem::path& path,
                     const std::string& comment);

// The points of `frame` sorted by radius, largest first (stable), as the stipple renderer needs
// them; `object_of` (when given) receives each sorted point's object.
PointHierarchy sorted_by_radius(const SceneFrame& frame, std::vector<int32_t>* object_of = nullptr);

}  // namespace stipple
