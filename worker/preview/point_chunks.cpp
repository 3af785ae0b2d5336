#include "preview/point_chunks.h"

#include <algorithm>
#include <cmath>

#include "preview/stipple_renderer.h"

namespace stipple::preview {

namespace detail {
namespace {

// The chunk key of every point: grid cell x dominant normal direction.
std::vector<uint32_t> chunk_keys(const PointHierarchy& points, int& g) {
  const size_t n = points.size();
  V3 lo{1e300, 1e300, 1e300}, hi{-1e300, -1e300, -1e300};
  for (const auto& p : points.position)
    for (int k = 0; k < 3; ++k) {
      lo[k] = std::min(lo[k], double(p[k]));
      hi[k] = std::max(hi[k], double(p[k]));
    }
  // About 300 points per cell: enough chunks to cull, few enough draw calls.
  g = std::clamp(static_cast<int>(std::cbrt(double(n) / 300.0)), 1, 24);
  std::vector<uint32_t> key(n);
  for (size_t i = 0; i < n; ++i) {
    int cell[3];
    for (int k = 0; k < 3; ++k) {
      double ext = hi[k] - lo[k];
      int c = ext > 0 ? static_cast<int>((points.position[i][k] - lo[k]) / ext * g) : 0;
      cell[k] = std::clamp(c, 0, g - 1);
    }
    const auto& nm = points.normal[i];
    int axis = 0;
    for (int k = 1; k < 3; ++k)
      if (std::abs(nm[k]) > std::abs(nm[axis])) axis = k;
    int bucket = axis * 2 + (nm[axis] < 0 ? 1 : 0);
    key[i] = static_cast<uint32_t>(((cell[0] * g + cell[1]) * g + cell[2]) * 6 + bucket);
  }
  return key;
}

// Bounding sphere and normal cone of the points of one chunk (k = its key).
Chunk chunk_bounds(const std::vector<float>& data, int64_t offset, int64_t count, size_t k) {
  Chunk c;
  c.offset = offset;
  c.count = count;
  V3 clo{1e300, 1e300, 1e300}, chi{-1e300, -1e300, -1e300};
  for (int64_t j = c.offset; j < c.offset + c.count; ++j)
    for (int a = 0; a < 3; ++a) {
      clo[a] = std::min(clo[a], double(data[j * kStride + a]));
      chi[a] = std::max(chi[a], double(data[j * kStride + a]));
    }
  c.centre = {(clo[0] + chi[0]) / 2, (clo[1] + chi[1]) / 2, (clo[2] + chi[2]) / 2};
  // Normal cone around the mean normal (tighter than the bucket's axis).
  V3 mean{0, 0, 0};
  for (int64_t j = c.offset; j < c.offset + c.count; ++j)
    for (int a = 0; a < 3; ++a) mean[a] += data[j * kStride + 3 + a];
  c.axis = unit3(mean);
  if (len3(c.axis) == 0) {
    const int bucket = static_cast<int>(k % 6);
    c.axis[bucket / 2] = bucket % 2 ? -1.0 : 1.0;
  }
  double min_cos = 1.0;
  for (int64_t j = c.offset; j < c.offset + c.count; ++j) {
    const float* d = &data[j * kStride];
    V3 q{d[0] - c.centre[0], d[1] - c.centre[1], d[2] - c.centre[2]};
    c.radius = std::max(c.radius, len3(q));
    V3 nm{d[3], d[4], d[5]};
    double nl = len3(nm);
    min_cos = std::min(min_cos, nl > 0 ? dot3(nm, c.axis) / nl : -1.0);
  }
  c.cone_angle = std::acos(std::clamp(min_cos, -1.0, 1.0));
  return c;
}

}  // namespace

ChunkedPoints chunk_points(const PointHierarchy& points, const std::array<float, 3>& centre) {
  const size_t n = points.size();
  int g = 1;
  const std::vector<uint32_t> key = chunk_keys(points, g);
  const size_t keys = static_cast<size_t>(g) * g * g * 6;
  // A stable counting sort keeps hierarchy order within each chunk.
  std::vector<int64_t> start(keys + 1, 0);
  for (uint32_t k : key) ++start[k + 1];
  for (size_t k = 0; k < keys; ++k) start[k + 1] += start[k];
  std::vector<int64_t> order(n);
  {
    std::vector<int64_t> fill(start.begin(), start.end() - 1);
    for (size_t i = 0; i < n; ++i)
      order[static_cast<size_t>(fill[key[i]]++)] = static_cast<int64_t>(i);
  }
  ChunkedPoints out;
  // Normals facing inwards (a mesh wound clockwise, as some scans are) would cull the visible side:
  // the sign of the flux sum (p - c).n r^2 (~ 3 x volume for a closed surface) orients them.
  double flux = 0;
  for (size_t i = 0; i < n; ++i) {
    const V3 d = sub(to_v3(points.position[i]), to_v3(centre));
    flux += dot3(d, to_v3(points.normal[i])) * double(points.radius[i]) * points.radius[i];
  }
  out.flip_normals = flux < 0;
  const float sign = out.flip_normals ? -1.0f : 1.0f;
  out.data.resize(n * kStride);
  out.radius.resize(n);
  for (size_t j = 0; j < n; ++j) {
    const size_t i = static_cast<size_t>(order[j]);
    float* d = &out.data[j * kStride];
    for (int k = 0; k < 3; ++k) d[k] = points.position[i][k];
    for (int k = 0; k < 3; ++k) d[3 + k] = sign * points.normal[i][k];
    d[6] = points.radius[i];
    d[7] = points.albedo.empty() ? 1.0f : float(points.albedo[i]) / 255.0f;
    for (int k = 0; k < 3; ++k)
      d[8 + k] = points.colour.empty() ? 1.0f : float(points.colour[i][size_t(k)]) / 255.0f;
    out.radius[j] = points.radius[i];
  }
  for (size_t k = 0; k < keys; ++k) {
    if (start[k + 1] == start[k]) continue;
    out.chunks.push_back(chunk_bounds(out.data, start[k], start[k + 1] - start[k], k));
  }
  return out;
}

std::vector<PrefixDraw> visible_prefixes(const std::vector<Chunk>& chunks,
                                         const std::vector<float>& chunk_radius, const Camera& cam,
                                         const StippleParams& params, double q) {
  std::vector<PrefixDraw> out;
  const double t_max = params.silhouettes ? 1.0 : std::min(double(params.saturation), 1.0);
  if (!(t_max > 0)) return out;
  const double full_area = kPi * 0.25 * double(params.max_size_px) * params.max_size_px;
  const double r_min_px = std::sqrt(full_area / (kHexCell * q * t_max));
  const double px_per_world_at_w1 = double(cam.projection[5]) * 0.5 * cam.height;
  const auto planes = frustum_planes(multiply(cam.projection, cam.view));
  const V3 eye = to_v3(cam.eye);
  const double margin_px = 0.5 * params.max_size_px + 2.0;
  // Whole chunks facing away are skipped in the opaque style only (the shader's rule, so culling
  // never changes the picture); the transparent style draws everything.
  const bool cull_back = params.depth_pass;
  for (const Chunk& c : chunks) {
    const V3 to_chunk = sub(c.centre, eye);
    const double dist = len3(to_chunk);
    // Frustum: the margin covers the stipple quads that stick out of the points' sphere.
    const double w_far = dist + c.radius;
    const double margin = margin_px * w_far / px_per_world_at_w1;
    bool outside = false;
    for (const auto& pl : planes)
      if (pl[0] * c.centre[0] + pl[1] * c.centre[1] + pl[2] * c.centre[2] + pl[3] <
          -(c.radius + margin)) {
        outside = true;
        break;
      }
    if (outside && params.cpu_culling) continue;
    // Normal cone: every point faces away when the cone and the view cone cannot meet.
    if (cull_back && dist > c.radius) {
      const double beta = std::asin(std::min(1.0, c.radius / dist));
      const V3 v{-to_chunk[0] / dist, -to_chunk[1] / dist, -to_chunk[2] / dist};
      const double theta = std::acos(std::clamp(dot3(c.axis, v), -1.0, 1.0));
      if (theta > 0.5 * kPi + c.cone_angle + beta && params.cpu_culling) continue;
    }
    // Prefix: points too small at the chunk's nearest depth can never be drawn.
    // The smallest clip w (eye depth, not distance) of any point in the chunk's sphere.
    const M4& vm = cam.view;
    const double depth =
        -(vm[2] * c.centre[0] + vm[6] * c.centre[1] + vm[10] * c.centre[2] + vm[14]);
    const double w_min = std::max(depth - c.radius, cam.near_plane);
    const float r_min = static_cast<float>(r_min_px * w_min / px_per_world_at_w1);
    const float* first = chunk_radius.data() + c.offset;
    const int64_t count =
        params.cpu_culling
            ? std::partition_point(first, first + c.count, [&](float r) { return r >= r_min; }) -
                  first
            : c.count;
    if (count > 0) out.push_back({c.offset, count});
  }
  return out;
}

}  // namespace detail

std::vector<int64_t> level_counts_of(const PointHierarchy& points) {
  std::vector<int64_t> counts;
  for (int32_t l : points.level) {
    if (l < 0) continue;
    if (static_cast<size_t>(l) >= counts.size()) counts.resize(static_cast<size_t>(l) + 1, 0);
    ++counts[static_cast<size_t>(l)];
  }
  return counts;
}

float fade_from_level_counts(const std::vector<int64_t>& level_counts) {
  int top = -1;
  for (size_t l = 0; l < level_counts.size(); ++l)
    if (level_counts[l] > 0) top = static_cast<int>(l);
  if (top <= 0) return 4.0f;
  int64_t total = 0;
  for (int64_t c : level_counts) total += c;
  const double ratio = double(total) / double(level_counts[static_cast<size_t>(top)]);
  const double q = std::pow(ratio, 1.0 / top);
  return static_cast<float>(std::clamp(q, 2.0, 8.0));
}

}  // namespace stipple::preview
