// libFuzzer target: the hierarchy PLY reader (proto/format/hierarchy_ply.*). Any input is read or
// refused with InvalidInput; a file it reads must write back and read again to the same points.
#include <cstdint>
#include <cstdlib>
#include <cstring>

#include "errors/errors.h"
#include "format/hierarchy_ply.h"
#include "fuzz_file.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path = stipple::fuzz::scratch_file(data, size, ".ply");
  stipple::PlyHierarchyFile f;
  try {
    f = stipple::read_hierarchy_ply_file(path);
  } catch (const stipple::InvalidInput&) {
    return 0;
  }
  stipple::write_hierarchy_ply(f.points, f.info, path);
  const stipple::PlyHierarchyFile again = stipple::read_hierarchy_ply_file(path);
  if (again.points.size() != f.points.size() ||
      std::memcmp(again.points.radius.data(), f.points.radius.data(),
                  f.points.size() * sizeof(float)) != 0)
    std::abort();
  return 0;
}
