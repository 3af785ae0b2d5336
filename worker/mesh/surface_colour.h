#pragma once
// The colour of an input mesh's surface (issue 11): per-vertex colours (PLY red/green/blue, OBJ
// `v x y z r g b`), OBJ material colours (MTL `Kd`) and textures (MTL `map_Kd`, PNG or JPEG), as
// per-triangle-corner data aligned with TriangleMesh::triangles, and the albedo at a point given
// by (face, u, v) as PointHierarchy stores it. Empty for a mesh without colour.
#include <array>
#include <cstdint>
#include <vector>

#include "format/hierarchy.h"

namespace stipple {

// An image as stored in the file: 8-bit sRGB-encoded RGB, top row first.
struct TextureImage {
  uint32_t width = 0;
  uint32_t height = 0;
  std::vector<uint8_t> rgb;  // width * height * 3
};

struct SurfaceColour {
  // Three entries per triangle (corner k of triangle t at 3 t + k), linear RGB in [0, 1]: the
  // vertex colour, or the material's Kd, or white under a texture. Empty: the mesh has no colour.
  std::vector<std::array<float, 3>> corner_rgb;
  // Three entries per triangle, texture coordinates (s, t), t = 0 at the image's bottom row; empty
  // when no triangle is textured.
  std::vector<std::array<float, 2>> corner_st;
  std::vector<int32_t> triangle_texture;  // per triangle: index into textures, or -1 (empty: none)
  std::vector<TextureImage> textures;

  bool empty() const { return corner_rgb.empty(); }
};

// Linear value of an 8-bit sRGB code (IEC 61966-2-1), and back (rounded to nearest).
float srgb_to_linear(uint8_t code);
uint8_t linear_to_srgb(float linear);

// Linear RGB albedo at barycentrics (u, v) of triangle `face`: the corner colours interpolated,
// times the texture (bilinear between texel centres, wrapping, each texel decoded to linear
// before blending) at the interpolated texture coordinates. Precondition: !c.empty() and face a
// triangle index of the mesh `c` was built for.
std::array<float, 3> sample_albedo(const SurfaceColour& c, int32_t face, float u, float v);

// Fills points.albedo and points.colour from the albedo at each point's (face, uv); leaves both
// empty when `c` is empty. Deterministic (one pass in point order).
void colour_points(const SurfaceColour& c, PointHierarchy& points);

// Relative luminance of linear RGB (Rec. 709 weights), in [0, 1].
float luminance(const std::array<float, 3>& rgb);

}  // namespace stipple
