#include "ink_grid.h"

#include <png.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <stdexcept>

#include <sys/wait.h>

namespace stipple::test {

InkGrid ink_grid_channel(const std::filesystem::path& path, int channel, int columns, int rows) {
  png_image img;
  std::memset(&img, 0, sizeof img);
  img.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_file(&img, path.c_str()))
    throw std::runtime_error(path.string() + ": cannot read PNG: " + img.message);
  img.format = PNG_FORMAT_RGB;
  std::vector<uint8_t> px(PNG_IMAGE_SIZE(img));
  if (!png_image_finish_read(&img, nullptr, px.data(), 0, nullptr))
    throw std::runtime_error(path.string() + ": cannot decode PNG: " + img.message);
  const size_t w = img.width, h = img.height;
  InkGrid g;
  g.columns = columns;
  g.rows = rows;
  g.ink.assign(size_t(columns) * rows, 0.0);
  std::vector<double> count(g.ink.size(), 0.0);
  for (size_t y = 0; y < h; ++y)
    for (size_t x = 0; x < w; ++x) {
      const uint8_t* p = &px[(y * w + x) * 3];
      const size_t cell = (y * rows / h) * columns + x * columns / w;
      g.ink[cell] +=
          channel >= 0 ? 1.0 - p[channel] / 255.0 : 1.0 - (p[0] + p[1] + p[2]) / (3.0 * 255.0);
      count[cell] += 1;
    }
  for (size_t i = 0; i < g.ink.size(); ++i) g.ink[i] /= std::max(count[i], 1.0);
  return g;
}

InkGrid ink_grid(const std::filesystem::path& path, int columns, int rows) {
  return ink_grid_channel(path, -1, columns, rows);
}

double max_relative_ink_difference(const InkGrid& a, const InkGrid& b, double min_ink) {
  if (a.ink.size() != b.ink.size()) throw std::runtime_error("ink grids differ in size");
  double worst = 0;
  for (size_t i = 0; i < a.ink.size(); ++i) {
    const double d = std::abs(a.ink[i] - b.ink[i]);
    worst = std::max(worst, d / std::max({a.ink[i], b.ink[i], min_ink}));
  }
  return worst;
}

int run_command(const std::string& command) {
  const int status = std::system(command.c_str());
  return status == -1 ? -1 : WEXITSTATUS(status);
}

}  // namespace stipple::test
