#pragma once
// The camera of the stipple renderer: an orbit around the bounding sphere, as matrices.
#include <array>

#include "format/hierarchy.h"
#include "format/triangle_mesh.h"

namespace stipple::preview {

// Largest picture side in pixels; pictures larger than the GL limit are drawn in tiles.
inline constexpr int kMaxViewSize = 16384;

// The camera: orbits the bounding sphere's centre and looks at it, y up.
struct ViewParams {
  int width = 512;  // pixels, [1, kMaxViewSize]
  int height = 512;
  double azimuth_deg = 0;    // around +y; 0 looks from +z towards -z
  double elevation_deg = 0;  // above the xz plane, (-90, 90)
  double distance = 3.0;     // eye distance from the centre in bounding-sphere radii, > 0
  double fov_deg = 40.0;     // vertical field of view
};

// A camera as matrices (column-major, GL convention), for hosts and tests that need to project.
struct Camera {
  std::array<float, 16> view{};
  std::array<float, 16> projection{};
  std::array<float, 3> eye{};
  double near_plane = 0, far_plane = 0;
  int width = 0, height = 0;
  // Pixel position (x right, y DOWN from the top row, pixel centres at +0.5) and clip w of a point.
  std::array<double, 3> project(const std::array<float, 3>& p) const;
};

// The bounding sphere the camera orbits: centre of the bounding box, radius to the farthest point.
struct BoundingSphere {
  std::array<float, 3> centre{};
  float radius = 1.0f;
};

BoundingSphere bounding_sphere(const PointHierarchy& points, const TriangleMesh* mesh);
// Throws InvalidInput for a view out of range.
Camera make_camera(const ViewParams& view, const BoundingSphere& sphere);

// The camera that draws only the pixel rectangle [x0, x0 + w) x [y0, y0 + h) (y down from the top
// row) of `full` into a w x h framebuffer: the projection is scaled and shifted in clip space, so
// the shaders, given the tile's viewport, draw every stipple at the size it has in the full view
// (they read only projection[1][1] x viewport height, which the tile keeps).
Camera tile_camera(const Camera& full, int x0, int y0, int w, int h);

}  // namespace stipple::preview
