#pragma once
// The colour side of an OBJ file (issue 11), read beside OpenMesh's geometry reader: vertex
// colours (`v x y z r g b`), texture coordinates (`vt`), `usemtl` / `mtllib` and the MTL files'
// `newmtl`, `Kd` and `map_Kd`, with the textures they name. Internal to worker/mesh.
#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "mesh/surface_colour.h"
#include "mesh/texture_image.h"

namespace stipple::mesh_input {

struct ObjMaterial {
  std::string name;
  std::array<float, 3> kd{1, 1, 1};  // linear (MTL colours are linear, as Blender writes them)
  int32_t texture = -1;              // index into ObjAppearance::textures
};

struct ObjAppearance {
  bool present = false;                          // the file has vertex colours or a mtllib
  std::vector<std::array<float, 3>> vertex_rgb;  // per `v` line, linear; empty without colours
  std::vector<std::array<float, 2>> texcoords;   // per `vt` line
  // Faces OpenMesh hands to the importer (three or more distinct corners), in file order:
  std::vector<int32_t> face_material;  // index into materials, or -1
  std::vector<uint64_t> face_begin;    // corners of face f: [face_begin[f], face_begin[f + 1])
  std::vector<int64_t> corner_v;       // 0-based vertex index
  std::vector<int64_t> corner_vt;      // 0-based texture coordinate index, or -1
  std::vector<ObjMaterial> materials;
  std::vector<TextureImage> textures;
};

struct ObjAppearanceParams {
  TextureParams texture;
  uint64_t max_total_pixels = uint64_t(1) << 25;  // all textures of one mesh together
  uint64_t max_mtl_bytes = uint64_t(16) << 20;
};

// Reads the colour side of the OBJ text `data` of `path`; MTL files and textures resolve inside
// path's folder (asset_path.h). `present` is false (and nothing is stored) for a file with neither
// vertex colours nor a mtllib, so colourless meshes cost one scan. Vertex colours are sRGB
// (0..1, or 0..255 when any value exceeds 1) and decoded to linear.
// Throws InvalidInput("<file>: <problem>") for a missing or escaping MTL or texture (the problem
// names it), an undecodable texture, a malformed colour, texture coordinate or corner index.
ObjAppearance read_obj_appearance(const std::filesystem::path& path, std::string_view data,
                                  const ObjAppearanceParams& params = {});

// Per-corner colour of the triangles the importer kept: triangle t came from file face
// source_face[t] (0-based among the faces handed on) with file vertices source_vertex[t].
SurfaceColour obj_surface_colour(ObjAppearance&& a, const std::vector<int64_t>& source_face,
                                 const std::vector<std::array<uint32_t, 3>>& source_vertex);

}  // namespace stipple::mesh_input
