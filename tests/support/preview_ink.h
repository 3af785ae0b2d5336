#pragma once
// Ink of a preview render (preview::Image) in world rectangles, for the tone tests that draw a
// plane face-on (colour_tone_test, gltf_colour_test). Ink = 1 - mean(R, G, B) / 255 on white.
// Header-only: the tests that use it link stipple_preview already.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>

#include "preview/stipple_renderer.h"

namespace stipple::test {

inline double ink_at(const preview::Image& img, int x, int y) {
  const uint8_t* p = &img.rgba[(size_t(y) * size_t(img.width) + size_t(x)) * 4];
  return 1.0 - (p[0] + p[1] + p[2]) / (3.0 * 255.0);
}

// Mean ink over the pixels whose centres fall in the world rectangle [x0,x1] x [y0,y1] at z = 0
// (a failure when it holds 500 pixels or fewer: the camera does not frame it).
inline double region_ink(const preview::Image& img, const preview::Camera& cam, double x0,
                         double x1, double y0, double y1) {
  const auto a = cam.project({float(x0), float(y1), 0});
  const auto b = cam.project({float(x1), float(y0), 0});
  double sum = 0;
  int n = 0;
  for (int y = std::max(0, int(std::ceil(a[1] - 0.5))); y < std::min(img.height, int(b[1] - 0.5));
       ++y)
    for (int x = std::max(0, int(std::ceil(a[0] - 0.5))); x < std::min(img.width, int(b[0] - 0.5));
         ++x) {
      sum += ink_at(img, x, y);
      ++n;
    }
  EXPECT_GT(n, 500);
  return n ? sum / n : 0;
}

}  // namespace stipple::test
