// The view's selection rule for finer levels on demand (view_refinement.h).
#include "preview/view_refinement.h"

#include <algorithm>
#include <cmath>

#include "preview/render_math.h"

namespace stipple::preview {

bool refinement_wanted(const Camera& cam, const StippleParams& style, double q,
                       const RefinementCell& cell) {
  const double t_max = style.silhouettes ? 1.0 : std::min(double(style.saturation), 1.0);
  if (!(t_max > 0)) return false;
  const double full_area = detail::kPi * 0.25 * double(style.max_size_px) * style.max_size_px;
  const double r_min_px = std::sqrt(full_area / (detail::kHexCell * q * t_max));
  const double px_per_world_at_w1 = double(cam.projection[5]) * 0.5 * cam.height;
  const detail::V3 c{(cell.lo[0] + cell.hi[0]) / 2, (cell.lo[1] + cell.hi[1]) / 2,
                     (cell.lo[2] + cell.hi[2]) / 2};
  const detail::V3 half{(cell.hi[0] - cell.lo[0]) / 2, (cell.hi[1] - cell.lo[1]) / 2,
                        (cell.hi[2] - cell.lo[2]) / 2};
  const double reach = detail::len3(half) + cell.max_radius;
  const auto& vm = cam.view;
  const double depth = -(vm[2] * c[0] + vm[6] * c[1] + vm[10] * c[2] + vm[14]);
  if (depth + reach < cam.near_plane) return false;  // wholly behind the eye
  const double w_min = std::max(depth - reach, cam.near_plane);
  const double r_px = cell.max_radius * px_per_world_at_w1 / w_min;
  if (r_px <= r_min_px) return false;
  const double margin =
      (0.5 * style.max_size_px + 2.0) * std::max(depth + reach, w_min) / px_per_world_at_w1;
  const auto planes = detail::frustum_planes(detail::multiply(cam.projection, cam.view));
  for (const auto& pl : planes)
    if (pl[0] * c[0] + pl[1] * c[1] + pl[2] * c[2] + pl[3] < -(reach + margin)) return false;
  return true;
}

RefinedView refine_for_view(const PointHierarchy& points, const TriangleMesh* mesh, uint64_t seed,
                            const ViewParams& view, const StippleParams& style,
                            const RefinementParams& params) {
  RefinedView out;
  if (!mesh || mesh->triangles.empty() || points.size() == 0 || params.max_levels <= 0) {
    out.points = points;
    return out;
  }
  const Camera cam = make_camera(view, bounding_sphere(points, mesh));
  const double q = style.fade > 0 ? style.fade : fade_from_level_counts(level_counts_of(points));
  RefinementInput in;
  in.hierarchy = &points;
  in.mesh = mesh;
  in.seed = seed;
  in.wanted = [&](const RefinementCell& c) { return refinement_wanted(cam, style, q, c); };
  const RefinementResult r = build_refinement(in, params);
  out.levels = int(r.level_points.size());
  out.extra_points = int64_t(r.points.size());
  out.capped = r.capped;
  out.seconds = r.seconds;
  out.points = out.extra_points > 0 ? append_refinement(points, r.points) : points;
  return out;
}

}  // namespace stipple::preview
