#include "colour_assets.h"

#include <jpeglib.h>
#include <png.h>
#include <sys/stat.h>
#include <zip.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <stdexcept>

#include "mesh_generators.h"

namespace stipple::test {
namespace fs = std::filesystem;

std::string encode_png(int width, int height, const std::vector<uint8_t>& rgb) {
  png_image image;
  std::memset(&image, 0, sizeof image);
  image.version = PNG_IMAGE_VERSION;
  image.width = png_uint_32(width);
  image.height = png_uint_32(height);
  image.format = PNG_FORMAT_RGB;
  png_alloc_size_t size = 0;
  if (!png_image_write_to_memory(&image, nullptr, &size, 0, rgb.data(), 0, nullptr))
    throw std::runtime_error("png size");
  std::string out(size, '\0');
  if (!png_image_write_to_memory(&image, out.data(), &size, 0, rgb.data(), 0, nullptr))
    throw std::runtime_error("png write");
  out.resize(size);
  return out;
}

std::string encode_jpeg(int width, int height, const std::vector<uint8_t>& rgb, int quality) {
  jpeg_compress_struct c;
  jpeg_error_mgr err;
  c.err = jpeg_std_error(&err);
  jpeg_create_compress(&c);
  unsigned char* mem = nullptr;
  unsigned long size = 0;
  jpeg_mem_dest(&c, &mem, &size);
  c.image_width = JDIMENSION(width);
  c.image_height = JDIMENSION(height);
  c.input_components = 3;
  c.in_color_space = JCS_RGB;
  jpeg_set_defaults(&c);
  jpeg_set_quality(&c, quality, TRUE);
  jpeg_start_compress(&c, TRUE);
  while (c.next_scanline < c.image_height) {
    JSAMPROW row = const_cast<uint8_t*>(rgb.data()) + size_t(c.next_scanline) * size_t(width) * 3;
    jpeg_write_scanlines(&c, &row, 1);
  }
  jpeg_finish_compress(&c);
  std::string out(reinterpret_cast<char*>(mem), size);
  jpeg_destroy_compress(&c);
  std::free(mem);
  return out;
}

namespace {
uint32_t crc32(const std::string& s) {
  uint32_t c = 0xffffffffu;
  for (unsigned char b : s) {
    c ^= b;
    for (int k = 0; k < 8; ++k) c = (c >> 1) ^ (0xedb88320u & (0u - (c & 1u)));
  }
  return c ^ 0xffffffffu;
}
void put_u32(std::string& s, uint32_t v) {
  for (int k = 3; k >= 0; --k) s.push_back(char((v >> (8 * k)) & 0xff));
}
void chunk(std::string& out, const std::string& type, const std::string& data) {
  put_u32(out, uint32_t(data.size()));
  const std::string body = type + data;
  out += body;
  put_u32(out, crc32(body));
}
}  // namespace

std::string png_header_only(uint32_t width, uint32_t height) {
  std::string out("\x89PNG\r\n\x1a\n", 8);
  std::string ihdr;
  put_u32(ihdr, width);
  put_u32(ihdr, height);
  ihdr += std::string("\x08\x02\x00\x00\x00", 5);  // 8-bit RGB, deflate, no filter, no interlace
  chunk(out, "IHDR", ihdr);
  chunk(out, "IDAT", std::string("\x78\x9c\x03\x00\x00\x00\x00\x01", 8));  // empty zlib
  chunk(out, "IEND", "");
  return out;
}

std::vector<uint8_t> make_pixels(int width, int height,
                                 const std::function<uint32_t(int, int)>& colour) {
  std::vector<uint8_t> px(size_t(width) * size_t(height) * 3);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      const uint32_t c = colour(x, y);
      uint8_t* p = &px[(size_t(y) * size_t(width) + size_t(x)) * 3];
      p[0] = uint8_t(c >> 16);
      p[1] = uint8_t(c >> 8);
      p[2] = uint8_t(c);
    }
  return px;
}

void write_bytes(const fs::path& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary);
  out.write(bytes.data(), std::streamsize(bytes.size()));
  if (!out) throw std::runtime_error("cannot write " + path.string());
}

namespace {
// OBJ with one vt per vertex (st_of(position)), every face v/vt.
void write_textured_obj(
    const TriangleMesh& m, const fs::path& path, const std::string& mtl,
    const std::function<std::array<float, 2>(const std::array<float, 3>&)>& st_of) {
  std::ofstream out(path);
  out << "mtllib " << mtl << "\n";
  for (const auto& p : m.positions) out << "v " << p[0] << " " << p[1] << " " << p[2] << "\n";
  for (const auto& p : m.positions) {
    const auto st = st_of(p);
    out << "vt " << st[0] << " " << st[1] << "\n";
  }
  out << "usemtl paint\n";
  for (const auto& t : m.triangles)
    out << "f " << t[0] + 1 << "/" << t[0] + 1 << " " << t[1] + 1 << "/" << t[1] + 1 << " "
        << t[2] + 1 << "/" << t[2] + 1 << "\n";
}
}  // namespace

fs::path write_textured_plane(const fs::path& dir, int n, const std::string& mtl_name,
                              const std::string& tex_name) {
  fs::create_directories(dir);
  const fs::path obj = dir / "plane.obj";
  write_textured_obj(make_grid(1.0, n), obj, mtl_name, [](const std::array<float, 3>& p) {
    return std::array<float, 2>{p[0], p[1]};
  });
  std::ofstream(dir / mtl_name) << "newmtl paint\nKd 0.8 0.8 0.8\nmap_Kd " << tex_name << "\n";
  if (tex_name.find('/') == std::string::npos)
    write_bytes(dir / tex_name, encode_png(64, 64, make_pixels(64, 64, [](int x, int) {
                                             return x < 32 ? 0x000000u : 0xffffffu;
                                           })));
  return obj;
}

bool checker_black(double x, double y, int squares) {
  const auto i = int(std::floor((x + 1) / 2 * squares));
  const auto j = int(std::floor((y + 1) / 2 * squares));
  return (i + j) % 2 == 0;
}

fs::path write_checker_sphere(const fs::path& dir, int subdivisions, int squares) {
  fs::create_directories(dir);
  const fs::path obj = dir / "sphere.obj";
  write_textured_obj(make_icosphere(subdivisions), obj, "sphere.mtl",
                     [](const std::array<float, 3>& p) {
                       return std::array<float, 2>{(p[0] + 1) / 2, (p[1] + 1) / 2};
                     });
  std::ofstream(dir / "sphere.mtl") << "newmtl paint\nmap_Kd checker.png\n";
  const int px = 32 * squares;
  // Row y of the image is texture t = 1 - (y + 0.5) / px, i.e. sphere y = 1 - 2 (y + 0.5) / px.
  write_bytes(dir / "checker.png", encode_png(px, px, make_pixels(px, px, [&](int x, int y) {
                                                const double sx = 2.0 * (x + 0.5) / px - 1;
                                                const double sy = 1 - 2.0 * (y + 0.5) / px;
                                                return checker_black(sx, sy, squares) ? 0x000000u
                                                                                      : 0xffffffu;
                                              })));
  return obj;
}

fs::path write_coloured_ply(const fs::path& dir, int subdivisions) {
  fs::create_directories(dir);
  const TriangleMesh m = make_icosphere(subdivisions);
  const fs::path path = dir / "coloured.ply";
  std::ofstream out(path, std::ios::binary);
  out << "ply\nformat binary_little_endian 1.0\nelement vertex " << m.positions.size()
      << "\nproperty float x\nproperty float y\nproperty float z\nproperty uchar red\n"
         "property uchar green\nproperty uchar blue\nproperty uchar alpha\nelement face "
      << m.triangles.size() << "\nproperty list uchar int vertex_indices\nend_header\n";
  for (const auto& p : m.positions) {
    out.write(reinterpret_cast<const char*>(p.data()), 12);
    const char c = p[0] < 0 ? char(0) : char(255);
    const char rgba[4] = {c, c, c, char(255)};
    out.write(rgba, 4);
  }
  for (const auto& t : m.triangles) {
    out.put(3);
    out.write(reinterpret_cast<const char*>(t.data()), 12);
  }
  return path;
}

void write_zip(const fs::path& path, const std::vector<ZipEntry>& entries) {
  int err = 0;
  zip_t* z = zip_open(path.c_str(), ZIP_CREATE | ZIP_TRUNCATE, &err);
  if (!z) throw std::runtime_error("cannot create " + path.string());
  for (const ZipEntry& e : entries) {
    zip_source_t* src = zip_source_buffer(z, e.bytes.data(), e.bytes.size(), 0);
    const zip_int64_t i = zip_file_add(z, e.name.c_str(), src, ZIP_FL_ENC_UTF_8);
    if (i < 0) {
      zip_source_free(src);
      zip_discard(z);
      throw std::runtime_error("cannot add " + e.name);
    }
    if (e.symlink)
      zip_file_set_external_attributes(z, zip_uint64_t(i), 0, ZIP_OPSYS_UNIX,
                                       zip_uint32_t(S_IFLNK | 0777) << 16);
  }
  if (zip_close(z) != 0) throw std::runtime_error("cannot write " + path.string());
}

std::vector<ZipEntry> folder_entries(const fs::path& dir) {
  std::vector<ZipEntry> out;
  for (const auto& f : fs::recursive_directory_iterator(dir)) {
    if (!f.is_regular_file()) continue;
    std::ifstream in(f.path(), std::ios::binary);
    out.push_back({fs::relative(f.path(), dir).generic_string(),
                   std::string(std::istreambuf_iterator<char>(in), {}), false});
  }
  std::sort(out.begin(), out.end(), [](auto& a, auto& b) { return a.name < b.name; });
  return out;
}

}  // namespace stipple::test
