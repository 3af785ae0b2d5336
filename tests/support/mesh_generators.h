#pragma once
// Meshes generated in code for the tests and benchmarks, and writers that put them in files.
#include <filesystem>
#include <string>

#include "format/triangle_mesh.h"

namespace stipple::test {

// Unit sphere: an icosahedron split 1-to-4 `subdivisions` times, projected (20 * 4^s faces).
TriangleMesh make_icosphere(int subdivisions);
// The regular icosahedron inscribed in the unit sphere: 20 coarse faces.
TriangleMesh make_icosahedron();
// Torus around z with radii R (centre line) and r (tube); nu x nv quads split in two.
TriangleMesh make_torus(double R, double r, int nu, int nv);
// Open square grid [0,size]^2 at z = 0, n x n quads split in two (has a boundary).
TriangleMesh make_grid(double size, int n);
// Axis-aligned cube [-1,1]^3, each side an n x n grid (sharp 90-degree edges, closed).
TriangleMesh make_cube(int n);

// Writers, for feeding generated meshes to the loader, the CLI and the server.
void write_obj(const TriangleMesh& m, const std::filesystem::path& path);
void write_off(const TriangleMesh& m, const std::filesystem::path& path);
void write_ply_ascii(const TriangleMesh& m, const std::filesystem::path& path);
void write_ply_binary(const TriangleMesh& m, const std::filesystem::path& path);
void write_stl_ascii(const TriangleMesh& m, const std::filesystem::path& path);
void write_stl_binary(const TriangleMesh& m, const std::filesystem::path& path);

// Surface area, for spacing checks.
double surface_area(const TriangleMesh& m);

}  // namespace stipple::test
