// libFuzzer target: the Draco decoders of hierarchy.drc and mesh.drc (proto/format/
// hierarchy_draco.*), on the same bytes. Each input is decoded or refused with InvalidInput.
#include <cstdint>
#include <span>

#include "errors/errors.h"
#include "format/hierarchy_draco.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::span<const char> bytes(reinterpret_cast<const char*>(data), size);
  try {
    stipple::decode_hierarchy_drc(bytes);
  } catch (const stipple::InvalidInput&) {
  }
  try {
    stipple::decode_mesh_drc(bytes);
  } catch (const stipple::InvalidInput&) {
  }
  return 0;
}
