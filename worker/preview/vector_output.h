#pragma once
// Vector output of a stipple drawing (print): each stipple a circle of its drawn size, the visible
// edge pieces as one stroked path, the paper as the background.
#include <array>
#include <filesystem>
#include <string>

#include "preview/stipple_renderer.h"

namespace stipple::preview {

enum class VectorFormat { kSvg, kPdf };

struct VectorParams {
  double dpi = 96;  // pixels per inch: sets the physical page size (SVG width in mm, PDF in pt)
  std::array<float, 3> stipple_color{0.08f, 0.08f, 0.1f};
  std::array<float, 3> paper_color{1.0f, 1.0f, 1.0f};
  float edge_width_px = 1.0f;  // the 1-pixel GL lines of the sharp edges
};

// SVG: written directly, one <circle> per stipple (cx, cy, r in pixels of the viewBox, 2 decimals;
// fill-opacity for sub-pixel stipples), ~45 bytes a stipple. Cairo's SVG surface would write each
// circle as a four-Bezier <path> of ~230 bytes (over the 6 MB bound for 100K stipples, and not a
// circle in Inkscape). PDF: cairo's PDF surface (compressed), one filled arc per stipple.
// Both write to "<path>.tmp" and rename. Throws Internal when the file cannot be written.
void write_vector(const StippleShapes& shapes, const VectorParams& params, VectorFormat format,
                  const std::filesystem::path& path);

}  // namespace stipple::preview
