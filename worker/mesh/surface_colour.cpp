#include "mesh/surface_colour.h"

#include <algorithm>
#include <cmath>

namespace stipple {
namespace {

struct SrgbTable {
  float to_linear[256];
  SrgbTable() {
    for (int i = 0; i < 256; ++i) {
      const double c = i / 255.0;
      to_linear[i] = float(c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4));
    }
  }
};

const SrgbTable& table() {
  static const SrgbTable t;
  return t;
}

// Texel (x, y) wrapped into the image, decoded to linear, added with weight w.
void add_texel(const TextureImage& img, int64_t x, int64_t y, float w, std::array<float, 3>& out) {
  const int64_t wd = img.width, ht = img.height;
  x = ((x % wd) + wd) % wd;
  y = ((y % ht) + ht) % ht;
  const uint8_t* p = img.rgb.data() + (size_t(y) * size_t(wd) + size_t(x)) * 3;
  const float* lut = table().to_linear;
  for (int k = 0; k < 3; ++k) out[k] += w * lut[p[k]];
}

std::array<float, 3> sample_texture(const TextureImage& img, float s, float t) {
  if (!std::isfinite(s) || !std::isfinite(t)) s = t = 0;
  // Texel centres at (i + 0.5) / width; t = 0 is the bottom row, row 0 the top.
  const double x = double(s - std::floor(s)) * img.width - 0.5;
  const double y = double(1.0f - (t - std::floor(t))) * img.height - 0.5;
  const double fx = std::floor(x), fy = std::floor(y);
  const float ax = float(x - fx), ay = float(y - fy);
  const auto ix = int64_t(fx), iy = int64_t(fy);
  std::array<float, 3> out{0, 0, 0};
  add_texel(img, ix, iy, (1 - ax) * (1 - ay), out);
  add_texel(img, ix + 1, iy, ax * (1 - ay), out);
  add_texel(img, ix, iy + 1, (1 - ax) * ay, out);
  add_texel(img, ix + 1, iy + 1, ax * ay, out);
  return out;
}

}  // namespace

float srgb_to_linear(uint8_t code) { return table().to_linear[code]; }

uint8_t linear_to_srgb(float linear) {
  const double l = std::clamp(double(linear), 0.0, 1.0);
  const double c = l <= 0.0031308 ? 12.92 * l : 1.055 * std::pow(l, 1.0 / 2.4) - 0.055;
  return uint8_t(std::lround(std::clamp(c, 0.0, 1.0) * 255.0));
}

float luminance(const std::array<float, 3>& rgb) {
  return std::clamp(0.2126f * rgb[0] + 0.7152f * rgb[1] + 0.0722f * rgb[2], 0.0f, 1.0f);
}

std::array<float, 3> sample_albedo(const SurfaceColour& c, int32_t face, float u, float v) {
  const size_t base = size_t(face) * 3;
  const float w0 = 1.0f - u - v;
  const auto& a = c.corner_rgb[base];
  const auto& b = c.corner_rgb[base + 1];
  const auto& d = c.corner_rgb[base + 2];
  std::array<float, 3> rgb{};
  for (int k = 0; k < 3; ++k) rgb[k] = w0 * a[k] + u * b[k] + v * d[k];
  if (!c.triangle_texture.empty() && c.triangle_texture[size_t(face)] >= 0) {
    const auto& sa = c.corner_st[base];
    const auto& sb = c.corner_st[base + 1];
    const auto& sd = c.corner_st[base + 2];
    const float s = w0 * sa[0] + u * sb[0] + v * sd[0];
    const float t = w0 * sa[1] + u * sb[1] + v * sd[1];
    const auto tex = sample_texture(c.textures[size_t(c.triangle_texture[size_t(face)])], s, t);
    for (int k = 0; k < 3; ++k) rgb[k] *= tex[k];
  }
  for (float& x : rgb) x = std::clamp(x, 0.0f, 1.0f);
  return rgb;
}

void colour_points(const SurfaceColour& c, PointHierarchy& points) {
  points.albedo.clear();
  points.colour.clear();
  if (c.empty()) return;
  const size_t n = points.size();
  points.albedo.resize(n);
  points.colour.resize(n);
  for (size_t i = 0; i < n; ++i) {
    const auto rgb = sample_albedo(c, points.face[i], points.uv[i][0], points.uv[i][1]);
    points.albedo[i] = uint8_t(std::lround(luminance(rgb) * 255.0f));
    for (int k = 0; k < 3; ++k) points.colour[i][size_t(k)] = linear_to_srgb(rgb[size_t(k)]);
  }
}

}  // namespace stipple
