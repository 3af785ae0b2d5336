#pragma once
// Internal to stipple_preview: the GL state of a StippleRenderer (the points uploaded in chunks,
// the mesh, the two shared programs) and the steps of one frame.
#include <array>
#include <cstdint>
#include <vector>

#include "preview/gl_api.h"
#include "preview/point_chunks.h"
#include "preview/stipple_renderer.h"

namespace stipple::preview {

namespace detail {
// Throws InvalidInput for a style out of range.
void check_params(const StippleParams& p);
}  // namespace detail

// Tiles are at most this many pixels a side (4096^2 RGBA + depth is 128 MB), whatever GL allows.
inline constexpr int kMaxTile = 4096;

struct StippleRenderer::Impl {
  gl::Context ctx;
  BoundingSphere sphere;
  std::vector<detail::Chunk> chunks;
  std::vector<float> chunk_radius;  // radius per point, chunk order
  float fade = 4.0f;
  bool flip_normals = false;  // the points' normals face inwards
  bool has_mesh = false;
  bool has_colour = false;  // the points carry albedo (issue 11): Tone::Auto means Both
  int64_t mesh_index_count = 0;
  TriangleMesh mesh;  // private copy: sharp edges are found on demand for any angle

  GLuint stipple_program = 0, mesh_program = 0;
  GLuint point_vbo = 0, corner_vbo = 0, mesh_vbo = 0, mesh_ebo = 0, edge_ebo = 0;
  GLuint stipple_vao = 0, mesh_vao = 0, edge_vao = 0;
  int64_t edge_index_count = 0;
  float edge_angle_uploaded = -1.0f;
  int max_tile = 1024;          // largest frame side: GL limits, at most kMaxTile
  GLuint feedback_program = 0;  // the stipple program capturing its outputs (shapes())

  GLint loc(GLuint program, const char* name) const {
    return ctx.api().GetUniformLocation(program, name);
  }
  void upload_points(const std::vector<float>& data);
  void upload_mesh(const TriangleMesh& m);
  void set_lights(GLuint program, const std::vector<Light>& lights, const Camera& cam) const;
  void set_camera(GLuint program, const Camera& cam) const;
  void draw_mesh(const Camera& cam, std::array<float, 3> color, bool shaded,
                 const std::vector<Light>& lights);
  void upload_edges(float angle_deg);
  void set_stipple_uniforms(GLuint program, const Camera& cam, const StippleParams& params,
                            double q) const;
  void point_pointers(GLuint program, int64_t offset) const;
  void begin_depth_frame(const Camera& cam, const StippleParams& params);
  Image render_frame(const Camera& cam, const StippleParams& params, StippleResult& result);
  std::vector<float> depth_map(const Camera& full, const StippleParams& params, int tile);
  std::vector<float> capture(const Camera& cam, const StippleParams& params,
                             const std::vector<detail::PrefixDraw>& draws, double q);
  void draw_stipples(const Camera& cam, const StippleParams& params, StippleResult& result);
  void draw_edges(const Camera& cam, const StippleParams& params);
};

}  // namespace stipple::preview
