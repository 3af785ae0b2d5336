// libFuzzer target: the server's upload checks (server/upload_checks.*). The input is split into
// the query's format, the Content-Type, the file name and the body; each check answers or throws
// InvalidInput / Unsupported, never anything else.
#include <cstdint>
#include <cstdlib>
#include <string>
#include <string_view>

#include "errors/errors.h"
#include "format/mesh_formats.h"
#include "upload_checks.h"

namespace {

// The next field of `in`, up to a NUL byte (or the end).
std::string_view field(std::string_view& in) {
  const size_t end = in.find('\0');
  const std::string_view f = in.substr(0, end);
  in = end == std::string_view::npos ? std::string_view() : in.substr(end + 1);
  return f;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::string_view in(reinterpret_cast<const char*>(data), size);
  const std::string_view query = field(in), type = field(in), name = field(in);
  std::string format;
  try {
    format = stipple::server::detect_format(query, type, name);
    // Only formats of the one table (meshes, scenes, archives) may come out.
    if (!stipple::is_input_format(format)) std::abort();
  } catch (const stipple::Unsupported&) {
    format = "obj";
  }
  for (const char* f : {format.c_str(), "ply", "stl", "off", "glb", "gltf", "zip"}) {
    try {
      stipple::server::check_mesh_magic(f, in.substr(0, 4096), in.size());
    } catch (const stipple::InvalidInput&) {
    } catch (const stipple::Unsupported&) {
    }
  }
  return 0;
}
