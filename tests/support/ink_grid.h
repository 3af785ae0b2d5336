#pragma once
// Ink of a picture file per cell of a grid, for comparing renders of one view across formats and
// sizes (PNG, an SVG or PDF rasterised by an external program, a poster and its small version).
// Ink = mean darkness 1 - (R + G + B) / (3 * 255) on white paper, 0 (paper) to 1 (black).
#include <filesystem>
#include <string>
#include <vector>

namespace stipple::test {

struct InkGrid {
  int columns = 0, rows = 0;
  std::vector<double> ink;  // row-major, top row first
};

// Reads an 8-bit PNG (any colour type); throws std::runtime_error naming the file.
InkGrid ink_grid(const std::filesystem::path& path, int columns = 8, int rows = 8);
// The same for one channel (0 red, 1 green, 2 blue): ink = 1 - channel / 255 (-1: the mean).
InkGrid ink_grid_channel(const std::filesystem::path& path, int channel, int columns = 8,
                         int rows = 8);

// The largest per-cell difference |a - b| / max(a, b) over the cells where either has at least
// `min_ink` ink (emptier cells are compared absolutely: their |a - b| counts against min_ink).
double max_relative_ink_difference(const InkGrid& a, const InkGrid& b, double min_ink = 0.01);

// Runs a shell command; returns its exit status (for the external rasterisers).
int run_command(const std::string& command);

}  // namespace stipple::test
