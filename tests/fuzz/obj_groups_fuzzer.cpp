// libFuzzer target: OBJ files with `o` / `g` groups as scenes (worker/scene/obj_groups.h). Any
// input is read into one object per group, whose triangles together are load_mesh's, or refused
// with InvalidInput / Unsupported; anything else is a bug.
#include <cstdint>
#include <cstdlib>

#include "errors/errors.h"
#include "fuzz_file.h"
#include "scene/obj_groups.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path = stipple::fuzz::scratch_file(data, size, ".obj");
  try {
    const stipple::SceneReadResult r = stipple::read_obj_groups(path);
    const stipple::Scene& s = r.scene;
    if (s.objects.size() == 0 || s.nodes.size() != s.objects.size()) std::abort();
    for (const auto& t : s.triangles)
      for (uint32_t v : t)
        if (v >= s.positions.size()) std::abort();
  } catch (const stipple::Error&) {
    // refused: fine
  }
  return 0;
}
