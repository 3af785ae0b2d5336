#include "mesh_generators.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <stdexcept>
#include <string_view>
#include <utility>

namespace stipple::test {
namespace {

using P = std::array<float, 3>;
using T = std::array<uint32_t, 3>;

P normalize(P p) {
  double n = std::sqrt(double(p[0]) * p[0] + double(p[1]) * p[1] + double(p[2]) * p[2]);
  return {float(p[0] / n), float(p[1] / n), float(p[2] / n)};
}

std::ofstream open_out(const std::filesystem::path& path, bool binary) {
  std::ofstream f(path, binary ? std::ios::binary : std::ios::out);
  if (!f) throw std::runtime_error("cannot write " + path.string());
  return f;
}

void add_quad_grid(TriangleMesh& m, int n, P origin, P du, P dv) {
  uint32_t base = uint32_t(m.positions.size());
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) {
      float s = float(i) / n, t = float(j) / n;
      m.positions.push_back({origin[0] + s * du[0] + t * dv[0], origin[1] + s * du[1] + t * dv[1],
                             origin[2] + s * du[2] + t * dv[2]});
    }
  auto id = [&](int i, int j) { return base + uint32_t(j * (n + 1) + i); };
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      m.triangles.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      m.triangles.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
}

// Merges coincident vertices (exact float equality), for meshes assembled from separate sides.
void weld(TriangleMesh& m) {
  std::map<P, uint32_t> index;
  std::vector<uint32_t> remap(m.positions.size());
  std::vector<P> out;
  for (size_t i = 0; i < m.positions.size(); ++i) {
    auto [it, fresh] = index.emplace(m.positions[i], uint32_t(out.size()));
    if (fresh) out.push_back(m.positions[i]);
    remap[i] = it->second;
  }
  for (auto& t : m.triangles)
    for (auto& v : t) v = remap[v];
  m.positions = std::move(out);
}

}  // namespace

TriangleMesh make_icosahedron() {
  const float g = float((1.0 + std::sqrt(5.0)) / 2.0);
  TriangleMesh m;
  m.positions = {{-1, g, 0}, {1, g, 0}, {-1, -g, 0}, {1, -g, 0}, {0, -1, g}, {0, 1, g},
                 {0, -1, -g}, {0, 1, -g}, {g, 0, -1}, {g, 0, 1}, {-g, 0, -1}, {-g, 0, 1}};
  for (auto& p : m.positions) p = normalize(p);
  m.triangles = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11},
                 {1, 5, 9},  {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                 {3, 9, 4},  {3, 4, 2},  {3, 2, 6},   {3, 6, 8},  {3, 8, 9},
                 {4, 9, 5},  {2, 4, 11}, {6, 2, 10},  {8, 6, 7},  {9, 8, 1}};
  return m;
}

TriangleMesh make_icosphere(int subdivisions) {
  TriangleMesh m = make_icosahedron();
  for (int s = 0; s < subdivisions; ++s) {
    std::map<std::pair<uint32_t, uint32_t>, uint32_t> mid;
    auto midpoint = [&](uint32_t a, uint32_t b) {
      auto key = std::minmax(a, b);
      auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      const P& pa = m.positions[a];
      const P& pb = m.positions[b];
      m.positions.push_back(normalize({pa[0] + pb[0], pa[1] + pb[1], pa[2] + pb[2]}));
      uint32_t id = uint32_t(m.positions.size() - 1);
      mid.emplace(key, id);
      return id;
    };
    std::vector<T> next;
    next.reserve(m.triangles.size() * 4);
    for (const T& t : m.triangles) {
      uint32_t ab = midpoint(t[0], t[1]), bc = midpoint(t[1], t[2]), ca = midpoint(t[2], t[0]);
      next.push_back({t[0], ab, ca});
      next.push_back({t[1], bc, ab});
      next.push_back({t[2], ca, bc});
      next.push_back({ab, bc, ca});
    }
    m.triangles = std::move(next);
  }
  return m;
}

TriangleMesh make_torus(double R, double r, int nu, int nv) {
  TriangleMesh m;
  const double pi = 3.14159265358979323846;
  for (int j = 0; j < nv; ++j)
    for (int i = 0; i < nu; ++i) {
      double u = 2 * pi * i / nu, v = 2 * pi * j / nv;
      m.positions.push_back({float((R + r * std::cos(v)) * std::cos(u)),
                             float((R + r * std::cos(v)) * std::sin(u)), float(r * std::sin(v))});
    }
  auto id = [&](int i, int j) { return uint32_t(((j + nv) % nv) * nu + (i + nu) % nu); };
  for (int j = 0; j < nv; ++j)
    for (int i = 0; i < nu; ++i) {
      m.triangles.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      m.triangles.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  return m;
}

TriangleMesh make_grid(double size, int n) {
  TriangleMesh m;
  float s = float(size);
  add_quad_grid(m, n, {0, 0, 0}, {s, 0, 0}, {0, s, 0});
  return m;
}

TriangleMesh make_cube(int n) {
  TriangleMesh m;
  // Each side as origin + du + dv with du x dv pointing outwards.
  add_quad_grid(m, n, {-1, -1, 1}, {2, 0, 0}, {0, 2, 0});    // +z
  add_quad_grid(m, n, {-1, 1, -1}, {2, 0, 0}, {0, -2, 0});   // -z
  add_quad_grid(m, n, {1, -1, -1}, {0, 2, 0}, {0, 0, 2});    // +x
  add_quad_grid(m, n, {-1, 1, -1}, {0, -2, 0}, {0, 0, 2});   // -x
  add_quad_grid(m, n, {1, 1, -1}, {-2, 0, 0}, {0, 0, 2});    // +y
  add_quad_grid(m, n, {-1, -1, -1}, {2, 0, 0}, {0, 0, 2});   // -y
  weld(m);
  return m;
}

void append(TriangleMesh& a, const TriangleMesh& b) {
  const uint32_t base = uint32_t(a.positions.size());
  a.positions.insert(a.positions.end(), b.positions.begin(), b.positions.end());
  for (const T& t : b.triangles) a.triangles.push_back({t[0] + base, t[1] + base, t[2] + base});
}

TriangleMesh make_open_hemisphere(int nlat, int nlon) {
  const double pi = 3.14159265358979323846;
  TriangleMesh m;
  m.positions.push_back({0, 0, 1});
  for (int i = 1; i <= nlat; ++i)
    for (int k = 0; k < nlon; ++k) {
      const double th = 0.5 * pi * i / nlat, ph = 2 * pi * (k + 0.5 * (i % 2)) / nlon;
      m.positions.push_back({float(std::sin(th) * std::cos(ph)), float(std::sin(th) * std::sin(ph)),
                             float(std::cos(th))});
    }
  auto id = [&](int i, int k) { return uint32_t(1 + (i - 1) * nlon + (k + nlon) % nlon); };
  for (int k = 0; k < nlon; ++k) m.triangles.push_back({0, id(1, k), id(1, k + 1)});
  for (int i = 1; i < nlat; ++i)
    for (int k = 0; k < nlon; ++k) {
      m.triangles.push_back({id(i, k), id(i + 1, k), id(i + 1, k + 1)});
      m.triangles.push_back({id(i, k), id(i + 1, k + 1), id(i, k + 1)});
    }
  return m;
}

TriangleMesh make_open_cylinder(double r, double h, int nu, int nv) {
  const double pi = 3.14159265358979323846;
  TriangleMesh m;
  for (int j = 0; j <= nv; ++j)
    for (int i = 0; i < nu; ++i) {
      const double u = 2 * pi * i / nu;
      m.positions.push_back(
          {float(r * std::cos(u)), float(r * std::sin(u)), float(h * j / nv)});
    }
  auto id = [&](int i, int j) { return uint32_t(j * nu + (i + nu) % nu); };
  for (int j = 0; j < nv; ++j)
    for (int i = 0; i < nu; ++i) {
      m.triangles.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      m.triangles.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  return m;
}

TriangleMesh make_box(std::array<float, 3> lo, std::array<float, 3> hi, int n) {
  TriangleMesh m = make_cube(n);
  for (auto& p : m.positions)
    for (int a = 0; a < 3; ++a) p[a] = lo[a] + (p[a] + 1) * 0.5f * (hi[a] - lo[a]);
  return m;
}

TriangleMesh make_body_with_sunk_spheres() {
  TriangleMesh m = make_icosphere(4);
  const TriangleMesh small = make_icosphere(2);
  const double golden = 3.14159265358979323846 * (3 - std::sqrt(5.0));
  for (int k = 0; k < 20; ++k) {  // Fibonacci points: evenly spread centres
    const double z = 1 - (k + 0.5) * 2 / 20, rho = std::sqrt(1 - z * z), ph = golden * k;
    TriangleMesh s = small;
    for (auto& p : s.positions)
      p = {float(rho * std::cos(ph) + 0.15 * p[0]), float(rho * std::sin(ph) + 0.15 * p[1]),
           float(z + 0.15 * p[2])};
    append(m, s);
  }
  return m;
}

TriangleMesh make_touching_boxes() {
  TriangleMesh m = make_box({-1, -1, -1}, {1, 1, 1}, 8);
  append(m, make_box({1, -0.5f, -0.5f}, {2, 0.5f, 0.5f}, 4));
  return m;
}

TriangleMesh make_thin_plate() { return make_box({-1, -1, -0.01f}, {1, 1, 0.01f}, 16); }

TriangleMesh make_torus_knot(double tube, int nu, int nv) {
  const double pi = 3.14159265358979323846;
  auto curve = [](double t) {
    const double r = 2 + std::cos(3 * t);
    return std::array<double, 3>{r * std::cos(2 * t), r * std::sin(2 * t), std::sin(3 * t)};
  };
  TriangleMesh m;
  const double e = 1e-4;
  for (int i = 0; i < nu; ++i) {
    const double t = 2 * pi * i / nu;
    const auto c = curve(t), a = curve(t - e), b = curve(t + e);
    double T[3], N[3], B[3];
    for (int k = 0; k < 3; ++k) T[k] = b[k] - a[k], N[k] = a[k] + b[k] - 2 * c[k];
    const double tl = std::sqrt(T[0] * T[0] + T[1] * T[1] + T[2] * T[2]);
    for (double& x : T) x /= tl;
    const double nt = N[0] * T[0] + N[1] * T[1] + N[2] * T[2];
    for (int k = 0; k < 3; ++k) N[k] -= nt * T[k];
    const double nl = std::sqrt(N[0] * N[0] + N[1] * N[1] + N[2] * N[2]);
    for (double& x : N) x /= nl;
    B[0] = T[1] * N[2] - T[2] * N[1], B[1] = T[2] * N[0] - T[0] * N[2],
    B[2] = T[0] * N[1] - T[1] * N[0];
    for (int j = 0; j < nv; ++j) {
      const double v = 2 * pi * j / nv, cn = tube * std::cos(v), sn = tube * std::sin(v);
      m.positions.push_back({float(c[0] + cn * N[0] + sn * B[0]), float(c[1] + cn * N[1] + sn * B[1]),
                             float(c[2] + cn * N[2] + sn * B[2])});
    }
  }
  auto id = [&](int i, int j) { return uint32_t(((i + nu) % nu) * nv + (j + nv) % nv); };
  for (int i = 0; i < nu; ++i)
    for (int j = 0; j < nv; ++j) {
      m.triangles.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      m.triangles.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  return m;
}

double surface_area(const TriangleMesh& m) {
  double a = 0;
  for (const T& t : m.triangles) {
    const P& p = m.positions[t[0]];
    const P& q = m.positions[t[1]];
    const P& r = m.positions[t[2]];
    double ux = q[0] - p[0], uy = q[1] - p[1], uz = q[2] - p[2];
    double vx = r[0] - p[0], vy = r[1] - p[1], vz = r[2] - p[2];
    double cx = uy * vz - uz * vy, cy = uz * vx - ux * vz, cz = ux * vy - uy * vx;
    a += 0.5 * std::sqrt(cx * cx + cy * cy + cz * cz);
  }
  return a;
}

void write_obj(const TriangleMesh& m, const std::filesystem::path& path) {
  auto f = open_out(path, false);
  f.precision(9);
  for (const P& p : m.positions) f << "v " << p[0] << ' ' << p[1] << ' ' << p[2] << '\n';
  for (const T& t : m.triangles) f << "f " << t[0] + 1 << ' ' << t[1] + 1 << ' ' << t[2] + 1 << '\n';
}

void write_off(const TriangleMesh& m, const std::filesystem::path& path) {
  auto f = open_out(path, false);
  f.precision(9);
  f << "OFF\n" << m.positions.size() << ' ' << m.triangles.size() << " 0\n";
  for (const P& p : m.positions) f << p[0] << ' ' << p[1] << ' ' << p[2] << '\n';
  for (const T& t : m.triangles) f << "3 " << t[0] << ' ' << t[1] << ' ' << t[2] << '\n';
}

void write_ply_ascii(const TriangleMesh& m, const std::filesystem::path& path) {
  auto f = open_out(path, false);
  f.precision(9);
  f << "ply\nformat ascii 1.0\nelement vertex " << m.positions.size()
    << "\nproperty float x\nproperty float y\nproperty float z\nelement face " << m.triangles.size()
    << "\nproperty list uchar int vertex_indices\nend_header\n";
  for (const P& p : m.positions) f << p[0] << ' ' << p[1] << ' ' << p[2] << '\n';
  for (const T& t : m.triangles) f << "3 " << t[0] << ' ' << t[1] << ' ' << t[2] << '\n';
}

void write_ply_binary(const TriangleMesh& m, const std::filesystem::path& path) {
  auto f = open_out(path, true);
  f << "ply\nformat binary_little_endian 1.0\nelement vertex " << m.positions.size()
    << "\nproperty float x\nproperty float y\nproperty float z\nelement face " << m.triangles.size()
    << "\nproperty list uchar int vertex_indices\nend_header\n";
  for (const P& p : m.positions) f.write(reinterpret_cast<const char*>(p.data()), 12);
  for (const T& t : m.triangles) {
    unsigned char n = 3;
    f.write(reinterpret_cast<const char*>(&n), 1);
    int32_t idx[3] = {int32_t(t[0]), int32_t(t[1]), int32_t(t[2])};
    f.write(reinterpret_cast<const char*>(idx), 12);
  }
}

void write_stl_ascii(const TriangleMesh& m, const std::filesystem::path& path) {
  auto f = open_out(path, false);
  f.precision(9);
  f << "solid generated\n";
  for (const T& t : m.triangles) {
    f << " facet normal 0 0 0\n  outer loop\n";
    for (uint32_t v : t) {
      const P& p = m.positions[v];
      f << "   vertex " << p[0] << ' ' << p[1] << ' ' << p[2] << '\n';
    }
    f << "  endloop\n endfacet\n";
  }
  f << "endsolid generated\n";
}

void write_stl_binary(const TriangleMesh& m, const std::filesystem::path& path) {
  auto f = open_out(path, true);
  char header[80] = {};
  const std::string_view tag = "binary stl generated by stippler tests";
  std::copy(tag.begin(), tag.end(), header);
  f.write(header, 80);
  uint32_t n = uint32_t(m.triangles.size());
  f.write(reinterpret_cast<const char*>(&n), 4);
  for (const T& t : m.triangles) {
    float normal[3] = {0, 0, 0};
    f.write(reinterpret_cast<const char*>(normal), 12);
    for (uint32_t v : t) f.write(reinterpret_cast<const char*>(m.positions[v].data()), 12);
    uint16_t attr = 0;
    f.write(reinterpret_cast<const char*>(&attr), 2);
  }
}

}  // namespace stipple::test
