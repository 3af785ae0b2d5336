#include "mesh/texture_image.h"

#include <jpeglib.h>
#include <png.h>

#include <csetjmp>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <system_error>
#include <vector>

#include "errors/errors.h"

namespace stipple {
namespace {

[[noreturn]] void refuse(const std::string& source, const std::string& problem) {
  throw InvalidInput(source + ": " + problem);
}

void check_size(uint64_t w, uint64_t h, const std::string& source, const TextureParams& p) {
  if (w == 0 || h == 0) refuse(source, "is an image of zero size");
  if (w > p.max_side || h > p.max_side || w * h > p.max_pixels)
    refuse(source, "declares an image of " + std::to_string(w) + " x " + std::to_string(h) +
                       " pixels, more than the limit (" + std::to_string(p.max_side) +
                       " per side, " + std::to_string(p.max_pixels) + " pixels)");
}

TextureImage decode_png(std::string_view bytes, const std::string& source, const TextureParams& p) {
  png_image image;
  std::memset(&image, 0, sizeof image);
  image.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_memory(&image, bytes.data(), bytes.size()))
    refuse(source, std::string("is not a readable PNG: ") + image.message);
  if (image.width == 0 || image.height == 0 || image.width > p.max_side ||
      image.height > p.max_side || uint64_t(image.width) * image.height > p.max_pixels) {
    const uint64_t w = image.width, h = image.height;
    png_image_free(&image);
    check_size(w, h, source, p);
  }
  image.format = PNG_FORMAT_RGBA;
  TextureImage out;
  out.width = image.width;
  out.height = image.height;
  const size_t px = size_t(out.width) * out.height;
  out.rgb.resize(px * 4);
  if (!png_image_finish_read(&image, nullptr, out.rgb.data(), 0, nullptr)) {
    const std::string message = image.message;
    png_image_free(&image);
    refuse(source, "is a corrupt or truncated PNG: " + message);
  }
  png_image_free(&image);
  // RGBA to RGB in place: the ranges overlap (memmove, not memcpy; found by AddressSanitizer).
  for (size_t i = 0; i < px; ++i) std::memmove(&out.rgb[i * 3], &out.rgb[i * 4], 3);
  out.rgb.resize(px * 3);
  out.rgb.shrink_to_fit();
  return out;
}

struct JpegError {
  jpeg_error_mgr mgr;
  std::jmp_buf jump;
  char message[JMSG_LENGTH_MAX];
};

void jpeg_fail(j_common_ptr cinfo) {
  auto* err = reinterpret_cast<JpegError*>(cinfo->err);
  (*cinfo->err->format_message)(cinfo, err->message);
  std::longjmp(err->jump, 1);
}

// Warnings (level -1: corrupt or truncated data, which libjpeg would fill with grey) are errors.
void jpeg_message(j_common_ptr cinfo, int level) {
  if (level < 0) jpeg_fail(cinfo);
}

// No C++ object with a destructor lives in this frame: longjmp may leave it. Returns 0 on
// success; 1 with err->message set; 2 when the size is over the limits (w, h set).
int decode_jpeg_raw(const unsigned char* data, unsigned long size, const TextureParams& p,
                    std::vector<uint8_t>& rgb, uint32_t& w, uint32_t& h, JpegError& err) {
  jpeg_decompress_struct cinfo;
  cinfo.err = jpeg_std_error(&err.mgr);
  err.mgr.error_exit = jpeg_fail;
  err.mgr.emit_message = jpeg_message;
  jpeg_create_decompress(&cinfo);
  if (setjmp(err.jump)) {
    jpeg_destroy_decompress(&cinfo);
    return 1;
  }
  cinfo.mem->max_memory_to_use = long(p.max_pixels * 8);
  jpeg_mem_src(&cinfo, data, size);
  jpeg_read_header(&cinfo, TRUE);
  w = cinfo.image_width;
  h = cinfo.image_height;
  if (w == 0 || h == 0 || w > p.max_side || h > p.max_side || uint64_t(w) * h > p.max_pixels) {
    jpeg_destroy_decompress(&cinfo);
    return 2;
  }
  cinfo.out_color_space = JCS_RGB;
  jpeg_start_decompress(&cinfo);
  rgb.resize(size_t(w) * h * 3);
  while (cinfo.output_scanline < cinfo.output_height) {
    JSAMPROW row = rgb.data() + size_t(cinfo.output_scanline) * w * 3;
    jpeg_read_scanlines(&cinfo, &row, 1);
  }
  jpeg_finish_decompress(&cinfo);
  jpeg_destroy_decompress(&cinfo);
  return 0;
}

TextureImage decode_jpeg(std::string_view bytes, const std::string& source,
                         const TextureParams& p) {
  TextureImage out;
  JpegError err{};
  uint32_t w = 0, h = 0;
  const int status =
      decode_jpeg_raw(reinterpret_cast<const unsigned char*>(bytes.data()),
                      static_cast<unsigned long>(bytes.size()), p, out.rgb, w, h, err);
  if (status == 1) refuse(source, std::string("is a corrupt or truncated JPEG: ") + err.message);
  if (status == 2) check_size(w, h, source, p);
  out.width = w;
  out.height = h;
  return out;
}

}  // namespace

TextureImage decode_texture(std::string_view bytes, const std::string& source,
                            const TextureParams& params) {
  static constexpr unsigned char kPng[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  if (bytes.size() >= 8 && std::memcmp(bytes.data(), kPng, 8) == 0)
    return decode_png(bytes, source, params);
  if (bytes.size() >= 3 && static_cast<unsigned char>(bytes[0]) == 0xff &&
      static_cast<unsigned char>(bytes[1]) == 0xd8 && static_cast<unsigned char>(bytes[2]) == 0xff)
    return decode_jpeg(bytes, source, params);
  refuse(source, "is not a PNG or JPEG image");
}

TextureImage read_texture(const std::filesystem::path& path, const std::string& source,
                          const TextureParams& params) {
  std::error_code ec;
  const auto size = std::filesystem::file_size(path, ec);
  if (ec) refuse(source, "cannot be read: " + ec.message());
  if (size > params.max_file_bytes)
    refuse(source, "is " + std::to_string(size) + " bytes, more than the limit of " +
                       std::to_string(params.max_file_bytes));
  std::ifstream in(path, std::ios::binary);
  if (!in) refuse(source, "cannot be opened");
  std::string bytes(static_cast<size_t>(size), '\0');
  if (!in.read(bytes.data(), std::streamsize(size))) refuse(source, "cannot be read");
  return decode_texture(bytes, source, params);
}

}  // namespace stipple
