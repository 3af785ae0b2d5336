#pragma once
// What the point stage frees as it goes (issue 14, memory; docs/ALGORITHM.md, "Freeing what the
// point stage no longer reads"), and the pieces of its setup that a consuming build orders so that
// the inputs are freed early. None of it changes the output.
#include <cstdint>
#include <memory>
#include <vector>

#include "format/triangle_mesh.h"
#include "hierarchy/patch_fusion.h"
#include "hierarchy/point_mapping.h"
#include "hierarchy/polish.h"
#include "hierarchy/surface_walk.h"
#include "mesh/surface_mesh.h"

namespace stipple {

// What a build may free as soon as it no longer reads it (both null: nothing is freed).
struct PointStageRelease {
  SurfaceMesh* mesh = nullptr;
  PatchHierarchy* patches = nullptr;
};

// Before the finest point level (graph level g): frees the fields of the patch
// levels that its placement does not read. It reads every level's area (size()) and parent, the
// child lists above level g, and on level g the centres and, if `graph_adjacency` (the token rule
// runs there), the adjacency; then returns the free pages (memory_trace.h).
void release_unread_patch_fields(PatchHierarchy& patches, int g, bool graph_adjacency);

// Once the walker and the walls exist, the point stage reads only the input mapping and the
// patch levels: frees the mesh's positions and triangles and the patch edge adjacency.
void release_geometry(const PointStageRelease& r);

// seams_of_hidden_faces() (visibility.h) for a mesh whose mapping may have been taken
// (InputMapping::take), and the boundary walls with those seams skipped.
std::vector<uint8_t> seams_of(const SurfaceMesh& mesh, const InputMapping& map,
                              const TriangleMesh& input, const std::vector<uint32_t>& edge_nb);
BoundaryWalls boundary_walls(const SurfaceMesh& mesh, const InputMapping& map,
                             const TriangleMesh& input, const std::vector<uint32_t>& edge_nb);

// The walker; a consuming build (both pointers set) hands it the mesh's geometry and the edge
// adjacency, which it frees as it goes (build the walls before: they read both).
std::unique_ptr<const SurfaceWalker> make_walker(const SurfaceMesh& mesh,
                                                 const PatchHierarchy& patches,
                                                 const PointStageRelease& release);

}  // namespace stipple
