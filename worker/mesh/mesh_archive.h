#pragma once
// A mesh with its MTL and textures, or a glTF with its buffers and images, in one .zip (issue 11):
// extracted with limits enforced while reading into a private folder, where the model's names
// resolve by the usual rules (asset_path.h). load_mesh reads `.zip` paths through it, and
// build_scene (worker/scene/scene_build.h) a zip whose model is a .gltf or .glb.
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>

namespace stipple::mesh_input {

struct ArchiveParams {
  uint64_t max_entries = 1000;                   // files and folders in the archive
  uint64_t max_total_bytes = uint64_t(2) << 30;  // uncompressed, all entries, counted as read
  uint64_t max_ratio = 200;  // uncompressed / compressed of an entry (past max_ratio_floor)
  uint64_t max_ratio_floor = uint64_t(1) << 20;  // entries smaller than this are not ratio-checked
};

// Extracts `archive` into the existing empty folder `dir` and returns the path of its one model
// (a .obj/.ply/.stl/.off/.gltf/.glb file; when several, the only one in the top-most folder holding
// any).
// Refused with InvalidInput("<archive>: <problem>"): not a readable zip, more entries than the
// limit, an entry name that is absolute, has a `..` component, a backslash or a NUL, a duplicate
// name, a symbolic link, an encrypted entry, more bytes (or a higher ratio) than the limits while
// decompressing, no mesh or an ambiguous one.
std::filesystem::path extract_mesh_archive(const std::filesystem::path& archive,
                                           const std::filesystem::path& dir,
                                           const ArchiveParams& params = {});

// The entry extract_mesh_archive would pick as the model, from the entry names alone (nothing
// extracted, no limit checked), or "" when the archive cannot be listed or its model is missing or
// ambiguous (extracting it then says why): lets a caller choose a scene build before extracting.
std::string archive_model_name(const std::filesystem::path& archive);

// Extracts `archive` into a private temporary folder, calls fn with the path of its model and
// removes the folder, whatever happens. An InvalidInput from the extraction or from fn names the
// archive and the entry, not the temporary folder.
void with_extracted_model(const std::filesystem::path& archive, const ArchiveParams& params,
                          const std::function<void(const std::filesystem::path& model)>& fn);

}  // namespace stipple::mesh_input
