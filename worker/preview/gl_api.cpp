#include "preview/gl_api.h"

#include <algorithm>
#include <string>

#include "errors/errors.h"

namespace stipple::preview::gl {

namespace {

// A shader's compile or a program's link status: on failure the object is deleted and the
// driver's log thrown (the Shader* or Program* entry points of the same shape).
template <class GetIv, class GetLog, class Delete>
void throw_unless_ok(GLuint object, GLenum status, GetIv get_iv, GetLog get_log, Delete destroy,
                     const std::string& what) {
  GLint ok = 0;
  get_iv(object, status, &ok);
  if (ok) return;
  char log[4096] = {};
  get_log(object, sizeof log, nullptr, log);
  destroy(object);
  throw Internal(what + log);
}

GLuint compile(const Api& gl, GLenum type, const char* source, const char* name,
               const char* preamble) {
  GLuint shader = gl.CreateShader(type);
  const char* parts[2] = {preamble, source};
  gl.ShaderSource(shader, 2, parts, nullptr);
  gl.CompileShader(shader);
  throw_unless_ok(shader, GL_COMPILE_STATUS, gl.GetShaderiv, gl.GetShaderInfoLog, gl.DeleteShader,
                  std::string("shader ") + name + " does not compile: ");
  return shader;
}

}  // namespace

Context::Context() {
  const int attribs[] = {OSMESA_FORMAT,
                         OSMESA_RGBA,
                         OSMESA_DEPTH_BITS,
                         24,
                         OSMESA_STENCIL_BITS,
                         0,
                         OSMESA_ACCUM_BITS,
                         0,
                         OSMESA_PROFILE,
                         OSMESA_CORE_PROFILE,
                         OSMESA_CONTEXT_MAJOR_VERSION,
                         3,
                         OSMESA_CONTEXT_MINOR_VERSION,
                         3,
                         0};
  ctx_ = OSMesaCreateContextAttribs(attribs, nullptr);
  if (!ctx_) throw Internal("OSMesa: cannot create a GL 3.3 core context");
  // Entry points are only valid once a context is current.
  make_current(1, 1);
#define STIPPLE_GL_LOAD(name)                                                          \
  api_.name = reinterpret_cast<decltype(api_.name)>(OSMesaGetProcAddress("gl" #name)); \
  if (!api_.name) {                                                                    \
    OSMesaDestroyContext(ctx_);                                                        \
    throw Internal("OSMesa: missing GL entry point gl" #name);                         \
  }
  STIPPLE_GL_FUNCTIONS(STIPPLE_GL_LOAD)
#undef STIPPLE_GL_LOAD
}

Context::~Context() {
  if (ctx_) OSMesaDestroyContext(ctx_);
}

void Context::make_current(int width, int height) {
  if (width != width_ || height != height_ || buffer_.empty()) {
    buffer_.assign(static_cast<size_t>(width) * static_cast<size_t>(height) * 4, 0);
    width_ = width;
    height_ = height;
  }
  if (!OSMesaMakeCurrent(ctx_, buffer_.data(), GL_UNSIGNED_BYTE, width, height)) {
    throw Internal("OSMesa: cannot make the context current at " + std::to_string(width) + "x" +
                   std::to_string(height));
  }
}

int Context::max_size() const {
  GLint dims[2] = {0, 0};
  api_.GetIntegerv(GL_MAX_VIEWPORT_DIMS, dims);
  GLint renderbuffer = 0;
  api_.GetIntegerv(GL_MAX_RENDERBUFFER_SIZE, &renderbuffer);
  int m = std::min(dims[0], dims[1]);
  if (renderbuffer > 0) m = std::min(m, int(renderbuffer));
  return m > 0 ? m : 1024;
}

std::string Context::renderer_name() const {
  const GLubyte* s = api_.GetString(GL_RENDERER);
  const GLubyte* v = api_.GetString(GL_VERSION);
  return std::string(s ? reinterpret_cast<const char*>(s) : "?") + " / " +
         (v ? reinterpret_cast<const char*>(v) : "?");
}

GLuint build_program(const Api& gl, const char* vertex_source, const char* fragment_source,
                     const char* name, const char* preamble, const ProgramOptions& options) {
  GLuint vs = compile(gl, GL_VERTEX_SHADER, vertex_source, name, preamble);
  GLuint fs = compile(gl, GL_FRAGMENT_SHADER, fragment_source, name, preamble);
  GLuint program = gl.CreateProgram();
  gl.AttachShader(program, vs);
  gl.AttachShader(program, fs);
  for (const auto& [attribute, location] : options.attribute_locations)
    if (location >= 0) gl.BindAttribLocation(program, static_cast<GLuint>(location), attribute);
  if (!options.feedback_varyings.empty())
    gl.TransformFeedbackVaryings(program, static_cast<GLsizei>(options.feedback_varyings.size()),
                                 options.feedback_varyings.data(), GL_INTERLEAVED_ATTRIBS);
  gl.LinkProgram(program);
  gl.DeleteShader(vs);
  gl.DeleteShader(fs);
  throw_unless_ok(program, GL_LINK_STATUS, gl.GetProgramiv, gl.GetProgramInfoLog, gl.DeleteProgram,
                  std::string("program ") + name + " does not link: ");
  return program;
}

void capture_points(const Api& gl, std::vector<float>& out, const std::function<void()>& draw) {
  const auto bytes = GLsizeiptr(out.size() * sizeof(float));
  GLuint buffer = 0;
  gl.GenBuffers(1, &buffer);
  gl.BindBuffer(GL_TRANSFORM_FEEDBACK_BUFFER, buffer);
  gl.BufferData(GL_TRANSFORM_FEEDBACK_BUFFER, bytes, nullptr, GL_STATIC_READ);
  gl.BindBufferBase(GL_TRANSFORM_FEEDBACK_BUFFER, 0, buffer);
  gl.Enable(GL_RASTERIZER_DISCARD);
  gl.BeginTransformFeedback(GL_POINTS);
  draw();
  gl.EndTransformFeedback();
  gl.Disable(GL_RASTERIZER_DISCARD);
  gl.GetBufferSubData(GL_TRANSFORM_FEEDBACK_BUFFER, 0, bytes, out.data());
  gl.BindBufferBase(GL_TRANSFORM_FEEDBACK_BUFFER, 0, 0);
  gl.DeleteBuffers(1, &buffer);
  gl.BindVertexArray(0);
}

}  // namespace stipple::preview::gl
