#pragma once
// Finer levels on demand for one view (issue 13): which octree cells of the refinement
// (hierarchy/refinement.h) a view needs, and the hierarchy with those points appended. The rule is
// the renderer's own visible-prefix bound (README of proto/shaders), documented for other renderers
// in proto/hierarchy-format.md ("Finer levels on demand").
#include <cstdint>

#include "format/hierarchy.h"
#include "format/triangle_mesh.h"
#include "hierarchy/refinement.h"
#include "preview/camera.h"
#include "preview/stipple_renderer.h"

namespace stipple::preview {

// True when a point of radius cell.max_radius inside the cell's box (grown by that radius and the
// stipple margin) can be in the frustum of `cam` and reach a drawn size > 0 there: its projected
// radius at the box's nearest eye depth exceeds r_min = sqrt(pi max_size^2 / 4 / (sqrt(3)/2 q t)),
// t = saturation (1 with silhouettes), q the fade range.
bool refinement_wanted(const Camera& cam, const StippleParams& style, double q,
                       const RefinementCell& cell);

struct RefinedView {
  PointHierarchy points;  // the hierarchy, then the refinement's points (levels -1, -2, ...)
  int levels = 0;         // refinement levels added (0: the view needs none, points unchanged)
  int64_t extra_points = 0;
  bool capped = false;  // RefinementParams::max_points stopped a level
  double seconds = 0;
};

// The hierarchy with the finer levels that `view` needs. Without a mesh, or when the view needs
// none, `points` as given.
RefinedView refine_for_view(const PointHierarchy& points, const TriangleMesh* mesh, uint64_t seed,
                            const ViewParams& view, const StippleParams& style,
                            const RefinementParams& params = {});

}  // namespace stipple::preview
