// StippleRenderer::shapes: the stipples of a render as circles, for vector output. The shader
// itself sizes them (the tone function lives once, in stipple.vert): the same program, linked a
// second time with its outputs captured by transform feedback, runs over the same visible
// prefixes; each stipple's centre is then tested against the depth buffer of the same depth pass.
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

// One captured vertex: gl_Position, v_offset, v_radius, v_ink, v_color (the varyings in this
// order).
constexpr int kFeedbackFloats = 11;
// Edge pieces are tested against the depth buffer every half pixel.
constexpr double kEdgeStepPx = 0.5;

// Window-space facts of one captured stipple; false when the shader dropped it or GL would clip it.
struct Placed {
  double x, y, z;
  double drawn;   // R' = max(R, 0.5): the dot GL rasterises
  double radius;  // R: the radius of the dot's ink
};
bool place(const float* f, int width, int height, Placed& out) {
  const double w = f[3], radius = f[6];
  if (!(radius > 0) || !(w > 0)) return false;
  // The captured vertex is corner (-1, -1), offset by -half_px pixels from the centre.
  const double half = -double(f[4]);
  const double cx = f[0] + half * 2.0 / width * w, cy = f[1] + half * 2.0 / height * w;
  const double z_ndc = f[2] / w;
  if (z_ndc < -1.0 || z_ndc > 1.0) return false;
  // v_ink = R^2 / (R'^2 + 1/12) (stipple.vert), so R follows from the two outputs.
  out = {(cx / w * 0.5 + 0.5) * width, (1.0 - (cy / w * 0.5 + 0.5)) * height, z_ndc * 0.5 + 0.5,
         radius, std::sqrt(double(f[7]) * (radius * radius + 1.0 / 12.0))};
  return true;
}

// Whether any fragment of the stipple (alpha > 0 within R' + 0.5) passes the depth test.
bool any_fragment_passes(const Placed& p, const std::vector<float>& depth, int width, int height) {
  const double reach = p.drawn + 0.5;
  const int x0 = std::max(0, int(std::floor(p.x - reach))),
            x1 = std::min(width - 1, int(p.x + reach));
  const int y0 = std::max(0, int(std::floor(p.y - reach))),
            y1 = std::min(height - 1, int(p.y + reach));
  for (int y = y0; y <= y1; ++y)
    for (int x = x0; x <= x1; ++x) {
      const double dx = x + 0.5 - p.x, dy = y + 0.5 - p.y;
      if (dx * dx + dy * dy < reach * reach && p.z < depth[size_t(y) * width + x]) return true;
    }
  return false;
}

}  // namespace

std::vector<float> StippleRenderer::Impl::depth_map(const Camera& full, const StippleParams& params,
                                                    int tile) {
  std::vector<float> depth(static_cast<size_t>(full.width) * full.height, 1.0f);
  if (!(params.depth_pass && has_mesh)) return depth;  // nothing occludes
  const gl::Api& gl = ctx.api();
  std::vector<float> part;
  for (int y0 = 0; y0 < full.height; y0 += tile)
    for (int x0 = 0; x0 < full.width; x0 += tile) {
      const int w = std::min(tile, full.width - x0), h = std::min(tile, full.height - y0);
      begin_depth_frame(tile_camera(full, x0, y0, w, h), params);
      part.resize(static_cast<size_t>(w) * h);
      gl.ReadPixels(0, 0, w, h, GL_DEPTH_COMPONENT, GL_FLOAT, part.data());
      for (int y = 0; y < h; ++y)  // GL rows run bottom up
        std::memcpy(depth.data() + static_cast<size_t>(y0 + y) * full.width + x0,
                    part.data() + static_cast<size_t>(h - 1 - y) * w, size_t(w) * sizeof(float));
    }
  return depth;
}

std::vector<float> StippleRenderer::Impl::capture(const Camera& cam, const StippleParams& params,
                                                  const std::vector<PrefixDraw>& draws, double q) {
  const gl::Api& gl = ctx.api();
  if (!feedback_program) {
    gl::ProgramOptions options;
    options.feedback_varyings = {"gl_Position", "v_offset", "v_radius", "v_ink", "v_color"};
    // The VAO's attributes are set up for the drawing program: use its locations (the colour
    // ones too: an attribute the VAO does not enable would read as 0, black paint).
    for (const char* a :
         {"a_corner", "a_position", "a_normal", "a_radius", "a_albedo", "a_colour"}) {
      const GLint at = gl.GetAttribLocation(stipple_program, a);
      if (at >= 0) options.attribute_locations.emplace_back(a, at);
    }
    feedback_program = gl::build_program(gl, shaders::kStippleVert, shaders::kStippleFrag,
                                         "stipple feedback", gl::kDesktopPreamble, options);
  }
  int64_t total = 0;
  for (const PrefixDraw& d : draws) total += d.count;
  std::vector<float> out(static_cast<size_t>(total) * kFeedbackFloats);
  if (total == 0) return out;
  set_stipple_uniforms(feedback_program, cam, params, q);
  gl::capture_points(gl, out, [&] {
    gl.BindVertexArray(stipple_vao);
    gl.BindBuffer(GL_ARRAY_BUFFER, point_vbo);
    // One vertex (corner (-1, -1)) per instance: one record per point, in draw order.
    for (const PrefixDraw& d : draws) {
      point_pointers(feedback_program, d.offset);
      gl.DrawArraysInstanced(GL_POINTS, 0, 1, static_cast<GLsizei>(d.count));
    }
  });
  if (GLenum err = gl.GetError(); err != GL_NO_ERROR)
    throw Internal("GL error " + std::to_string(err) + " while capturing stipples");
  return out;
}

namespace {

// The pieces of edge (a, b) in front of the depth buffer: the segment is sampled every half pixel,
// interpolated in clip space (linear along a 3D line), clipped at the near plane.
void visible_pieces(const std::array<double, 4>& ca, const std::array<double, 4>& cb,
                    const std::vector<float>& depth, int width, int height,
                    std::vector<EdgeSegment>& out) {
  double t0 = 0, t1 = 1;
  const double da = ca[2] + ca[3], db = cb[2] + cb[3];  // >= 0 in front of the near plane
  if (da < 0 && db < 0) return;
  if (da < 0) t0 = da / (da - db);
  if (db < 0) t1 = da / (da - db);
  auto at = [&](double t, double& x, double& y, double& z) {
    double c[4];
    for (int k = 0; k < 4; ++k) c[k] = ca[k] + (cb[k] - ca[k]) * t;
    x = (c[0] / c[3] * 0.5 + 0.5) * width;
    y = (1.0 - (c[1] / c[3] * 0.5 + 0.5)) * height;
    z = c[2] / c[3] * 0.5 + 0.5;
  };
  double xa, ya, za, xb, yb, zb;
  at(t0, xa, ya, za);
  at(t1, xb, yb, zb);
  const int steps = std::clamp(int(std::hypot(xb - xa, yb - ya) / kEdgeStepPx), 1, 1 << 16);
  bool open = false;
  EdgeSegment piece;
  for (int i = 0; i <= steps; ++i) {
    double x, y, z;
    at(t0 + (t1 - t0) * i / steps, x, y, z);
    const int px = int(std::floor(x)), py = int(std::floor(y));
    const bool inside = px >= 0 && py >= 0 && px < width && py < height;
    const bool seen = inside && z <= 1.0 && z < depth[size_t(py) * width + px] + 1e-6;
    if (seen && !open) piece = {float(x), float(y), float(x), float(y)}, open = true;
    if (seen) piece.x1 = float(x), piece.y1 = float(y);
    if ((!seen || i == steps) && open) {
      out.push_back(piece);
      open = false;
    }
  }
}

std::array<double, 4> to_clip(const M4& vp, const std::array<float, 3>& p) {
  std::array<double, 4> c{};
  for (int r = 0; r < 4; ++r)
    c[r] = double(vp[r]) * p[0] + double(vp[4 + r]) * p[1] + double(vp[8 + r]) * p[2] + vp[12 + r];
  return c;
}

}  // namespace

StippleShapes StippleRenderer::shapes(const ViewParams& view, const StippleParams& params,
                                      int tile) {
  const auto t0 = std::chrono::steady_clock::now();
  check_params(params);
  const Camera cam = camera(view);
  Impl& im = *impl_;
  const int size = tile > 0 ? std::min(tile, im.max_tile) : im.max_tile;
  StippleShapes out;
  out.width = view.width;
  out.height = view.height;
  out.coloured = params.ink_from_colour && im.has_colour;
  const std::vector<float> depth = im.depth_map(cam, params, size);
  const double q = params.fade > 0 ? params.fade : im.fade;
  const auto draws = visible_prefixes(im.chunks, im.chunk_radius, cam, params, q);
  const std::vector<float> fb = im.capture(cam, params, draws, q);
  for (size_t i = 0; i < fb.size(); i += kFeedbackFloats) {
    Placed p;
    if (!place(&fb[i], out.width, out.height, p)) continue;
    const double reach = p.drawn + 0.5;
    if (p.x + reach <= 0 || p.y + reach <= 0 || p.x - reach >= out.width ||
        p.y - reach >= out.height)
      continue;  // off the page
    ++out.sized;
    if (any_fragment_passes(p, depth, out.width, out.height)) ++out.drawn;
    const int px = int(std::floor(p.x)), py = int(std::floor(p.y));
    const bool centre_on_page = px >= 0 && py >= 0 && px < out.width && py < out.height;
    // A centre off the page has no depth sample: keep the stipple (its visible part is on the
    // page).
    if (centre_on_page && !(p.z < depth[size_t(py) * out.width + px])) continue;
    out.stipples.push_back(
        {float(p.x), float(p.y), float(p.radius), {fb[i + 8], fb[i + 9], fb[i + 10]}});
  }
  if (params.sharp_edges && im.has_mesh) {
    const M4 vp = multiply(cam.projection, cam.view);
    for (const auto& e : sharp_edges(im.mesh, params.edge_angle_deg))
      visible_pieces(to_clip(vp, im.mesh.positions[e[0]]), to_clip(vp, im.mesh.positions[e[1]]),
                     depth, out.width, out.height, out.edges);
  }
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

}  // namespace stipple::preview
