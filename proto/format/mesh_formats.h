#pragma once
// The input mesh formats, in one table: the server's upload check (server/upload_checks.cpp), the
// job store (a job's input_format) and the engine's loader (worker/mesh/mesh_loader.cpp) all read
// it, and tests/unit/mesh_formats_test.cpp checks that what the upload check accepts, the loader
// loads. Also the one rule for the size of a binary STL.
#include <cstdint>
#include <optional>
#include <string_view>

namespace stipple {

enum class MeshFormat { Obj, Ply, Stl, Off };

struct MeshFormatInfo {
  MeshFormat format;
  std::string_view name;       // lower case: ?format=, job input_format, the extension sans dot
  std::string_view extension;  // ".obj"
};

inline constexpr MeshFormatInfo kMeshFormats[] = {
    {MeshFormat::Obj, "obj", ".obj"},
    {MeshFormat::Ply, "ply", ".ply"},
    {MeshFormat::Stl, "stl", ".stl"},
    {MeshFormat::Off, "off", ".off"},
};

// For messages: "obj, ply, stl or off".
inline constexpr std::string_view kMeshFormatNames = "obj, ply, stl or off";

// The format whose lower-case name is `name` ("stl"), or none.
constexpr std::optional<MeshFormat> mesh_format_named(std::string_view name) {
  for (const MeshFormatInfo& f : kMeshFormats)
    if (f.name == name) return f.format;
  return std::nullopt;
}

// The scene formats (proto/scene-format.md): uploads and jobs take them besides the mesh formats,
// the worker builds them with build_scene() (one hierarchy per object), never with load_mesh().
inline constexpr std::string_view kSceneFormats[] = {"gltf", "glb"};

// A mesh with its MTL and textures in one archive (issue 11): unpacked and checked by the
// worker's loader (worker/mesh/mesh_archive.h), which then loads the mesh inside.
inline constexpr std::string_view kArchiveFormat = "zip";

// For messages: every format an upload may have.
inline constexpr std::string_view kInputFormatNames = "obj, ply, stl, off, gltf, glb or zip";

constexpr bool is_scene_format(std::string_view name) {
  for (std::string_view f : kSceneFormats)
    if (f == name) return true;
  return false;
}

// A mesh, scene or archive format name (lower case): what a job's input_format may be.
constexpr bool is_input_format(std::string_view name) {
  return mesh_format_named(name).has_value() || is_scene_format(name) || name == kArchiveFormat;
}

// A binary STL of n triangles is exactly this many bytes (80-byte header, uint32 count, 50 bytes
// per triangle); a file of any other size is not one.
constexpr uint64_t binary_stl_size(uint32_t triangles) { return 84 + 50 * uint64_t(triangles); }

}  // namespace stipple
