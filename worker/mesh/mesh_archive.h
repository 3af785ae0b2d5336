#pragma once
// A mesh with its MTL and textures in one .zip (issue 11): extracted with limits enforced while
// reading into a private folder, where the mesh's names resolve by the usual rules (asset_path.h).
// Internal to worker/mesh (load_mesh reads `.zip` paths through it).
#include <cstdint>
#include <filesystem>

namespace stipple::mesh_input {

struct ArchiveParams {
  uint64_t max_entries = 1000;                   // files and folders in the archive
  uint64_t max_total_bytes = uint64_t(2) << 30;  // uncompressed, all entries, counted as read
  uint64_t max_ratio = 200;  // uncompressed / compressed of an entry (past max_ratio_floor)
  uint64_t max_ratio_floor = uint64_t(1) << 20;  // entries smaller than this are not ratio-checked
};

// Extracts `archive` into the existing empty folder `dir` and returns the path of its one mesh
// (a .obj/.ply/.stl/.off file; when several, the only one in the top-most folder holding any).
// Refused with InvalidInput("<archive>: <problem>"): not a readable zip, more entries than the
// limit, an entry name that is absolute, has a `..` component, a backslash or a NUL, a duplicate
// name, a symbolic link, an encrypted entry, more bytes (or a higher ratio) than the limits while
// decompressing, no mesh or an ambiguous one.
std::filesystem::path extract_mesh_archive(const std::filesystem::path& archive,
                                           const std::filesystem::path& dir,
                                           const ArchiveParams& params = {});

}  // namespace stipple::mesh_input
