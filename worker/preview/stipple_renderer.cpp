#include "preview/stipple_renderer.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <string>

#include "errors/errors.h"
#include "preview/render_math.h"
#include "preview/renderer_impl.h"
#include "preview/shader_sources.h"

namespace stipple::preview {

using namespace detail;

namespace {

void check_params(const StippleParams& p) {
  if (p.lights.size() > kMaxLights) throw InvalidInput("at most 4 lights");
  for (const Light& l : p.lights) {
    if (!(l.intensity >= 0.0f) || !std::isfinite(l.intensity))
      throw InvalidInput("light intensity must be >= 0");
    if (!(len3(to_v3(l.direction)) > 0.0)) throw InvalidInput("light direction must not be zero");
  }
  if (!(p.gamma > 0.0f) || !std::isfinite(p.gamma)) throw InvalidInput("gamma must be > 0");
  if (!(p.saturation >= 0.0f && p.saturation <= 1.0f))
    throw InvalidInput("saturation must be in [0, 1]");
  if (!(p.max_size_px > 0.0f && p.max_size_px <= 256.0f))
    throw InvalidInput("max stipple size must be in (0, 256] pixels");
  if (!(p.fade == 0.0f || (p.fade > 1.0f && p.fade <= 64.0f)))
    throw InvalidInput("fade must be 0 (automatic) or in (1, 64]");
  if (!(p.silhouette_threshold > 0.0f && p.silhouette_threshold <= 1.0f))
    throw InvalidInput("silhouette threshold must be in (0, 1]");
  if (!(p.edge_angle_deg >= 0.0f && p.edge_angle_deg < 180.0f))
    throw InvalidInput("edge angle must be in [0, 180) degrees");
}

Image read_back(const gl::Context& ctx) {
  Image img;
  img.width = ctx.width();
  img.height = ctx.height();
  img.rgba.resize(ctx.pixels().size());
  const size_t row = static_cast<size_t>(img.width) * 4;
  for (int y = 0; y < img.height; ++y)  // OSMesa's buffer is bottom row first
    std::memcpy(img.rgba.data() + static_cast<size_t>(y) * row,
                ctx.pixels().data() + static_cast<size_t>(img.height - 1 - y) * row, row);
  return img;
}

// Starts a frame: paper-coloured, depth cleared, depth test on, no blending or face culling.
void begin_frame(const gl::Api& gl, const ViewParams& view, const std::array<float, 3>& paper) {
  gl.Viewport(0, 0, view.width, view.height);
  gl.DepthMask(GL_TRUE);
  gl.ClearColor(paper[0], paper[1], paper[2], 1.0f);
  gl.Clear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
  gl.Enable(GL_DEPTH_TEST);
  gl.DepthFunc(GL_LESS);
  gl.Disable(GL_BLEND);
  gl.Disable(GL_CULL_FACE);
}

}  // namespace

void StippleRenderer::Impl::set_stipple_uniforms(const Camera& cam, const StippleParams& params,
                                                 double q) const {
  const gl::Api& gl = ctx.api();
  const auto& ink = params.stipple_color;
  // Opaque style: back-facing points are dropped by the shader (so a stipple just behind the
  // silhouette does not stick out of it).
  const bool shader_cull = params.depth_pass;
  gl.UseProgram(stipple_program);
  const GLuint sp = stipple_program;
  set_camera(sp, cam);
  set_lights(sp, params.lights, cam);
  gl.Uniform3f(loc(sp, "u_camera_position"), cam.eye[0], cam.eye[1], cam.eye[2]);
  gl.Uniform2f(loc(sp, "u_viewport"), float(cam.width), float(cam.height));
  gl.Uniform1f(loc(sp, "u_gamma"), params.gamma);
  gl.Uniform1f(loc(sp, "u_saturation"), params.saturation);
  gl.Uniform1f(loc(sp, "u_max_size"), params.max_size_px);
  gl.Uniform1f(loc(sp, "u_fade"), float(q));
  gl.Uniform1i(loc(sp, "u_silhouettes"), params.silhouettes ? 1 : 0);
  gl.Uniform1f(loc(sp, "u_silhouette_threshold"), params.silhouette_threshold);
  gl.Uniform1i(loc(sp, "u_cull_back"), shader_cull ? 1 : 0);
  gl.Uniform3f(loc(sp, "u_stipple_color"), ink[0], ink[1], ink[2]);
}

void StippleRenderer::Impl::draw_stipples(const Camera& cam, const StippleParams& params,
                                          StippleResult& result) {
  const double q = params.fade > 0 ? params.fade : fade;
  const std::vector<PrefixDraw> draws = visible_prefixes(chunks, chunk_radius, cam, params, q);
  if (draws.empty()) return;
  const gl::Api& gl = ctx.api();
  set_stipple_uniforms(cam, params, q);
  gl.DepthMask(GL_FALSE);
  gl.Enable(GL_BLEND);
  gl.BlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA);
  gl.BindVertexArray(stipple_vao);
  gl.BindBuffer(GL_ARRAY_BUFFER, point_vbo);
  const GLuint sp = stipple_program;
  const GLint pos = gl.GetAttribLocation(sp, "a_position");
  const GLint nor = gl.GetAttribLocation(sp, "a_normal");
  const GLint rad = gl.GetAttribLocation(sp, "a_radius");
  const GLsizei stride = kStride * sizeof(float);
  for (const PrefixDraw& d : draws) {
    const size_t base = static_cast<size_t>(d.offset) * stride;
    if (pos >= 0)
      gl.VertexAttribPointer(pos, 3, GL_FLOAT, GL_FALSE, stride,
                             reinterpret_cast<const void*>(base));
    if (nor >= 0)
      gl.VertexAttribPointer(nor, 3, GL_FLOAT, GL_FALSE, stride,
                             reinterpret_cast<const void*>(base + 3 * sizeof(float)));
    if (rad >= 0)
      gl.VertexAttribPointer(rad, 1, GL_FLOAT, GL_FALSE, stride,
                             reinterpret_cast<const void*>(base + 6 * sizeof(float)));
    gl.DrawArraysInstanced(GL_TRIANGLE_STRIP, 0, 4, static_cast<GLsizei>(d.count));
    result.points_submitted += d.count;
    ++result.chunks_drawn;
  }
  gl.Disable(GL_BLEND);
}

void StippleRenderer::Impl::draw_edges(const Camera& cam, const StippleParams& params) {
  const gl::Api& gl = ctx.api();
  const auto& ink = params.stipple_color;
  upload_edges(params.edge_angle_deg);
  gl.DepthMask(GL_FALSE);
  gl.UseProgram(mesh_program);
  set_camera(mesh_program, cam);
  set_lights(mesh_program, params.lights, cam);
  gl.Uniform3f(loc(mesh_program, "u_color"), ink[0], ink[1], ink[2]);
  gl.Uniform1i(loc(mesh_program, "u_shaded"), 0);
  gl.BindVertexArray(edge_vao);
  gl.DrawElements(GL_LINES, static_cast<GLsizei>(edge_index_count), GL_UNSIGNED_INT, nullptr);
}

StippleResult StippleRenderer::render(const ViewParams& view, const StippleParams& params) {
  check_params(params);
  const Camera cam = camera(view);
  const auto t0 = std::chrono::steady_clock::now();
  Impl& im = *impl_;
  im.ctx.make_current(view.width, view.height);
  const gl::Api& gl = im.ctx.api();
  const auto& paper = params.paper_color;
  begin_frame(gl, view, paper);

  const bool depth_pass = params.depth_pass && im.has_mesh;
  if (depth_pass) {
    // Paper-coloured occluder, pushed back so stipples and edge lines on it stay in front.
    gl.Enable(GL_POLYGON_OFFSET_FILL);
    gl.PolygonOffset(1.0f, 1.0f);
    im.draw_mesh(cam, paper, false, params.lights);
    gl.Disable(GL_POLYGON_OFFSET_FILL);
  }

  StippleResult result;
  result.chunks_total = static_cast<int>(im.chunks.size());
  im.draw_stipples(cam, params, result);
  if (params.sharp_edges && im.has_mesh) im.draw_edges(cam, params);
  gl.BindVertexArray(0);
  gl.Finish();
  if (GLenum err = gl.GetError(); err != GL_NO_ERROR)
    throw Internal("GL error " + std::to_string(err) + " while rendering stipples");
  result.image = read_back(im.ctx);
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return result;
}

Image StippleRenderer::render_shaded(const ViewParams& view, const StippleParams& params) {
  check_params(params);
  Impl& im = *impl_;
  if (!im.has_mesh) return render(view, params).image;
  const Camera cam = camera(view);
  im.ctx.make_current(view.width, view.height);
  const gl::Api& gl = im.ctx.api();
  begin_frame(gl, view, params.paper_color);
  im.draw_mesh(cam, {0.85f, 0.85f, 0.85f}, true, params.lights);
  gl.BindVertexArray(0);
  gl.Finish();
  if (GLenum err = gl.GetError(); err != GL_NO_ERROR)
    throw Internal("GL error " + std::to_string(err) + " while rendering the shaded view");
  return read_back(im.ctx);
}

void compile_shared_shaders(const std::string& preamble) {
  gl::Context ctx;
  const gl::Api& gl = ctx.api();
  GLuint a = gl::build_program(gl, shaders::kStippleVert, shaders::kStippleFrag, "stipple",
                               preamble.c_str());
  gl.DeleteProgram(a);
  GLuint b =
      gl::build_program(gl, shaders::kMeshVert, shaders::kMeshFrag, "mesh", preamble.c_str());
  gl.DeleteProgram(b);
}

}  // namespace stipple::preview
