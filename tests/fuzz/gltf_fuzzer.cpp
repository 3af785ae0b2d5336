// libFuzzer target: the glTF 2.0 reader (worker/scene/gltf_reader.h) on bytes in memory, a GLB
// when they start with "glTF", else glTF JSON. Any input is read into a scene that keeps the
// reader's promises or refused with a stipple::Error; anything else (a crash, a sanitizer report,
// another exception, an allocation over -rss_limit_mb) is a bug.
#include <cstdint>
#include <cstdlib>
#include <span>

#include "errors/errors.h"
#include "scene/gltf_reader.h"

namespace {

// Small limits, so the fuzzer explores the reader's checks rather than huge allocations; the
// defaults only scale these.
stipple::GltfReadParams fuzz_params() {
  stipple::GltfReadParams p;
  p.max_file_bytes = 1 << 20;
  p.max_json_bytes = 1 << 20;
  p.max_triangles = 1 << 20;
  p.texture.max_pixels = 1 << 16;  // images (issue 11)
  p.max_texture_pixels = 1 << 18;
  return p;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const stipple::GltfReadParams params = fuzz_params();
  try {
    const stipple::SceneReadResult r =
        stipple::read_gltf_from_bytes(std::span<const std::uint8_t>(data, size), "fuzz", params);
    // The promises of scene.h: objects' ranges inside the arrays, triangles on existing vertices.
    const stipple::Scene& s = r.scene;
    for (size_t o = 0; o < s.objects.size(); ++o) {
      const uint64_t vb = s.objects.vertex_begin[o], vc = s.objects.vertex_count[o];
      const uint64_t tb = s.objects.triangle_begin[o], tc = s.objects.triangle_count[o];
      if (vb + vc > s.positions.size() || tb + tc > s.triangles.size()) std::abort();
    }
    for (const auto& t : s.triangles)
      for (uint32_t v : t)
        if (v >= s.positions.size()) std::abort();
    // Colour (issue 11): per corner of every triangle, or none; texture indices that exist.
    const stipple::SurfaceColour& c = s.colour;
    if (!c.empty() && c.corner_rgb.size() != 3 * s.triangles.size()) std::abort();
    if (!c.triangle_texture.empty() && (c.triangle_texture.size() != s.triangles.size() ||
                                        c.corner_st.size() != c.corner_rgb.size()))
      std::abort();
    for (int32_t tex : c.triangle_texture)
      if (tex >= int32_t(c.textures.size())) std::abort();
  } catch (const stipple::Error&) {
    // refused: fine
  }
  return 0;
}
