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

void detail::check_params(const StippleParams& p) {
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

namespace {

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
void begin_frame(const gl::Api& gl, int width, int height, const std::array<float, 3>& paper) {
  gl.Viewport(0, 0, width, height);
  gl.DepthMask(GL_TRUE);
  gl.ClearColor(paper[0], paper[1], paper[2], 1.0f);
  gl.Clear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
  gl.Enable(GL_DEPTH_TEST);
  gl.DepthFunc(GL_LESS);
  gl.Disable(GL_BLEND);
  gl.Disable(GL_CULL_FACE);
}

}  // namespace

void StippleRenderer::Impl::set_stipple_uniforms(GLuint program, const Camera& cam,
                                                 const StippleParams& params, double q) const {
  const gl::Api& gl = ctx.api();
  const auto& ink = params.stipple_color;
  // Opaque style: back-facing points are dropped by the shader (so a stipple just behind the
  // silhouette does not stick out of it).
  const bool shader_cull = params.depth_pass;
  gl.UseProgram(program);
  const GLuint sp = program;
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
  const Tone tone =
      params.tone == Tone::Auto ? (has_colour ? Tone::Both : Tone::Lighting) : params.tone;
  gl.Uniform1i(loc(sp, "u_tone"), tone == Tone::Colour ? 1 : tone == Tone::Both ? 2 : 0);
  gl.Uniform1i(loc(sp, "u_ink_from_colour"), params.ink_from_colour && has_colour ? 1 : 0);
}

// Points the instance attributes at the first point of a chunk (no baseInstance in WebGL2).
void StippleRenderer::Impl::point_pointers(GLuint program, int64_t offset) const {
  const gl::Api& gl = ctx.api();
  const GLint pos = gl.GetAttribLocation(program, "a_position");
  const GLint nor = gl.GetAttribLocation(program, "a_normal");
  const GLint rad = gl.GetAttribLocation(program, "a_radius");
  const GLsizei stride = kStride * sizeof(float);
  const size_t base = static_cast<size_t>(offset) * stride;
  if (pos >= 0)
    gl.VertexAttribPointer(pos, 3, GL_FLOAT, GL_FALSE, stride, reinterpret_cast<const void*>(base));
  if (nor >= 0)
    gl.VertexAttribPointer(nor, 3, GL_FLOAT, GL_FALSE, stride,
                           reinterpret_cast<const void*>(base + 3 * sizeof(float)));
  if (rad >= 0)
    gl.VertexAttribPointer(rad, 1, GL_FLOAT, GL_FALSE, stride,
                           reinterpret_cast<const void*>(base + 6 * sizeof(float)));
  const GLint alb = gl.GetAttribLocation(program, "a_albedo");
  const GLint col = gl.GetAttribLocation(program, "a_colour");
  if (alb >= 0)
    gl.VertexAttribPointer(alb, 1, GL_FLOAT, GL_FALSE, stride,
                           reinterpret_cast<const void*>(base + 7 * sizeof(float)));
  if (col >= 0)
    gl.VertexAttribPointer(col, 3, GL_FLOAT, GL_FALSE, stride,
                           reinterpret_cast<const void*>(base + 8 * sizeof(float)));
}

void StippleRenderer::Impl::draw_stipples(const Camera& cam, const StippleParams& params,
                                          StippleResult& result) {
  const double q = params.fade > 0 ? params.fade : fade;
  const std::vector<PrefixDraw> draws = visible_prefixes(chunks, chunk_radius, cam, params, q);
  if (draws.empty()) return;
  const gl::Api& gl = ctx.api();
  set_stipple_uniforms(stipple_program, cam, params, q);
  gl.DepthMask(GL_FALSE);
  gl.Enable(GL_BLEND);
  gl.BlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA);
  gl.BindVertexArray(stipple_vao);
  gl.BindBuffer(GL_ARRAY_BUFFER, point_vbo);
  for (const PrefixDraw& d : draws) {
    point_pointers(stipple_program, d.offset);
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

void StippleRenderer::Impl::begin_depth_frame(const Camera& cam, const StippleParams& params) {
  ctx.make_current(cam.width, cam.height);
  const gl::Api& gl = ctx.api();
  const auto& paper = params.paper_color;
  begin_frame(gl, cam.width, cam.height, paper);
  if (params.depth_pass && has_mesh) {
    // Paper-coloured occluder, pushed back so stipples and edge lines on it stay in front; by a
    // slope factor in proportion to the stipple size (1 at the default 3 px), so the push is the
    // same in world units when a poster draws everything 10x larger (README of proto/shaders).
    gl.Enable(GL_POLYGON_OFFSET_FILL);
    gl.PolygonOffset(params.max_size_px / 3.0f, 1.0f);
    draw_mesh(cam, paper, false, params.lights);
    gl.Disable(GL_POLYGON_OFFSET_FILL);
  }
}

Image StippleRenderer::Impl::render_frame(const Camera& cam, const StippleParams& params,
                                          StippleResult& result) {
  begin_depth_frame(cam, params);
  const gl::Api& gl = ctx.api();
  draw_stipples(cam, params, result);
  if (params.sharp_edges && has_mesh) draw_edges(cam, params);
  gl.BindVertexArray(0);
  gl.Finish();
  if (GLenum err = gl.GetError(); err != GL_NO_ERROR)
    throw Internal("GL error " + std::to_string(err) + " while rendering stipples");
  return read_back(ctx);
}

StippleResult StippleRenderer::render(const ViewParams& view, const StippleParams& params) {
  check_params(params);
  const Camera cam = camera(view);
  const auto t0 = std::chrono::steady_clock::now();
  Impl& im = *impl_;
  StippleResult result;
  result.chunks_total = static_cast<int>(im.chunks.size());
  if (view.width <= im.max_tile && view.height <= im.max_tile) {
    result.image = im.render_frame(cam, params, result);
  } else {
    Image& out = result.image;
    out.width = view.width;
    out.height = view.height;
    out.rgba.resize(static_cast<size_t>(out.width) * out.height * 4);
    const StippleResult strips = render_strips(view, params, [&](const Image& strip, int y0) {
      std::memcpy(out.rgba.data() + static_cast<size_t>(y0) * out.width * 4, strip.rgba.data(),
                  strip.rgba.size());
    });
    result.points_submitted = strips.points_submitted;
    result.chunks_drawn = strips.chunks_drawn;
  }
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return result;
}

StippleResult StippleRenderer::render_strips(const ViewParams& view, const StippleParams& params,
                                             const StripSink& sink, int tile) {
  check_params(params);
  const Camera cam = camera(view);
  const auto t0 = std::chrono::steady_clock::now();
  Impl& im = *impl_;
  const int size = tile > 0 ? std::min(tile, im.max_tile) : im.max_tile;
  StippleResult result;
  result.chunks_total = static_cast<int>(im.chunks.size());
  Image strip;
  strip.width = view.width;
  for (int y0 = 0; y0 < view.height; y0 += size) {
    strip.height = std::min(size, view.height - y0);
    strip.rgba.assign(static_cast<size_t>(strip.width) * strip.height * 4, 0);
    for (int x0 = 0; x0 < view.width; x0 += size) {
      const int w = std::min(size, view.width - x0);
      const Image part = im.render_frame(tile_camera(cam, x0, y0, w, strip.height), params, result);
      for (int y = 0; y < part.height; ++y)
        std::memcpy(strip.rgba.data() + (static_cast<size_t>(y) * strip.width + x0) * 4,
                    part.rgba.data() + static_cast<size_t>(y) * part.width * 4,
                    static_cast<size_t>(part.width) * 4);
    }
    sink(strip, y0);
  }
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return result;
}

int StippleRenderer::max_tile_size() const { return impl_->max_tile; }

Image StippleRenderer::render_shaded(const ViewParams& view, const StippleParams& params) {
  check_params(params);
  Impl& im = *impl_;
  if (!im.has_mesh) return render(view, params).image;
  const Camera cam = camera(view);
  im.ctx.make_current(view.width, view.height);
  const gl::Api& gl = im.ctx.api();
  begin_frame(gl, view.width, view.height, params.paper_color);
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
