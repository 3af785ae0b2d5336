#include "preview/stipple_renderer.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>
#include <numeric>
#include <string>

#include <png.h>

#include "errors/errors.h"
#include "preview/gl_api.h"
#include "preview/shader_sources.h"

namespace stipple::preview {

namespace {

using V3 = std::array<double, 3>;
using M4 = std::array<float, 16>;  // column-major

constexpr double kPi = 3.14159265358979323846;
constexpr double kHexCell = 0.86602540378443864676;  // sqrt(3)/2, as in stipple.vert
constexpr int kMaxLights = 4;
constexpr int kStride = 7;  // floats per point: position, normal, radius

V3 sub(const V3& a, const V3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
double dot3(const V3& a, const V3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
V3 cross3(const V3& a, const V3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
double len3(const V3& a) { return std::sqrt(dot3(a, a)); }
V3 unit3(const V3& a) {
  double n = len3(a);
  return n > 0 ? V3{a[0] / n, a[1] / n, a[2] / n} : V3{0, 0, 0};
}
V3 to_v3(const std::array<float, 3>& a) { return {a[0], a[1], a[2]}; }

M4 multiply(const M4& a, const M4& b) {
  M4 r{};
  for (int c = 0; c < 4; ++c)
    for (int row = 0; row < 4; ++row) {
      double s = 0;
      for (int k = 0; k < 4; ++k) s += double(a[k * 4 + row]) * double(b[c * 4 + k]);
      r[c * 4 + row] = static_cast<float>(s);
    }
  return r;
}

// Gribb-Hartmann planes of a view-projection matrix, normalised: (a, b, c, d), inside >= 0.
std::array<std::array<double, 4>, 6> frustum_planes(const M4& m) {
  auto row = [&](int r) {
    return std::array<double, 4>{m[0 * 4 + r], m[1 * 4 + r], m[2 * 4 + r], m[3 * 4 + r]};
  };
  auto r0 = row(0), r1 = row(1), r2 = row(2), r3 = row(3);
  std::array<std::array<double, 4>, 6> planes{};
  for (int i = 0; i < 4; ++i) {
    planes[0][i] = r3[i] + r0[i];
    planes[1][i] = r3[i] - r0[i];
    planes[2][i] = r3[i] + r1[i];
    planes[3][i] = r3[i] - r1[i];
    planes[4][i] = r3[i] + r2[i];
    planes[5][i] = r3[i] - r2[i];
  }
  for (auto& p : planes) {
    double n = std::sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]);
    if (n > 0)
      for (double& v : p) v /= n;
  }
  return planes;
}

// A run of points that share a grid cell and a dominant normal direction, in hierarchy order.
struct Chunk {
  int64_t offset = 0;
  int64_t count = 0;
  V3 centre{};
  double radius = 0;        // bounding sphere of the positions
  V3 axis{};                // normal cone
  double cone_angle = kPi;  // half angle, radians
};

void check_params(const ViewParams& v) {
  if (v.width < 1 || v.width > 8192 || v.height < 1 || v.height > 8192)
    throw InvalidInput("view size " + std::to_string(v.width) + "x" + std::to_string(v.height) +
                       " is out of range [1, 8192]");
  if (!(std::abs(v.elevation_deg) < 90.0))
    throw InvalidInput("elevation must be in (-90, 90) degrees");
  if (!(v.distance > 0.0) || !std::isfinite(v.distance))
    throw InvalidInput("distance must be > 0 bounding-sphere radii");
  if (!std::isfinite(v.azimuth_deg)) throw InvalidInput("azimuth must be a finite angle");
  if (!(v.fov_deg > 1.0 && v.fov_deg < 170.0))
    throw InvalidInput("fov must be in (1, 170) degrees");
}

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

std::array<double, 3> Camera::project(const std::array<float, 3>& p) const {
  const M4 vp = multiply(projection, view);
  double c[4];
  for (int r = 0; r < 4; ++r)
    c[r] = vp[0 * 4 + r] * p[0] + vp[1 * 4 + r] * p[1] + vp[2 * 4 + r] * p[2] + vp[3 * 4 + r];
  double x = (c[0] / c[3] * 0.5 + 0.5) * width;
  double y = (1.0 - (c[1] / c[3] * 0.5 + 0.5)) * height;
  return {x, y, c[3]};
}

BoundingSphere bounding_sphere(const PointHierarchy& points, const TriangleMesh* mesh) {
  V3 lo{std::numeric_limits<double>::max(), std::numeric_limits<double>::max(),
        std::numeric_limits<double>::max()};
  V3 hi{-lo[0], -lo[1], -lo[2]};
  auto grow = [&](const std::array<float, 3>& p) {
    for (int i = 0; i < 3; ++i) {
      lo[i] = std::min(lo[i], double(p[i]));
      hi[i] = std::max(hi[i], double(p[i]));
    }
  };
  for (const auto& p : points.position) grow(p);
  if (mesh)
    for (const auto& p : mesh->positions) grow(p);
  BoundingSphere s;
  if (lo[0] > hi[0]) return s;
  V3 c{(lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, (lo[2] + hi[2]) / 2};
  double r2 = 0;
  auto farthest = [&](const std::array<float, 3>& p) {
    V3 d = sub(to_v3(p), c);
    r2 = std::max(r2, dot3(d, d));
  };
  for (const auto& p : points.position) farthest(p);
  if (mesh)
    for (const auto& p : mesh->positions) farthest(p);
  s.centre = {float(c[0]), float(c[1]), float(c[2])};
  s.radius = r2 > 0 ? float(std::sqrt(r2)) : 1.0f;
  return s;
}

Camera make_camera(const ViewParams& view, const BoundingSphere& sphere) {
  check_params(view);
  const double az = view.azimuth_deg * kPi / 180.0, el = view.elevation_deg * kPi / 180.0;
  const double R = sphere.radius, d = view.distance * R;
  const V3 c = to_v3(sphere.centre);
  const V3 dir{std::cos(el) * std::sin(az), std::sin(el), std::cos(el) * std::cos(az)};
  const V3 e{c[0] + d * dir[0], c[1] + d * dir[1], c[2] + d * dir[2]};
  const V3 f = unit3(sub(c, e));
  const V3 s = unit3(cross3(f, V3{0, 1, 0}));
  const V3 u = cross3(s, f);
  Camera cam;
  cam.width = view.width;
  cam.height = view.height;
  cam.eye = {float(e[0]), float(e[1]), float(e[2])};
  M4& m = cam.view;
  m = {};
  m[0] = float(s[0]), m[4] = float(s[1]), m[8] = float(s[2]), m[12] = float(-dot3(s, e));
  m[1] = float(u[0]), m[5] = float(u[1]), m[9] = float(u[2]), m[13] = float(-dot3(u, e));
  m[2] = float(-f[0]), m[6] = float(-f[1]), m[10] = float(-f[2]), m[14] = float(dot3(f, e));
  m[15] = 1;
  // Near plane just in front of the sphere (precision), far plane just behind it.
  cam.near_plane = std::max(0.9 * (d - R), 1e-3 * d);
  cam.far_plane = (d + R) * 1.01;
  const double t = 1.0 / std::tan(view.fov_deg * kPi / 360.0);
  const double aspect = double(view.width) / double(view.height);
  const double n = cam.near_plane, fa = cam.far_plane;
  M4& p = cam.projection;
  p = {};
  p[0] = float(t / aspect);
  p[5] = float(t);
  p[10] = float((fa + n) / (n - fa));
  p[11] = -1;
  p[14] = float(2 * fa * n / (n - fa));
  return cam;
}

std::vector<int64_t> level_counts_of(const PointHierarchy& points) {
  std::vector<int64_t> counts;
  for (int32_t l : points.level) {
    if (l < 0) continue;
    if (static_cast<size_t>(l) >= counts.size()) counts.resize(static_cast<size_t>(l) + 1, 0);
    ++counts[static_cast<size_t>(l)];
  }
  return counts;
}

float fade_from_level_counts(const std::vector<int64_t>& level_counts) {
  int top = -1;
  for (size_t l = 0; l < level_counts.size(); ++l)
    if (level_counts[l] > 0) top = static_cast<int>(l);
  if (top <= 0) return 4.0f;
  int64_t total = 0;
  for (int64_t c : level_counts) total += c;
  const double ratio = double(total) / double(level_counts[static_cast<size_t>(top)]);
  const double q = std::pow(ratio, 1.0 / top);
  return static_cast<float>(std::clamp(q, 2.0, 8.0));
}

std::vector<std::array<uint32_t, 2>> sharp_edges(const TriangleMesh& mesh, double angle_deg) {
  struct HalfEdge {
    uint32_t a, b, face;
  };
  std::vector<HalfEdge> edges;
  edges.reserve(mesh.triangles.size() * 3);
  std::vector<V3> normals(mesh.triangles.size());
  const size_t nv = mesh.positions.size();
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    const auto& tri = mesh.triangles[t];
    if (tri[0] >= nv || tri[1] >= nv || tri[2] >= nv)
      throw InvalidInput("mesh triangle " + std::to_string(t) + " has a vertex index out of range");
    const V3 p0 = to_v3(mesh.positions[tri[0]]), p1 = to_v3(mesh.positions[tri[1]]),
             p2 = to_v3(mesh.positions[tri[2]]);
    normals[t] = unit3(cross3(sub(p1, p0), sub(p2, p0)));
    for (int k = 0; k < 3; ++k) {
      uint32_t a = tri[k], b = tri[(k + 1) % 3];
      edges.push_back({std::min(a, b), std::max(a, b), static_cast<uint32_t>(t)});
    }
  }
  std::sort(edges.begin(), edges.end(), [](const HalfEdge& x, const HalfEdge& y) {
    return std::tie(x.a, x.b, x.face) < std::tie(y.a, y.b, y.face);
  });
  const double cos_limit = std::cos(angle_deg * kPi / 180.0);
  std::vector<std::array<uint32_t, 2>> out;
  for (size_t i = 0; i < edges.size();) {
    size_t j = i;
    while (j < edges.size() && edges[j].a == edges[i].a && edges[j].b == edges[i].b) ++j;
    bool sharp = true;  // boundary and non-manifold edges are outlines
    if (j - i == 2) {
      const V3& n0 = normals[edges[i].face];
      const V3& n1 = normals[edges[i + 1].face];
      sharp = len3(n0) > 0 && len3(n1) > 0 && dot3(n0, n1) < cos_limit;
    }
    if (sharp && edges[i].a != edges[i].b) out.push_back({edges[i].a, edges[i].b});
    i = j;
  }
  return out;
}

struct StippleRenderer::Impl {
  gl::Context ctx;
  BoundingSphere sphere;
  std::vector<Chunk> chunks;
  std::vector<float> chunk_radius;  // radius per point, chunk order
  float fade = 4.0f;
  bool flip_normals = false;  // the points' normals face inwards
  bool has_mesh = false;
  int64_t mesh_index_count = 0;
  TriangleMesh mesh;  // private copy: sharp edges are found on demand for any angle

  GLuint stipple_program = 0, mesh_program = 0;
  GLuint point_vbo = 0, corner_vbo = 0, mesh_vbo = 0, mesh_ebo = 0, edge_ebo = 0;
  GLuint stipple_vao = 0, mesh_vao = 0, edge_vao = 0;
  int64_t edge_index_count = 0;
  float edge_angle_uploaded = -1.0f;

  GLint loc(GLuint program, const char* name) const {
    return ctx.api().GetUniformLocation(program, name);
  }
  void set_lights(GLuint program, const std::vector<Light>& lights, const Camera& cam) const;
  void set_camera(GLuint program, const Camera& cam) const;
  void draw_mesh(const Camera& cam, std::array<float, 3> color, bool shaded,
                 const std::vector<Light>& lights);
  void upload_edges(float angle_deg);
};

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

  // Chunks: grid cell x dominant normal direction; a stable counting sort keeps hierarchy order.
  V3 lo{1e300, 1e300, 1e300}, hi{-1e300, -1e300, -1e300};
  for (const auto& p : points.position)
    for (int k = 0; k < 3; ++k) {
      lo[k] = std::min(lo[k], double(p[k]));
      hi[k] = std::max(hi[k], double(p[k]));
    }
  // About 300 points per cell: enough chunks to cull, few enough draw calls.
  const int g = std::clamp(static_cast<int>(std::cbrt(double(n) / 300.0)), 1, 24);
  const size_t keys = static_cast<size_t>(g) * g * g * 6;
  std::vector<uint32_t> key(n);
  for (size_t i = 0; i < n; ++i) {
    int cell[3];
    for (int k = 0; k < 3; ++k) {
      double ext = hi[k] - lo[k];
      int c = ext > 0 ? static_cast<int>((points.position[i][k] - lo[k]) / ext * g) : 0;
      cell[k] = std::clamp(c, 0, g - 1);
    }
    const auto& nm = points.normal[i];
    int axis = 0;
    for (int k = 1; k < 3; ++k)
      if (std::abs(nm[k]) > std::abs(nm[axis])) axis = k;
    int bucket = axis * 2 + (nm[axis] < 0 ? 1 : 0);
    key[i] = static_cast<uint32_t>(((cell[0] * g + cell[1]) * g + cell[2]) * 6 + bucket);
  }
  std::vector<int64_t> start(keys + 1, 0);
  for (uint32_t k : key) ++start[k + 1];
  for (size_t k = 0; k < keys; ++k) start[k + 1] += start[k];
  std::vector<int64_t> order(n);
  {
    std::vector<int64_t> fill(start.begin(), start.end() - 1);
    for (size_t i = 0; i < n; ++i)
      order[static_cast<size_t>(fill[key[i]]++)] = static_cast<int64_t>(i);
  }
  // Normals facing inwards (a mesh wound clockwise, as some scans are) would cull the visible side:
  // the sign of the flux sum (p - c).n r^2 (~ 3 x volume for a closed surface) orients them.
  double flux = 0;
  for (size_t i = 0; i < n; ++i) {
    const V3 d = sub(to_v3(points.position[i]), to_v3(im.sphere.centre));
    flux += dot3(d, to_v3(points.normal[i])) * double(points.radius[i]) * points.radius[i];
  }
  im.flip_normals = flux < 0;
  const float sign = im.flip_normals ? -1.0f : 1.0f;
  std::vector<float> data(n * kStride);
  im.chunk_radius.resize(n);
  for (size_t j = 0; j < n; ++j) {
    const size_t i = static_cast<size_t>(order[j]);
    float* d = &data[j * kStride];
    for (int k = 0; k < 3; ++k) d[k] = points.position[i][k];
    for (int k = 0; k < 3; ++k) d[3 + k] = sign * points.normal[i][k];
    d[6] = points.radius[i];
    im.chunk_radius[j] = points.radius[i];
  }
  for (size_t k = 0; k < keys; ++k) {
    if (start[k + 1] == start[k]) continue;
    Chunk c;
    c.offset = start[k];
    c.count = start[k + 1] - start[k];
    V3 clo{1e300, 1e300, 1e300}, chi{-1e300, -1e300, -1e300};
    for (int64_t j = c.offset; j < c.offset + c.count; ++j)
      for (int a = 0; a < 3; ++a) {
        clo[a] = std::min(clo[a], double(data[j * kStride + a]));
        chi[a] = std::max(chi[a], double(data[j * kStride + a]));
      }
    c.centre = {(clo[0] + chi[0]) / 2, (clo[1] + chi[1]) / 2, (clo[2] + chi[2]) / 2};
    // Normal cone around the mean normal (tighter than the bucket's axis).
    V3 mean{0, 0, 0};
    for (int64_t j = c.offset; j < c.offset + c.count; ++j)
      for (int a = 0; a < 3; ++a) mean[a] += data[j * kStride + 3 + a];
    c.axis = unit3(mean);
    if (len3(c.axis) == 0) {
      const int bucket = static_cast<int>(k % 6);
      c.axis[bucket / 2] = bucket % 2 ? -1.0 : 1.0;
    }
    double min_cos = 1.0;
    for (int64_t j = c.offset; j < c.offset + c.count; ++j) {
      const float* d = &data[j * kStride];
      V3 q{d[0] - c.centre[0], d[1] - c.centre[1], d[2] - c.centre[2]};
      c.radius = std::max(c.radius, len3(q));
      V3 nm{d[3], d[4], d[5]};
      double nl = len3(nm);
      min_cos = std::min(min_cos, nl > 0 ? dot3(nm, c.axis) / nl : -1.0);
    }
    c.cone_angle = std::acos(std::clamp(min_cos, -1.0, 1.0));
    im.chunks.push_back(c);
  }

  const gl::Api& gl = im.ctx.api();
  im.stipple_program =
      gl::build_program(gl, shaders::kStippleVert, shaders::kStippleFrag, "stipple");
  im.mesh_program = gl::build_program(gl, shaders::kMeshVert, shaders::kMeshFrag, "mesh");

  const float corners[8] = {-1, -1, 1, -1, -1, 1, 1, 1};
  gl.GenBuffers(1, &im.corner_vbo);
  gl.BindBuffer(GL_ARRAY_BUFFER, im.corner_vbo);
  gl.BufferData(GL_ARRAY_BUFFER, sizeof corners, corners, GL_STATIC_DRAW);
  gl.GenBuffers(1, &im.point_vbo);
  gl.BindBuffer(GL_ARRAY_BUFFER, im.point_vbo);
  gl.BufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(data.size() * sizeof(float)), data.data(),
                GL_STATIC_DRAW);
  gl.GenVertexArrays(1, &im.stipple_vao);
  gl.BindVertexArray(im.stipple_vao);
  GLint corner = gl.GetAttribLocation(im.stipple_program, "a_corner");
  if (corner >= 0) {
    gl.BindBuffer(GL_ARRAY_BUFFER, im.corner_vbo);
    gl.EnableVertexAttribArray(corner);
    gl.VertexAttribPointer(corner, 2, GL_FLOAT, GL_FALSE, 0, nullptr);
    gl.VertexAttribDivisor(corner, 0);
  }
  for (const char* name : {"a_position", "a_normal", "a_radius"}) {
    GLint a = gl.GetAttribLocation(im.stipple_program, name);
    if (a < 0) continue;
    gl.EnableVertexAttribArray(a);
    gl.VertexAttribDivisor(a, 1);
  }

  if (mesh && !mesh->triangles.empty()) {
    im.has_mesh = true;
    const size_t nv = mesh->positions.size();
    std::vector<V3> vn(nv, V3{0, 0, 0});
    std::vector<uint32_t> idx;
    idx.reserve(mesh->triangles.size() * 3);
    for (size_t t = 0; t < mesh->triangles.size(); ++t) {
      const auto& tri = mesh->triangles[t];
      if (tri[0] >= nv || tri[1] >= nv || tri[2] >= nv)
        throw InvalidInput("mesh triangle " + std::to_string(t) +
                           " has a vertex index out of range");
      const V3 p0 = to_v3(mesh->positions[tri[0]]), p1 = to_v3(mesh->positions[tri[1]]),
               p2 = to_v3(mesh->positions[tri[2]]);
      const V3 fn = cross3(sub(p1, p0), sub(p2, p0));  // area weighted
      for (uint32_t v : tri) {
        for (int k = 0; k < 3; ++k) vn[v][k] += fn[k];
        idx.push_back(v);
      }
    }
    std::vector<float> verts(nv * 6);
    for (size_t v = 0; v < nv; ++v) {
      const V3 nn = unit3(vn[v]);
      for (int k = 0; k < 3; ++k) verts[v * 6 + k] = mesh->positions[v][k];
      for (int k = 0; k < 3; ++k) verts[v * 6 + 3 + k] = float(nn[k]);
    }
    im.mesh_index_count = static_cast<int64_t>(idx.size());
    gl.GenBuffers(1, &im.mesh_vbo);
    gl.BindBuffer(GL_ARRAY_BUFFER, im.mesh_vbo);
    gl.BufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(verts.size() * sizeof(float)),
                  verts.data(), GL_STATIC_DRAW);
    auto mesh_attribs = [&]() {
      gl.BindBuffer(GL_ARRAY_BUFFER, im.mesh_vbo);
      GLint pa = gl.GetAttribLocation(im.mesh_program, "a_position");
      GLint na = gl.GetAttribLocation(im.mesh_program, "a_normal");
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
    gl.GenVertexArrays(1, &im.mesh_vao);
    gl.BindVertexArray(im.mesh_vao);
    mesh_attribs();
    gl.GenBuffers(1, &im.mesh_ebo);
    gl.BindBuffer(GL_ELEMENT_ARRAY_BUFFER, im.mesh_ebo);
    gl.BufferData(GL_ELEMENT_ARRAY_BUFFER, static_cast<GLsizeiptr>(idx.size() * sizeof(uint32_t)),
                  idx.data(), GL_STATIC_DRAW);
    gl.GenVertexArrays(1, &im.edge_vao);
    gl.BindVertexArray(im.edge_vao);
    mesh_attribs();
    gl.GenBuffers(1, &im.edge_ebo);
    gl.BindBuffer(GL_ELEMENT_ARRAY_BUFFER, im.edge_ebo);
    im.mesh = *mesh;  // the caller's mesh need not outlive the renderer
  }
  gl.BindVertexArray(0);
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

StippleResult StippleRenderer::render(const ViewParams& view, const StippleParams& params) {
  check_params(params);
  const Camera cam = camera(view);
  const auto t0 = std::chrono::steady_clock::now();
  Impl& im = *impl_;
  im.ctx.make_current(view.width, view.height);
  const gl::Api& gl = im.ctx.api();
  const auto& paper = params.paper_color;
  const auto& ink = params.stipple_color;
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
  // Opaque style: back-facing points are dropped by the shader (so a stipple just behind the
  // silhouette does not stick out of it) and whole chunks facing away are skipped on the CPU (the
  // same rule, so culling never changes the picture). Transparent style: everything is drawn.
  const bool cull_back = params.depth_pass;
  const bool shader_cull = cull_back;
  const double q = params.fade > 0 ? params.fade : im.fade;
  const double t_max = params.silhouettes ? 1.0 : std::min(double(params.saturation), 1.0);
  if (t_max > 0) {
    const double full_area = kPi * 0.25 * double(params.max_size_px) * params.max_size_px;
    const double r_min_px = std::sqrt(full_area / (kHexCell * q * t_max));
    const double px_per_world_at_w1 = double(cam.projection[5]) * 0.5 * view.height;
    const auto planes = frustum_planes(multiply(cam.projection, cam.view));
    const V3 eye = to_v3(cam.eye);
    const double margin_px = 0.5 * params.max_size_px + 2.0;

    gl.UseProgram(im.stipple_program);
    const GLuint sp = im.stipple_program;
    im.set_camera(sp, cam);
    im.set_lights(sp, params.lights, cam);
    gl.Uniform3f(im.loc(sp, "u_camera_position"), cam.eye[0], cam.eye[1], cam.eye[2]);
    gl.Uniform2f(im.loc(sp, "u_viewport"), float(view.width), float(view.height));
    gl.Uniform1f(im.loc(sp, "u_gamma"), params.gamma);
    gl.Uniform1f(im.loc(sp, "u_saturation"), params.saturation);
    gl.Uniform1f(im.loc(sp, "u_max_size"), params.max_size_px);
    gl.Uniform1f(im.loc(sp, "u_fade"), float(q));
    gl.Uniform1i(im.loc(sp, "u_silhouettes"), params.silhouettes ? 1 : 0);
    gl.Uniform1f(im.loc(sp, "u_silhouette_threshold"), params.silhouette_threshold);
    gl.Uniform1i(im.loc(sp, "u_cull_back"), shader_cull ? 1 : 0);
    gl.Uniform3f(im.loc(sp, "u_stipple_color"), ink[0], ink[1], ink[2]);

    gl.DepthMask(GL_FALSE);
    gl.Enable(GL_BLEND);
    gl.BlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA);
    gl.BindVertexArray(im.stipple_vao);
    gl.BindBuffer(GL_ARRAY_BUFFER, im.point_vbo);
    const GLint pos = gl.GetAttribLocation(sp, "a_position");
    const GLint nor = gl.GetAttribLocation(sp, "a_normal");
    const GLint rad = gl.GetAttribLocation(sp, "a_radius");
    const GLsizei stride = kStride * sizeof(float);

    for (const Chunk& c : im.chunks) {
      const V3 to_chunk = sub(c.centre, eye);
      const double dist = len3(to_chunk);
      // Frustum: the margin covers the stipple quads that stick out of the points' sphere.
      const double w_far = dist + c.radius;
      const double margin = margin_px * w_far / px_per_world_at_w1;
      bool outside = false;
      for (const auto& pl : planes)
        if (pl[0] * c.centre[0] + pl[1] * c.centre[1] + pl[2] * c.centre[2] + pl[3] <
            -(c.radius + margin)) {
          outside = true;
          break;
        }
      if (outside && params.cpu_culling) continue;
      // Normal cone: every point faces away when the cone and the view cone cannot meet.
      if (cull_back && dist > c.radius) {
        const double beta = std::asin(std::min(1.0, c.radius / dist));
        const V3 v{-to_chunk[0] / dist, -to_chunk[1] / dist, -to_chunk[2] / dist};
        const double theta = std::acos(std::clamp(dot3(c.axis, v), -1.0, 1.0));
        if (theta > 0.5 * kPi + c.cone_angle + beta && params.cpu_culling) continue;
      }
      // Prefix: points too small at the chunk's nearest depth can never be drawn.
      // The smallest clip w (eye depth, not distance) of any point in the chunk's sphere.
      const M4& vm = cam.view;
      const double depth =
          -(vm[2] * c.centre[0] + vm[6] * c.centre[1] + vm[10] * c.centre[2] + vm[14]);
      const double w_min = std::max(depth - c.radius, cam.near_plane);
      const float r_min = static_cast<float>(r_min_px * w_min / px_per_world_at_w1);
      const float* first = im.chunk_radius.data() + c.offset;
      const int64_t count =
          params.cpu_culling
              ? std::partition_point(first, first + c.count, [&](float r) { return r >= r_min; }) -
                    first
              : c.count;
      if (count == 0) continue;
      const size_t base = static_cast<size_t>(c.offset) * stride;
      if (pos >= 0)
        gl.VertexAttribPointer(pos, 3, GL_FLOAT, GL_FALSE, stride,
                               reinterpret_cast<const void*>(base));
      if (nor >= 0)
        gl.VertexAttribPointer(nor, 3, GL_FLOAT, GL_FALSE, stride,
                               reinterpret_cast<const void*>(base + 3 * sizeof(float)));
      if (rad >= 0)
        gl.VertexAttribPointer(rad, 1, GL_FLOAT, GL_FALSE, stride,
                               reinterpret_cast<const void*>(base + 6 * sizeof(float)));
      gl.DrawArraysInstanced(GL_TRIANGLE_STRIP, 0, 4, static_cast<GLsizei>(count));
      result.points_submitted += count;
      ++result.chunks_drawn;
    }
    gl.Disable(GL_BLEND);
  }

  if (params.sharp_edges && im.has_mesh) {
    im.upload_edges(params.edge_angle_deg);
    gl.DepthMask(GL_FALSE);
    gl.UseProgram(im.mesh_program);
    im.set_camera(im.mesh_program, cam);
    im.set_lights(im.mesh_program, params.lights, cam);
    gl.Uniform3f(im.loc(im.mesh_program, "u_color"), ink[0], ink[1], ink[2]);
    gl.Uniform1i(im.loc(im.mesh_program, "u_shaded"), 0);
    gl.BindVertexArray(im.edge_vao);
    gl.DrawElements(GL_LINES, static_cast<GLsizei>(im.edge_index_count), GL_UNSIGNED_INT, nullptr);
  }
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

void write_png(const Image& image, const std::filesystem::path& path) {
  if (image.width <= 0 || image.height <= 0 ||
      image.rgba.size() != static_cast<size_t>(image.width) * image.height * 4)
    throw Internal("write_png: image buffer does not match its size");
  std::vector<uint8_t> rgb(static_cast<size_t>(image.width) * image.height * 3);
  for (size_t i = 0, n = rgb.size() / 3; i < n; ++i)
    for (int k = 0; k < 3; ++k) rgb[i * 3 + k] = image.rgba[i * 4 + k];
  png_image png;
  std::memset(&png, 0, sizeof png);
  png.version = PNG_IMAGE_VERSION;
  png.width = static_cast<png_uint_32>(image.width);
  png.height = static_cast<png_uint_32>(image.height);
  png.format = PNG_FORMAT_RGB;
  // Written under a temporary name and renamed, so readers never see half a file.
  std::filesystem::path tmp = path;
  tmp += ".tmp";
  if (!png_image_write_to_file(&png, tmp.c_str(), 0, rgb.data(), image.width * 3, nullptr)) {
    std::string why = png.message;
    png_image_free(&png);
    throw Internal(path.string() + ": cannot write PNG: " + why);
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::filesystem::remove(tmp, ec);
    throw Internal(path.string() + ": cannot write PNG: rename failed");
  }
}

Image side_by_side(const std::vector<Image>& images, std::array<uint8_t, 3> background) {
  Image out;
  for (const Image& im : images) {
    out.width += im.width;
    out.height = std::max(out.height, im.height);
  }
  out.rgba.resize(static_cast<size_t>(out.width) * out.height * 4);
  for (size_t i = 0; i < out.rgba.size(); i += 4) {
    out.rgba[i] = background[0];
    out.rgba[i + 1] = background[1];
    out.rgba[i + 2] = background[2];
    out.rgba[i + 3] = 255;
  }
  int x0 = 0;
  for (const Image& im : images) {
    for (int y = 0; y < im.height; ++y)
      std::memcpy(out.rgba.data() + (static_cast<size_t>(y) * out.width + x0) * 4,
                  im.rgba.data() + static_cast<size_t>(y) * im.width * 4,
                  static_cast<size_t>(im.width) * 4);
    x0 += im.width;
  }
  return out;
}

}  // namespace stipple::preview
