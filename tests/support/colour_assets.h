#pragma once
// Coloured and textured test models generated in code (issue 11): images encoded with libpng and
// libjpeg, OBJ + MTL + texture folders, vertex-coloured PLY, hostile image headers.
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

namespace stipple::test {

// 8-bit RGB pixels, top row first, as a PNG / JPEG file's bytes.
std::string encode_png(int width, int height, const std::vector<uint8_t>& rgb);
std::string encode_jpeg(int width, int height, const std::vector<uint8_t>& rgb, int quality = 95);
// A PNG signature, a valid IHDR (CRC included) declaring width x height RGB, an IDAT holding an
// empty zlib stream, and IEND: no pixels.
std::string png_header_only(uint32_t width, uint32_t height);
// An image whose pixel (x, y) (y down) is colour(x, y) as 0xRRGGBB.
std::vector<uint8_t> make_pixels(int width, int height,
                                 const std::function<uint32_t(int, int)>& colour);
void write_bytes(const std::filesystem::path& path, const std::string& bytes);

// The square [0,1]^2 at z = 0 (n x n quads split in two) with texture coordinates (x, y), a MTL
// `mtl_name` with `map_Kd tex_name` and that texture: black where x < 0.5, white elsewhere.
// Writes dir/plane.obj, dir/<mtl_name>, dir/<tex_name>; returns the OBJ path.
std::filesystem::path write_textured_plane(const std::filesystem::path& dir, int n,
                                           const std::string& mtl_name = "plane.mtl",
                                           const std::string& tex_name = "half.png");
// The unit icosphere(subdivisions) with vt = ((x + 1) / 2, (y + 1) / 2) and a squares x squares
// black/white checkerboard PNG: dir/sphere.obj, dir/sphere.mtl, dir/checker.png.
std::filesystem::path write_checker_sphere(const std::filesystem::path& dir, int subdivisions,
                                           int squares);
// True where write_checker_sphere's texture is black at (x, y) of the sphere.
bool checker_black(double x, double y, int squares);
// The icosphere with uchar vertex colours: black where x < 0, white elsewhere (binary PLY).
std::filesystem::path write_coloured_ply(const std::filesystem::path& dir, int subdivisions);

// A .zip of `entries` (name, bytes; deflated), an entry with `symlink` set stored as a Unix
// symbolic link to its bytes. Throws std::runtime_error.
struct ZipEntry {
  std::string name;
  std::string bytes;
  bool symlink = false;
};
void write_zip(const std::filesystem::path& path, const std::vector<ZipEntry>& entries);
// Every regular file under `dir` as a zip entry named by its relative path.
std::vector<ZipEntry> folder_entries(const std::filesystem::path& dir);

}  // namespace stipple::test
