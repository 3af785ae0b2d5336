#pragma once
// Meshes generated in code for the tests and benchmarks, and writers that put them in files.
#include <array>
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

// Hard cases for the engine (issue 14): open boundaries, parts that touch or interpenetrate, thin
// and knotted shapes.
// Upper half of the unit sphere (z >= 0), open along the equator: a pole fan and nlat rings of
// nlon quads.
TriangleMesh make_open_hemisphere(int nlat, int nlon);
// Cylinder of radius r around z, 0 <= z <= h, open at both ends (nu around, nv along).
TriangleMesh make_open_cylinder(double r, double h, int nu, int nv);
// Closed axis-aligned box [lo, hi], each side an n x n grid.
TriangleMesh make_box(std::array<float, 3> lo, std::array<float, 3> hi, int n);
// The unit sphere (icosphere(4)) with 20 spheres of radius 0.15 (icosphere(2)) centred on its
// surface, half sunk into it: 21 closed, interpenetrating components.
TriangleMesh make_body_with_sunk_spheres();
// Box [-1,1]^3 and box [1,2] x [-0.5,0.5]^2: two closed components touching along x = 1.
TriangleMesh make_touching_boxes();
// A closed 2 x 2 x 0.02 plate.
TriangleMesh make_thin_plate();
// A tube of radius `tube` around the (2,3) torus knot ((2 + cos 3t) cos 2t, (2 + cos 3t) sin 2t,
// sin 3t): nu segments along, nv around; closed.
TriangleMesh make_torus_knot(double tube, int nu, int nv);
// Appends b's vertices and triangles to a.
void append(TriangleMesh& a, const TriangleMesh& b);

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
