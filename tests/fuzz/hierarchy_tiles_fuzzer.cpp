// libFuzzer target: the readers of tiles/ (proto/format/hierarchy_tiles.*): one tile's Draco point
// cloud and index.json, on the same bytes. Each input is decoded or refused with InvalidInput.
#include <cstdint>
#include <span>
#include <string_view>

#include "errors/errors.h"
#include "format/hierarchy_tiles.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::span<const char> bytes(reinterpret_cast<const char*>(data), size);
  try {
    stipple::decode_tile(bytes);
  } catch (const stipple::InvalidInput&) {
  }
  try {
    stipple::parse_tile_index(std::string_view(bytes.data(), bytes.size()));
  } catch (const stipple::InvalidInput&) {
  }
  return 0;
}
