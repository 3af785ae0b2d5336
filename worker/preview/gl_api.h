#pragma once
// Internal to stipple_preview: the OSMesa context and the GL entry points, loaded through
// OSMesaGetProcAddress (so nothing depends on which library exports the GL symbols).
#define GL_GLEXT_PROTOTYPES 1
#include <GL/osmesa.h>

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace stipple::preview::gl {

#define STIPPLE_GL_FUNCTIONS(X)                                                                   \
  X(GetString)                                                                                    \
  X(GetError)                                                                                     \
  X(Viewport)                                                                                     \
  X(ClearColor)                                                                                   \
  X(Clear)                                                                                        \
  X(Enable)                                                                                       \
  X(Disable)                                                                                      \
  X(DepthFunc) X(DepthMask) X(BlendFunc) X(PolygonOffset) X(Finish) X(CreateShader) X(            \
      ShaderSource) X(CompileShader) X(GetShaderiv) X(GetShaderInfoLog) X(CreateProgram)          \
      X(AttachShader) X(LinkProgram) X(GetProgramiv) X(GetProgramInfoLog) X(DeleteShader) X(      \
          DeleteProgram) X(UseProgram) X(GetAttribLocation) X(GetUniformLocation) X(Uniform1i)    \
          X(Uniform1f) X(Uniform2f) X(Uniform3f) X(Uniform3fv) X(Uniform1fv) X(UniformMatrix4fv)  \
              X(GenBuffers) X(DeleteBuffers) X(BindBuffer) X(BufferData) X(GenVertexArrays)       \
                  X(DeleteVertexArrays) X(BindVertexArray) X(EnableVertexAttribArray)             \
                      X(DisableVertexAttribArray) X(VertexAttribPointer) X(VertexAttribDivisor)   \
                          X(VertexAttrib3f) X(DrawArrays) X(DrawArraysInstanced) X(DrawElements)  \
                              X(ReadPixels) X(GetIntegerv) X(TransformFeedbackVaryings)           \
                                  X(BeginTransformFeedback) X(EndTransformFeedback)               \
                                      X(BindBufferBase) X(GetBufferSubData) X(BindAttribLocation) \
                                          X(GenTextures) X(DeleteTextures) X(BindTexture)         \
                                              X(TexImage2D) X(TexParameteri) X(ActiveTexture)

struct Api {
// NOLINTNEXTLINE(bugprone-macro-parentheses): `name` is a declarator, it cannot be parenthesised
#define STIPPLE_GL_MEMBER(name) decltype(&::gl##name) name = nullptr;
  STIPPLE_GL_FUNCTIONS(STIPPLE_GL_MEMBER)
#undef STIPPLE_GL_MEMBER
};

// An OSMesa GL 3.3+ core context that renders into its own RGBA8 buffer (bottom row first).
// Throws Internal when no context can be created or an entry point is missing.
class Context {
 public:
  Context();
  ~Context();
  Context(const Context&) = delete;
  Context& operator=(const Context&) = delete;

  // Makes the context current on the calling thread with a width x height colour buffer.
  void make_current(int width, int height);
  const Api& api() const { return api_; }
  const std::vector<uint8_t>& pixels() const { return buffer_; }  // RGBA, bottom row first
  int width() const { return width_; }
  int height() const { return height_; }
  std::string renderer_name() const;
  // The largest framebuffer side GL takes (GL_MAX_VIEWPORT_DIMS, GL_MAX_RENDERBUFFER_SIZE); needs
  // the context current.
  int max_size() const;

 private:
  OSMesaContext ctx_ = nullptr;
  Api api_;
  std::vector<uint8_t> buffer_;
  int width_ = 0, height_ = 0;
};

// The desktop preamble the worker prepends to the shared shader sources.
inline constexpr const char* kDesktopPreamble = "#version 330 core\n";

// Link-time options of a program: vertex outputs captured by transform feedback (interleaved, in
// this order) and attribute locations fixed before linking.
struct ProgramOptions {
  std::vector<const char*> feedback_varyings;
  std::vector<std::pair<const char*, GLint>> attribute_locations;
};

// Compiles and links a program from the shared shader sources with `preamble` prepended.
// Throws Internal with the compiler log on failure.
GLuint build_program(const Api& gl, const char* vertex_source, const char* fragment_source,
                     const char* name, const char* preamble = kDesktopPreamble,
                     const ProgramOptions& options = {});

// Captures the varyings of the points `draw` issues into `out` by transform feedback (rasterizer
// off), reading exactly out.size() floats back. The caller binds its program and vertex array in
// `draw` (unbound afterwards). Used by the vector export and the deformation pass.
void capture_points(const Api& gl, std::vector<float>& out, const std::function<void()>& draw);

}  // namespace stipple::preview::gl
