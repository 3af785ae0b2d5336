// libFuzzer target (issue 11): the colour input. The first byte picks the parser: even, the
// texture decoder (worker/mesh/texture_image.*: PNG through libpng, JPEG through libjpeg, small
// limits); odd, the rest is an MTL file that a fixed textured OBJ names, loaded through load_mesh
// (OBJ colour side, MTL, asset name rules). Any input is decoded or refused with InvalidInput;
// a decoded image has the size it declares.
#include <unistd.h>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>

#include "errors/errors.h"
#include "mesh/mesh_loader.h"
#include "mesh/texture_image.h"

namespace {

namespace fs = std::filesystem;

const fs::path& folder() {
  static const fs::path dir = [] {
    fs::path d = fs::temp_directory_path() / ("stipple-fuzz-colour-" + std::to_string(::getpid()));
    fs::create_directories(d);
    std::ofstream(d / "m.obj") << "mtllib m.mtl\nv 0 0 0 1 0 0\nv 1 0 0 0 1 0\nv 0 1 0 0 0 1\n"
                                  "vt 0 0\nvt 1 0\nvt 0 1\nusemtl a\nf 1/1 2/2 3/3\n";
    return d;
  }();
  return dir;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::string_view rest(reinterpret_cast<const char*>(data) + 1, size - 1);
  if (data[0] % 2 == 0) {
    stipple::TextureParams p;
    p.max_side = 512;
    p.max_pixels = 1 << 16;
    try {
      const stipple::TextureImage img = stipple::decode_texture(rest, "fuzz", p);
      if (img.rgb.size() != size_t(img.width) * img.height * 3) std::abort();
    } catch (const stipple::InvalidInput&) {
    }
    return 0;
  }
  {
    std::ofstream out(folder() / "m.mtl", std::ios::binary | std::ios::trunc);
    out.write(rest.data(), std::streamsize(rest.size()));
  }
  stipple::LoadParams lp;
  lp.texture.max_side = 512;
  lp.texture.max_pixels = 1 << 16;
  try {
    const stipple::LoadResult r = stipple::load_mesh(folder() / "m.obj", lp);
    if (r.colour.corner_rgb.size() != r.mesh.triangles.size() * 3) std::abort();
  } catch (const stipple::InvalidInput&) {
  }
  return 0;
}
