// The deformation pass: one GL_POINTS vertex per point, rasteriser discard, outputs captured.
#include "preview/point_deformer.h"

#include <algorithm>

#include "errors/errors.h"
#include "preview/gl_api.h"
#include "preview/shader_sources.h"

namespace stipple::preview {
namespace {

constexpr int kCornerColumns = 1024;  // faces per texture row (deform.vert)
constexpr int kInputFloats = 5;       // face, u, v, radius, side
constexpr int kOutputFloats = 7;      // position, normal, radius

}  // namespace

struct PointDeformer::Impl {
  gl::Context ctx;
  GLuint program = 0, vao = 0, vbo = 0, texture = 0;
  size_t count = 0;
  uint32_t max_face = 0;
};

PointDeformer::PointDeformer(const DeformPoints& p) : impl_(std::make_unique<Impl>()) {
  const size_t n = p.face.size();
  if (p.uv.size() != n || p.radius.size() != n || p.side.size() != n)
    throw InvalidInput("deformation: point arrays of different lengths");
  std::vector<float> data(n * kInputFloats);
  for (size_t i = 0; i < n; ++i) {
    if (p.face[i] >= (1u << 24)) throw InvalidInput("deformation: more than 2^24 faces");
    impl_->max_face = std::max(impl_->max_face, p.face[i]);
    const float row[kInputFloats] = {float(p.face[i]), p.uv[i][0], p.uv[i][1], p.radius[i],
                                     p.side[i]};
    std::copy(row, row + kInputFloats, data.begin() + long(i * kInputFloats));
  }
  impl_->count = n;
  const gl::Api& gl = impl_->ctx.api();
  gl::ProgramOptions options;
  options.feedback_varyings = {"v_position", "v_normal", "v_radius"};
  impl_->program = gl::build_program(gl, shaders::kDeformVert, shaders::kDeformFrag, "deform",
                                     gl::kDesktopPreamble, options);
  gl.GenVertexArrays(1, &impl_->vao);
  gl.BindVertexArray(impl_->vao);
  gl.GenBuffers(1, &impl_->vbo);
  gl.BindBuffer(GL_ARRAY_BUFFER, impl_->vbo);
  gl.BufferData(GL_ARRAY_BUFFER, GLsizeiptr(data.size() * sizeof(float)), data.data(),
                GL_STATIC_DRAW);
  const GLsizei stride = kInputFloats * sizeof(float);
  const std::pair<const char*, int> attributes[] = {
      {"a_face", 1}, {"a_uv", 2}, {"a_radius", 1}, {"a_side", 1}};
  size_t offset = 0;
  for (const auto& [name, size] : attributes) {
    const GLint at = gl.GetAttribLocation(impl_->program, name);
    if (at >= 0) {
      gl.EnableVertexAttribArray(GLuint(at));
      gl.VertexAttribPointer(GLuint(at), size, GL_FLOAT, GL_FALSE, stride,
                             reinterpret_cast<const void*>(offset * sizeof(float)));
    }
    offset += size_t(size);
  }
  gl.BindVertexArray(0);
  gl.GenTextures(1, &impl_->texture);
}

PointDeformer::~PointDeformer() {
  const gl::Api& gl = impl_->ctx.api();
  gl.DeleteTextures(1, &impl_->texture);
  gl.DeleteBuffers(1, &impl_->vbo);
  gl.DeleteVertexArrays(1, &impl_->vao);
  gl.DeleteProgram(impl_->program);
}

DeformedPoints PointDeformer::deform(const std::vector<std::array<float, 3>>& corners,
                                     const std::vector<float>& twice_rest_area) {
  const size_t faces = twice_rest_area.size();
  if (corners.size() != 3 * faces) throw InvalidInput("deformation: 3 corners per face expected");
  if (impl_->count > 0 && impl_->max_face >= faces)
    throw InvalidInput("deformation: a point names face " + std::to_string(impl_->max_face) +
                       " of " + std::to_string(faces));
  Impl& m = *impl_;
  m.ctx.make_current(1, 1);
  const gl::Api& gl = m.ctx.api();
  const int rows = int(std::max<size_t>(1, (faces + kCornerColumns - 1) / kCornerColumns));
  std::vector<float> texels(size_t(rows) * kCornerColumns * 3 * 4, 0.0f);
  for (size_t f = 0; f < faces; ++f)
    for (size_t c = 0; c < 3; ++c) {
      float* t = &texels[(f * 3 + c) * 4];
      std::copy(corners[3 * f + c].begin(), corners[3 * f + c].end(), t);
      t[3] = c == 0 ? twice_rest_area[f] : 0.0f;
    }
  gl.ActiveTexture(GL_TEXTURE0);
  gl.BindTexture(GL_TEXTURE_2D, m.texture);
  gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
  gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
  gl.TexImage2D(GL_TEXTURE_2D, 0, GL_RGBA32F, 3 * kCornerColumns, rows, 0, GL_RGBA, GL_FLOAT,
                texels.data());
  gl.UseProgram(m.program);
  gl.Uniform1i(gl.GetUniformLocation(m.program, "u_corners"), 0);
  std::vector<float> out(m.count * kOutputFloats);
  DeformedPoints result;
  if (m.count > 0) {
    gl::capture_points(gl, out, [&] {
      gl.BindVertexArray(m.vao);
      gl.DrawArrays(GL_POINTS, 0, GLsizei(m.count));
    });
  }
  if (GLenum err = gl.GetError(); err != GL_NO_ERROR)
    throw Internal("GL error " + std::to_string(err) + " while deforming points");
  result.position.resize(m.count);
  result.normal.resize(m.count);
  result.radius.resize(m.count);
  for (size_t i = 0; i < m.count; ++i) {
    const float* o = &out[i * kOutputFloats];
    result.position[i] = {o[0], o[1], o[2]};
    result.normal[i] = {o[3], o[4], o[5]};
    result.radius[i] = o[6];
  }
  return result;
}

}  // namespace stipple::preview
