// libFuzzer target: load_mesh on one format (STIPPLE_FUZZ_EXTENSION: ".obj", ".ply", ".stl" or
// ".off"). Any input must either load into a mesh that keeps the loader's promises or be refused
// with InvalidInput; anything else (a crash, a sanitizer report, another exception) is a bug.
#include <cmath>
#include <cstdint>
#include <cstdlib>

#include "errors/errors.h"
#include "fuzz_file.h"
#include "mesh/mesh_loader.h"

#ifndef STIPPLE_FUZZ_EXTENSION
#error "define STIPPLE_FUZZ_EXTENSION"
#endif

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path = stipple::fuzz::scratch_file(data, size, STIPPLE_FUZZ_EXTENSION);
  try {
    const stipple::LoadResult r = stipple::load_mesh(path);
    // The promises of mesh_loader.h: triangles on existing, distinct corners, finite positions.
    const auto& m = r.mesh;
    if (m.triangles.empty() || int64_t(m.triangles.size()) != r.stats.triangles) std::abort();
    for (const auto& t : m.triangles) {
      for (uint32_t v : t)
        if (v >= m.positions.size()) std::abort();
      if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) std::abort();
    }
    for (const auto& p : m.positions)
      for (float x : p)
        if (!std::isfinite(x)) std::abort();
  } catch (const stipple::InvalidInput&) {
    // refused: fine
  }
  return 0;
}
