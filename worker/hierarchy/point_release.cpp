#include "hierarchy/point_release.h"

#include <algorithm>
#include <array>
#include <utility>

#include "hierarchy/memory_trace.h"
#include "hierarchy/visibility.h"

namespace stipple {

void release_unread_patch_fields(PatchHierarchy& patches, int g, bool graph_adjacency) {
  for (size_t l = 0; l < patches.levels.size(); ++l) {
    PatchLevel& L = patches.levels[l];
    if (int(l) != g) {
      std::vector<Vec3>().swap(L.centre);
      std::vector<uint32_t>().swap(L.centre_triangle);
      std::vector<std::array<double, 2>>().swap(L.centre_bary);
    }
    if (int(l) != g || !graph_adjacency) {
      std::vector<uint32_t>().swap(L.neighbour_offset);
      std::vector<uint32_t>().swap(L.neighbour);
    }
    if (int(l) <= g) {  // descendants() reads levels g+1..h, the stratified split those above
      std::vector<uint32_t>().swap(L.child_offset);
      std::vector<uint32_t>().swap(L.child);
    }
  }
  return_free_memory();
}

void release_geometry(const PointStageRelease& r) {
  if (r.mesh) {
    std::vector<Vec3>().swap(r.mesh->positions);
    std::vector<std::array<uint32_t, 3>>().swap(r.mesh->triangles);
  }
  if (r.patches) std::vector<uint32_t>().swap(r.patches->edge_neighbour);
}

std::vector<uint8_t> seams_of(const SurfaceMesh& mesh, const InputMapping& map,
                              const TriangleMesh& input, const std::vector<uint32_t>& edge_nb) {
  if (mesh.input_face.size() == mesh.triangles.size() &&
      mesh.corner_uv.size() == mesh.triangles.size())
    return seams_of_hidden_faces(mesh, input, edge_nb);
  std::vector<uint8_t> present(input.triangles.size(), 0);
  for (size_t t = 0; t < map.size(); ++t) present[map.face(t)] = 1;
  if (std::all_of(present.begin(), present.end(), [](uint8_t x) { return x != 0; })) return {};
  SurfaceMesh view;  // the function reads the triangle count, input_face and corner_uv only
  view.triangles.resize(mesh.triangles.size());
  view.input_face.resize(map.size());
  view.corner_uv.resize(map.size());
  for (size_t t = 0; t < map.size(); ++t) {
    view.input_face[t] = map.face(t);
    view.corner_uv[t] = map.corner_uv(t);
  }
  return seams_of_hidden_faces(view, input, edge_nb);
}

BoundaryWalls boundary_walls(const SurfaceMesh& mesh, const InputMapping& map,
                             const TriangleMesh& input, const std::vector<uint32_t>& edge_nb) {
  const std::vector<uint8_t> seams = seams_of(mesh, map, input, edge_nb);
  return BoundaryWalls(mesh, edge_nb, &seams);
}

std::unique_ptr<const SurfaceWalker> make_walker(const SurfaceMesh& mesh,
                                                 const PatchHierarchy& patches,
                                                 const PointStageRelease& release) {
  if (release.mesh && release.patches)
    return std::make_unique<const SurfaceWalker>(std::move(*release.mesh),
                                                 std::move(release.patches->edge_neighbour));
  return std::make_unique<const SurfaceWalker>(mesh, &patches.edge_neighbour);
}

}  // namespace stipple
