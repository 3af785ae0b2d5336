// The GL side of StippleRenderer: upload of the chunked points and the mesh, uniforms, mesh and
// edge draws.
#include <algorithm>
#include <cmath>
#include <string>

#include "errors/errors.h"
#include "preview/render_math.h"
#include "preview/renderer_impl.h"
#include "preview/shader_sources.h"

namespace stipple::preview {

using namespace detail;

void StippleRenderer::Impl::set_camera(GLuint program, const Camera& cam) const {
  const gl::Api& gl = ctx.api();
  gl.UniformMatrix4fv(loc(program, "u_view"), 1, GL_FALSE, cam.view.data());
  gl.UniformMatrix4fv(loc(program, "u_projection"), 1, GL_FALSE, cam.projection.data());
}

void StippleRenderer::Impl::set_lights(GLuint program, const std::vector<Light>& lights,
                                       const Camera& cam) const {
  const gl::Api& gl = ctx.api();
  float dirs[3 * kMaxLights] = {};
  float intensity[kMaxLights] = {};
  const M4& m = cam.view;
  const V3 s{m[0], m[4], m[8]}, u{m[1], m[5], m[9]}, back{m[2], m[6], m[10]};
  for (size_t i = 0; i < lights.size() && i < kMaxLights; ++i) {
    const V3 d = to_v3(lights[i].direction);
    V3 w = unit3({s[0] * d[0] + u[0] * d[1] + back[0] * d[2],
                  s[1] * d[0] + u[1] * d[1] + back[1] * d[2],
                  s[2] * d[0] + u[2] * d[1] + back[2] * d[2]});
    for (int k = 0; k < 3; ++k) dirs[3 * i + k] = float(w[k]);
    intensity[i] = lights[i].intensity;
  }
  gl.Uniform1i(loc(program, "u_light_count"),
               static_cast<GLint>(std::min<size_t>(lights.size(), kMaxLights)));
  gl.Uniform3fv(loc(program, "u_light_dir[0]"), kMaxLights, dirs);
  gl.Uniform1fv(loc(program, "u_light_intensity[0]"), kMaxLights, intensity);
}

void StippleRenderer::Impl::draw_mesh(const Camera& cam, std::array<float, 3> color, bool shaded,
                                      const std::vector<Light>& lights) {
  const gl::Api& gl = ctx.api();
  gl.UseProgram(mesh_program);
  set_camera(mesh_program, cam);
  set_lights(mesh_program, lights, cam);
  gl.Uniform3f(loc(mesh_program, "u_color"), color[0], color[1], color[2]);
  gl.Uniform1i(loc(mesh_program, "u_shaded"), shaded ? 1 : 0);
  gl.BindVertexArray(mesh_vao);
  gl.DrawElements(GL_TRIANGLES, static_cast<GLsizei>(mesh_index_count), GL_UNSIGNED_INT, nullptr);
}

StippleRenderer::StippleRenderer(const PointHierarchy& points, const TriangleMesh* mesh)
    : impl_(std::make_unique<Impl>()) {
  const size_t n = points.size();
  if (n == 0) throw InvalidInput("the hierarchy has no points");
  if (points.position.size() != n || points.normal.size() != n)
    throw InvalidInput("the hierarchy's arrays differ in length");
  for (size_t i = 0; i < n; ++i) {
    const auto& p = points.position[i];
    if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2]) ||
        !std::isfinite(points.radius[i]) || !(points.radius[i] >= 0.0f))
      throw InvalidInput("point " + std::to_string(i) + " has a non-finite position or radius");
    if (i > 0 && !(points.radius[i] <= points.radius[i - 1]))
      throw InvalidInput("the hierarchy is not sorted by radius (point " + std::to_string(i) + ")");
  }
  Impl& im = *impl_;
  im.sphere = bounding_sphere(points, mesh);
  im.fade = points.level.size() == n ? fade_from_level_counts(level_counts_of(points)) : 4.0f;
  ChunkedPoints chunked = chunk_points(points, im.sphere.centre);
  im.flip_normals = chunked.flip_normals;
  im.has_colour = points.albedo.size() == n;
  im.chunks = std::move(chunked.chunks);
  im.chunk_radius = std::move(chunked.radius);

  const gl::Api& gl = im.ctx.api();
  im.stipple_program =
      gl::build_program(gl, shaders::kStippleVert, shaders::kStippleFrag, "stipple");
  im.mesh_program = gl::build_program(gl, shaders::kMeshVert, shaders::kMeshFrag, "mesh");
  im.max_tile = std::min(kMaxTile, im.ctx.max_size());
  im.upload_points(chunked.data);
  if (mesh && !mesh->triangles.empty()) im.upload_mesh(*mesh);
  gl.BindVertexArray(0);
}

void StippleRenderer::Impl::upload_points(const std::vector<float>& data) {
  const gl::Api& gl = ctx.api();
  const float corners[8] = {-1, -1, 1, -1, -1, 1, 1, 1};
  gl.GenBuffers(1, &corner_vbo);
  gl.BindBuffer(GL_ARRAY_BUFFER, corner_vbo);
  gl.BufferData(GL_ARRAY_BUFFER, sizeof corners, corners, GL_STATIC_DRAW);
  gl.GenBuffers(1, &point_vbo);
  gl.BindBuffer(GL_ARRAY_BUFFER, point_vbo);
  gl.BufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(data.size() * sizeof(float)), data.data(),
                GL_STATIC_DRAW);
  gl.GenVertexArrays(1, &stipple_vao);
  gl.BindVertexArray(stipple_vao);
  GLint corner = gl.GetAttribLocation(stipple_program, "a_corner");
  if (corner >= 0) {
    gl.BindBuffer(GL_ARRAY_BUFFER, corner_vbo);
    gl.EnableVertexAttribArray(corner);
    gl.VertexAttribPointer(corner, 2, GL_FLOAT, GL_FALSE, 0, nullptr);
    gl.VertexAttribDivisor(corner, 0);
  }
  for (const char* name : {"a_position", "a_normal", "a_radius", "a_albedo", "a_colour"}) {
    GLint a = gl.GetAttribLocation(stipple_program, name);
    if (a < 0) continue;
    gl.EnableVertexAttribArray(a);
    gl.VertexAttribDivisor(a, 1);
  }
}

void StippleRenderer::Impl::upload_mesh(const TriangleMesh& m) {
  const gl::Api& gl = ctx.api();
  has_mesh = true;
  const size_t nv = m.positions.size();
  std::vector<V3> vn(nv, V3{0, 0, 0});
  std::vector<uint32_t> idx;
  idx.reserve(m.triangles.size() * 3);
  for (size_t t = 0; t < m.triangles.size(); ++t) {
    const auto& tri = m.triangles[t];
    if (tri[0] >= nv || tri[1] >= nv || tri[2] >= nv)
      throw InvalidInput("mesh triangle " + std::to_string(t) + " has a vertex index out of range");
    const V3 p0 = to_v3(m.positions[tri[0]]), p1 = to_v3(m.positions[tri[1]]),
             p2 = to_v3(m.positions[tri[2]]);
    const V3 fn = cross3(sub(p1, p0), sub(p2, p0));  // area weighted
    for (uint32_t v : tri) {
      for (int k = 0; k < 3; ++k) vn[v][k] += fn[k];
      idx.push_back(v);
    }
  }
  std::vector<float> verts(nv * 6);
  for (size_t v = 0; v < nv; ++v) {
    const V3 nn = unit3(vn[v]);
    for (int k = 0; k < 3; ++k) verts[v * 6 + k] = m.positions[v][k];
    for (int k = 0; k < 3; ++k) verts[v * 6 + 3 + k] = float(nn[k]);
  }
  mesh_index_count = static_cast<int64_t>(idx.size());
  gl.GenBuffers(1, &mesh_vbo);
  gl.BindBuffer(GL_ARRAY_BUFFER, mesh_vbo);
  gl.BufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(verts.size() * sizeof(float)),
                verts.data(), GL_STATIC_DRAW);
  auto mesh_attribs = [&]() {
    gl.BindBuffer(GL_ARRAY_BUFFER, mesh_vbo);
    GLint pa = gl.GetAttribLocation(mesh_program, "a_position");
    GLint na = gl.GetAttribLocation(mesh_program, "a_normal");
    if (pa >= 0) {
      gl.EnableVertexAttribArray(pa);
      gl.VertexAttribPointer(pa, 3, GL_FLOAT, GL_FALSE, 6 * sizeof(float), nullptr);
    }
    if (na >= 0) {
      gl.EnableVertexAttribArray(na);
      gl.VertexAttribPointer(na, 3, GL_FLOAT, GL_FALSE, 6 * sizeof(float),
                             reinterpret_cast<const void*>(3 * sizeof(float)));
    }
  };
  gl.GenVertexArrays(1, &mesh_vao);
  gl.BindVertexArray(mesh_vao);
  mesh_attribs();
  gl.GenBuffers(1, &mesh_ebo);
  gl.BindBuffer(GL_ELEMENT_ARRAY_BUFFER, mesh_ebo);
  gl.BufferData(GL_ELEMENT_ARRAY_BUFFER, static_cast<GLsizeiptr>(idx.size() * sizeof(uint32_t)),
                idx.data(), GL_STATIC_DRAW);
  gl.GenVertexArrays(1, &edge_vao);
  gl.BindVertexArray(edge_vao);
  mesh_attribs();
  gl.GenBuffers(1, &edge_ebo);
  gl.BindBuffer(GL_ELEMENT_ARRAY_BUFFER, edge_ebo);
  this->mesh = m;  // the caller's mesh need not outlive the renderer
}

StippleRenderer::~StippleRenderer() {
  if (!impl_) return;
  Impl& im = *impl_;
  const gl::Api& gl = im.ctx.api();
  im.ctx.make_current(std::max(im.ctx.width(), 1), std::max(im.ctx.height(), 1));
  GLuint buffers[] = {im.point_vbo, im.corner_vbo, im.mesh_vbo, im.mesh_ebo, im.edge_ebo};
  gl.DeleteBuffers(5, buffers);
  GLuint vaos[] = {im.stipple_vao, im.mesh_vao, im.edge_vao};
  gl.DeleteVertexArrays(3, vaos);
  gl.DeleteProgram(im.stipple_program);
  gl.DeleteProgram(im.mesh_program);
  if (im.feedback_program) gl.DeleteProgram(im.feedback_program);
}

const BoundingSphere& StippleRenderer::sphere() const { return impl_->sphere; }

void StippleRenderer::Impl::upload_edges(float angle_deg) {
  if (edge_angle_uploaded == angle_deg) return;
  const auto edges = sharp_edges(mesh, angle_deg);
  std::vector<uint32_t> idx;
  idx.reserve(edges.size() * 2);
  for (const auto& e : edges) {
    idx.push_back(e[0]);
    idx.push_back(e[1]);
  }
  const gl::Api& gl = ctx.api();
  gl.BindVertexArray(edge_vao);
  gl.BufferData(GL_ELEMENT_ARRAY_BUFFER, static_cast<GLsizeiptr>(idx.size() * sizeof(uint32_t)),
                idx.data(), GL_STATIC_DRAW);
  edge_index_count = static_cast<int64_t>(idx.size());
  edge_angle_uploaded = angle_deg;
}

}  // namespace stipple::preview
