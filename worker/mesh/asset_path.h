#pragma once
// Where a file named inside a mesh (OBJ `mtllib`, MTL `map_Kd`) may be read from: only inside the
// folder the mesh came from (issue 11). Internal to worker/mesh.
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>

namespace stipple::mesh_input {

// The path of `name` under `base` (the mesh's folder). Refused with InvalidInput
// "<source>: <what> '<name>' <reason>" when the name is empty, absolute (`/x`, `C:x`, `\\x`),
// has a `..` component, names something missing or not a regular file, or passes through a
// symbolic link (any component below `base`). Backslashes count as separators.
std::filesystem::path resolve_asset(const std::filesystem::path& base, std::string_view name,
                                    std::string_view what, const std::string& source);

// The same rules, but a name that is valid and merely missing gives nullopt instead of an error
// (an OBJ uploaded without its `mtllib`: the geometry still builds, without colour).
std::optional<std::filesystem::path> find_asset(const std::filesystem::path& base,
                                                std::string_view name, std::string_view what,
                                                const std::string& source);

}  // namespace stipple::mesh_input
