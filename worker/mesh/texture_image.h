#pragma once
// Decoding the textures a mesh names (PNG through libpng, JPEG through libjpeg-turbo) with limits
// checked on the declared size before any pixel buffer is allocated (issue 11).
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

#include "mesh/surface_colour.h"

namespace stipple {

struct TextureParams {
  uint32_t max_side = 16384;                // largest width or height accepted
  uint64_t max_pixels = uint64_t(1) << 24;  // largest width * height (4096 x 4096): <= 64 MiB
                                            // while decoding, 48 MiB kept
  uint64_t max_file_bytes = uint64_t(256) << 20;
};

// Decodes a whole PNG or JPEG file held in `bytes` (recognised by its signature) to 8-bit sRGB
// RGB, top row first. Alpha is dropped, grey expanded, 16-bit reduced, palette expanded, a PNG
// with gAMA/iCCP converted to sRGB by libpng. `source` prefixes every message.
// Throws InvalidInput("<source>: <problem>") for another format, a size over the limits (before
// allocating pixels), and any corrupt or truncated data (libjpeg's warnings, such as a premature
// end of data, count as errors: no grey-filled half images).
TextureImage decode_texture(std::string_view bytes, const std::string& source,
                            const TextureParams& params = {});

// Reads and decodes the file `path` (InvalidInput "<source>: ..." when missing or unreadable).
TextureImage read_texture(const std::filesystem::path& path, const std::string& source,
                          const TextureParams& params = {});

}  // namespace stipple
