#pragma once
// The stipple renderer of the worker: the paper's view-dependent rendering function (section 4.7,
// extras of section 6) drawn offscreen with OSMesa, from the shared shaders in proto/shaders (their
// README.md is the contract this code implements on the CPU side).
//
// Threading: a StippleRenderer owns one GL context; use it from one thread at a time (each call
// makes its context current on the calling thread). Separate renderers may run in parallel.
#include <array>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "format/hierarchy.h"
#include "format/triangle_mesh.h"
#include "preview/camera.h"

namespace stipple::preview {

// 8-bit RGBA pixels, top row first.
struct Image {
  int width = 0;
  int height = 0;
  std::vector<uint8_t> rgba;
};

struct Light {
  // Direction towards the light in VIEW space (x right, y up, z towards the viewer), so a light
  // stays put on the picture when the camera orbits. Need not be unit length.
  std::array<float, 3> direction{-0.5f, 0.6f, 0.62f};
  float intensity = 1.0f;
};

// What the target darkness follows (u_tone, issue 11): the lighting, the surface colour's albedo,
// or their product. Auto: Both when the hierarchy has colour, Lighting otherwise.
enum class Tone { Auto, Lighting, Colour, Both };

// The look of the drawing (the uniforms of proto/shaders/README.md; defaults documented there).
struct StippleParams {
  std::vector<Light> lights{Light{}};  // up to 4
  float gamma = 1.0f;                  // darkness curve, tone = (1 - L)^gamma, > 0
  float saturation = 0.6f;             // maximum tone, [0, 1]
  float max_size_px = 3.0f;            // maximum stipple diameter, pixels, > 0
  float fade = 0.0f;                   // fade range q; 0 = from the hierarchy's level counts
  bool silhouettes = false;
  float silhouette_threshold = 0.3f;  // |N.V| below which a point is a silhouette point
  bool sharp_edges = false;
  float edge_angle_deg = 40.0f;  // dihedral angle above which an edge is drawn
  bool depth_pass = true;        // false: transparent layer (no mesh, back points drawn)
  // Visible prefix, frustum and normal-cone culling on the CPU; false submits every point (the
  // picture must not change: for tests and measurements).
  bool cpu_culling = true;
  std::array<float, 3> stipple_color{0.08f, 0.08f, 0.1f};
  std::array<float, 3> paper_color{1.0f, 1.0f, 1.0f};
  Tone tone = Tone::Auto;
  bool ink_from_colour = false;  // draw each stipple in its surface colour (needs colour)
};

struct StippleResult {
  Image image;
  // Instances sent to the GPU (after the prefix and chunk culling) and chunk draws, summed over the
  // tiles when the view is drawn in tiles (a chunk on two tiles counts twice).
  int64_t points_submitted = 0;
  int chunks_drawn = 0;
  int chunks_total = 0;
  double seconds = 0;  // wall time of the draw and read-back
};

// q = (N_0 / N_T)^(1/T) over the cumulative level counts, clamped to [2, 8]; 4 for one level.
float fade_from_level_counts(const std::vector<int64_t>& level_counts);
std::vector<int64_t> level_counts_of(const PointHierarchy& points);

// The sharp edges of a mesh: vertex index pairs of edges whose dihedral angle exceeds angle_deg,
// plus boundary and non-manifold edges. Sorted, deterministic.
std::vector<std::array<uint32_t, 2>> sharp_edges(const TriangleMesh& mesh, double angle_deg);

// One stipple as the PNG render draws it: centre in pixels (x right, y down from the top row) and
// radius R in pixels, whose disc pi R^2 is the ink the GL dot puts down (README of proto/shaders,
// step 9), as stipple.vert computes them (captured from the shader by transform feedback, not
// recomputed). Below half a pixel GL draws a fainter dot of radius 0.5 with the same ink.
struct Stipple {
  float x = 0, y = 0;
  float radius = 0;
  std::array<float, 3> colour{};  // its ink as the shader drew it (sRGB-encoded, [0, 1])
};

// A visible piece of a sharp or boundary edge, pixels (y down).
struct EdgeSegment {
  float x0 = 0, y0 = 0, x1 = 0, y1 = 0;
};

// What render() draws, as shapes, for vector output.
struct StippleShapes {
  int width = 0, height = 0;
  std::vector<Stipple> stipples;  // visible stipples, in draw order
  std::vector<EdgeSegment> edges;
  // Ink from colour (issue 11): each stipple's own `colour` is its ink; else every stipple has
  // the one stipple colour.
  bool coloured = false;
  int64_t sized = 0;  // stipples the shader gave a size > 0 on the page (before the depth test)
  // Of those, the stipples with at least one fragment passing the depth test: what the PNG shows.
  int64_t drawn = 0;
  double seconds = 0;
};

// Receives a picture drawn in horizontal strips, top strip first: `strip` is the full width and
// `strip.height` rows starting at row y0.
using StripSink = std::function<void(const Image& strip, int y0)>;

class StippleRenderer {
 public:
  // Uploads the points (split into spatial chunks, each in hierarchy order) and the mesh. `mesh`
  // may be null: then there is no depth pass and back-facing points are culled by normal only.
  // Preconditions: points sorted by radius, largest first (as PointHierarchy guarantees).
  // Throws InvalidInput for an empty hierarchy, Internal when no GL context can be made.
  StippleRenderer(const PointHierarchy& points, const TriangleMesh* mesh);
  ~StippleRenderer();
  StippleRenderer(const StippleRenderer&) = delete;
  StippleRenderer& operator=(const StippleRenderer&) = delete;

  const BoundingSphere& sphere() const;
  Camera camera(const ViewParams& view) const { return make_camera(view, sphere()); }

  // The stipple drawing. Views larger than max_tile_size() are drawn in tiles (the same picture).
  // Throws InvalidInput for parameters out of range.
  StippleResult render(const ViewParams& view, const StippleParams& params = {});
  // The same picture handed over in strips of at most `tile` rows (0 = max_tile_size()), so a
  // poster never needs to be held whole; result.image stays empty.
  StippleResult render_strips(const ViewParams& view, const StippleParams& params,
                              const StripSink& sink, int tile = 0);
  // The stipples and edge pieces of render(view, params): the stipples the shader sizes > 0 whose
  // centre passes the depth test of the same depth pass (tiled like render()).
  StippleShapes shapes(const ViewParams& view, const StippleParams& params = {}, int tile = 0);
  // The largest side of one GL frame here (GL limits, at most 4096 to bound memory).
  int max_tile_size() const;
  // The mesh, Lambert shaded in grey (the thumbnail); needs a mesh, else the points as dots.
  Image render_shaded(const ViewParams& view, const StippleParams& params = {});

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Compiles and links the shared programs (stipple, mesh) with `preamble` in a fresh context, e.g.
// the WebGL2 one "#version 300 es\nprecision highp float;\n" (llvmpipe accepts GLSL ES 3.00
// through ARB_ES3_compatibility), so a shader change that breaks the web viewer fails here.
// Throws Internal with the compiler log.
void compile_shared_shaders(const std::string& preamble);

// Writes an RGB PNG (alpha dropped). Throws Internal when the file cannot be written.
void write_png(const Image& image, const std::filesystem::path& path);

// An RGB PNG written row by row (for posters): rows go to "<path>.tmp", renamed by finish().
// Throws Internal when the file cannot be written.
class PngRowWriter {
 public:
  PngRowWriter(const std::filesystem::path& path, int width, int height, double dpi = 0);
  ~PngRowWriter();  // removes the temporary file unless finish() ran
  PngRowWriter(const PngRowWriter&) = delete;
  PngRowWriter& operator=(const PngRowWriter&) = delete;
  void write_rows(const Image& strip);  // strip.width == width; RGBA rows, top first
  void finish();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};
// Images side by side, top-aligned, padded with `background`.
Image side_by_side(const std::vector<Image>& images, std::array<uint8_t, 3> background);

}  // namespace stipple::preview
