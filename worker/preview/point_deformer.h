#pragma once
// The deformation pass of scene rendering (proto/shaders/deform.vert): hierarchy points moved onto
// their faces' deformed corners on the GPU, read back by transform feedback. The renderers draw the
// result with the shared stipple shaders; the tests compare it with the CPU reference (scene_eval).
//
// Threading: a PointDeformer owns one GL context; use it from one thread at a time.
#include <array>
#include <memory>
#include <vector>

namespace stipple::preview {

// The points to deform, one entry each (all objects of a scene together).
struct DeformPoints {
  std::vector<uint32_t> face;            // into the faces of deform(); below 2^24
  std::vector<std::array<float, 2>> uv;  // barycentrics on it
  std::vector<float> radius;             // rest radius
  std::vector<float> side;               // +1, or -1 to flip the face's normal
};

struct DeformedPoints {
  std::vector<std::array<float, 3>> position, normal;
  std::vector<float> radius;  // rest radius * sqrt(A_now / A_rest)
};

class PointDeformer {
 public:
  // Uploads the points. Throws InvalidInput for arrays of different lengths or a face >= 2^24,
  // Internal when no GL context can be made.
  explicit PointDeformer(const DeformPoints& points);
  ~PointDeformer();
  PointDeformer(const PointDeformer&) = delete;
  PointDeformer& operator=(const PointDeformer&) = delete;

  // One frame: `corners` holds the deformed world corners of every face (3 per face, in face
  // order), `twice_rest_area` each face's doubled rest area (0: no stretch). Throws InvalidInput
  // when a point names a face beyond them, Internal on a GL error.
  DeformedPoints deform(const std::vector<std::array<float, 3>>& corners,
                        const std::vector<float>& twice_rest_area);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace stipple::preview
