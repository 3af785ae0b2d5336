#include <png.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>

#include "errors/errors.h"
#include "preview/atomic_file.h"
#include "preview/stipple_renderer.h"

namespace stipple::preview {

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
  const std::filesystem::path tmp = detail::temp_path(path);
  if (!png_image_write_to_file(&png, tmp.c_str(), 0, rgb.data(), image.width * 3, nullptr)) {
    std::string why = png.message;
    png_image_free(&png);
    throw Internal(path.string() + ": cannot write PNG: " + why);
  }
  detail::commit_temp(path, "PNG");
}

struct PngRowWriter::Impl {
  std::filesystem::path path;
  std::FILE* file = nullptr;
  png_structp png = nullptr;
  png_infop info = nullptr;
  int width = 0, height = 0, rows = 0;
  std::vector<uint8_t> rgb;
  bool done = false;
  // Also runs when the constructor throws half way.
  ~Impl() {
    if (png) png_destroy_write_struct(&png, &info);
    if (file) std::fclose(file);
    if (!done) {
      std::error_code ec;
      std::filesystem::remove(detail::temp_path(path), ec);
    }
  }
};

namespace {

[[noreturn]] void png_fail(png_structp png, png_const_charp message) {
  throw Internal(std::string("cannot write PNG: ") + message);
  (void)png;
}
void png_warn(png_structp, png_const_charp) {}

}  // namespace

PngRowWriter::PngRowWriter(const std::filesystem::path& path, int width, int height, double dpi)
    : impl_(std::make_unique<Impl>()) {
  Impl& w = *impl_;
  w.path = path;
  w.width = width;
  w.height = height;
  w.file = std::fopen(detail::temp_path(path).c_str(), "wb");
  if (!w.file) throw Internal(path.string() + ": cannot write PNG");
  // libpng reports errors through png_fail, which throws (libpng is built to allow a C++ throw
  // out of its error callback: it never returns to the library).
  w.png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, png_fail, png_warn);
  w.info = w.png ? png_create_info_struct(w.png) : nullptr;
  if (!w.info) throw Internal(path.string() + ": cannot write PNG: out of memory");
  png_init_io(w.png, w.file);
  png_set_IHDR(w.png, w.info, png_uint_32(width), png_uint_32(height), 8, PNG_COLOR_TYPE_RGB,
               PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  if (dpi > 0) {
    const auto ppm = png_uint_32(std::lround(dpi / 0.0254));
    png_set_pHYs(w.png, w.info, ppm, ppm, PNG_RESOLUTION_METER);
  }
  png_write_info(w.png, w.info);
  w.rgb.resize(static_cast<size_t>(width) * 3);
}

PngRowWriter::~PngRowWriter() = default;

void PngRowWriter::write_rows(const Image& strip) {
  Impl& w = *impl_;
  if (strip.width != w.width || w.rows + strip.height > w.height)
    throw Internal("PngRowWriter: strip does not fit the image");
  for (int y = 0; y < strip.height; ++y) {
    const uint8_t* row = strip.rgba.data() + static_cast<size_t>(y) * strip.width * 4;
    for (int x = 0; x < w.width; ++x)
      for (int k = 0; k < 3; ++k) w.rgb[size_t(x) * 3 + k] = row[size_t(x) * 4 + k];
    png_write_row(w.png, w.rgb.data());
  }
  w.rows += strip.height;
}

void PngRowWriter::finish() {
  Impl& w = *impl_;
  if (w.rows != w.height) throw Internal("PngRowWriter: image has missing rows");
  png_write_end(w.png, nullptr);
  png_destroy_write_struct(&w.png, &w.info);
  const bool bad = std::fclose(w.file) != 0;
  w.file = nullptr;
  if (bad) throw Internal(w.path.string() + ": cannot write PNG");
  detail::commit_temp(w.path, "PNG");
  w.done = true;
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
