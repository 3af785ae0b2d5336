#pragma once
// OBJ files with `o` / `g` groups as scenes of static objects. The mesh itself is loaded, checked
// and repaired by load_mesh() (worker/mesh); this only assigns its triangles to the groups.
#include <filesystem>

#include "mesh/mesh_loader.h"
#include "scene/scene.h"

namespace stipple {

// One static object per group name, in the order names first appear; an `o` or `g` line starts a
// group named by the rest of the line (trimmed), faces before any group belong to "default", a
// group met again gathers its later faces too, and groups without triangles make no object.
// Each object has its own node (identity transform, named after it) and its own copy of the
// vertices it uses. source_primitive is the OBJ face index (0-based over all `f` lines) and
// source_triangle the triangle of that face's fan from its first corner.
// The triangles are those of load_mesh(path, params), in its order (zero-area triangles dropped,
// complex edges repaired); its errors pass through (InvalidInput / Unsupported).
SceneReadResult read_obj_groups(const std::filesystem::path& path, const LoadParams& params = {});

// How many objects read_obj_groups() would make: the distinct group names (as above) that have at
// least one `f` line, found by a scan of the lines alone (no mesh is loaded). 0 for a file that
// cannot be read. `stipple build` builds an OBJ with two or more as a scene, any other as one mesh.
size_t count_obj_groups(const std::filesystem::path& path);

}  // namespace stipple
