#pragma once
// Parts that lie on one another (issue 14): the surface a viewer sees is the union of the parts,
// so a face that lies inside another closed part (a sphere half sunk into a body) or against it
// (the touching faces of two boxes) is hidden and gets no points. The engine places points on the
// visible faces only and `stipple measure` measures over them. See docs/ALGORITHM.md ("Touching
// and interpenetrating parts").
#include <cstdint>
#include <vector>

#include "format/triangle_mesh.h"
#include "mesh/surface_mesh.h"

namespace stipple {

struct VisibilityParams {
  // A face is probed at its centroid moved off the surface along its normal by this much times
  // the diagonal of the mesh's bounding box: hidden when that probe lies inside another closed
  // part.
  double offset = 1e-5;
};

struct VisibilityResult {
  std::vector<uint8_t> hidden;  // per input triangle (empty when nothing is hidden)
  int64_t hidden_faces = 0;
  int64_t parts = 0;         // vertex-connected pieces
  int64_t closed_parts = 0;  // pieces with every edge shared by exactly two of their triangles
  double area = 0;           // of every triangle
  double visible_area = 0;   // of the triangles not hidden
};

// Parts are the vertex-connected pieces of `mesh`; only closed parts hide anything (inside is
// decided by the parity of a ray's crossings, meaningless for an open piece). If every face would
// be hidden, none is. Deterministic.
VisibilityResult find_hidden_faces(const TriangleMesh& mesh, const VisibilityParams& p = {});

// The working triangles whose input face is visible (positions, input faces and corner uv kept).
SurfaceMesh visible_part(const SurfaceMesh& working, const std::vector<uint8_t>& hidden);

// Per working triangle t and edge i (3t + i): 1 where the edge is a seam, i.e. a boundary of
// `working` (edge_nb = edge_neighbours) lying on an input edge whose other input triangle has no
// working triangle (it was hidden). Seams are no walls: the surface a viewer sees goes on there
// onto the other part. Empty when every input face has working triangles.
std::vector<uint8_t> seams_of_hidden_faces(const SurfaceMesh& working, const TriangleMesh& input,
                                           const std::vector<uint32_t>& edge_nb);

// The input triangles that are not hidden (positions shared, unused ones kept).
TriangleMesh visible_part(const TriangleMesh& mesh, const std::vector<uint8_t>& hidden);

}  // namespace stipple
