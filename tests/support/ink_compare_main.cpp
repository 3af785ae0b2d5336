// `stipple_ink_compare A.png B.png [COLUMNS ROWS]`: the ink of two pictures per grid cell and the
// largest relative difference (cells under 5% ink held to 0.0025 absolute, as in print_test), as
// JSON (the print figures of docs/BENCHMARKS.md).
#include <cstdio>
#include <cstdlib>
#include <exception>

#include "ink_grid.h"

int main(int argc, char** argv) {
  if (argc != 3 && argc != 5) {
    std::fprintf(stderr, "usage: stipple_ink_compare A.png B.png [COLUMNS ROWS]\n");
    return 2;
  }
  try {
    const int c = argc == 5 ? std::atoi(argv[3]) : 8, r = argc == 5 ? std::atoi(argv[4]) : 8;
    const auto a = stipple::test::ink_grid(argv[1], c, r),
               b = stipple::test::ink_grid(argv[2], c, r);
    double ta = 0, tb = 0;
    for (size_t i = 0; i < a.ink.size(); ++i) ta += a.ink[i], tb += b.ink[i];
    if (std::getenv("STIPPLE_INK_CELLS"))  // the cells too: "a/b" per cell, one grid row a line
      for (int y = 0; y < r; ++y) {
        for (int x = 0; x < c; ++x)
          std::fprintf(stderr, " %.3f/%.3f", a.ink[size_t(y) * c + x], b.ink[size_t(y) * c + x]);
        std::fprintf(stderr, "\n");
      }
    std::printf("{\"max_cell_difference\":%.4f,\"ink_a\":%.4f,\"ink_b\":%.4f}\n",
                stipple::test::max_relative_ink_difference(a, b, 0.05), ta / a.ink.size(),
                tb / b.ink.size());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 2;
  }
  return 0;
}
