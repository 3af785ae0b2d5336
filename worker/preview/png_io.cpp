#include <png.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <string>

#include "errors/errors.h"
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
