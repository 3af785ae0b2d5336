// The CPU reference of scene evaluation: sampling, node transforms, morphing, skinning, face
// normals and area stretch.
#include "scene/scene_eval.h"

#include <algorithm>
#include <cmath>

#include "errors/errors.h"

namespace stipple {
namespace {

using P3 = std::array<double, 3>;

// Cubic Hermite of glTF appendix C between keys k and k+1, per component.
void hermite(const float* v0, const float* v1, uint32_t width, double dt, double u, double* out) {
  const double u2 = u * u, u3 = u2 * u;
  const double h00 = 2 * u3 - 3 * u2 + 1, h10 = u3 - 2 * u2 + u, h01 = -2 * u3 + 3 * u2,
               h11 = u3 - u2;
  // Key layout: in-tangent, value, out-tangent, each `width` numbers.
  for (uint32_t i = 0; i < width; ++i)
    out[i] = h00 * v0[width + i] + h10 * dt * v0[2 * width + i] + h01 * v1[width + i] +
             h11 * dt * v1[i];
}

void local_matrices(const Scene& s, const PoseParams& params, std::vector<Mat4>& local,
                    std::vector<float>& weights) {
  const SceneNodes& n = s.nodes;
  std::vector<std::array<double, 3>> t = n.translation, sc = n.scale;
  std::vector<Quat> r = n.rotation;
  std::vector<uint8_t> animated(n.size(), 0);
  if (params.clip >= 0) {
    const size_t begin = s.clips.channel_begin[size_t(params.clip)];
    for (size_t c = begin; c < begin + s.clips.channel_count[size_t(params.clip)]; ++c) {
      const size_t node = size_t(s.channels.node[c]);
      double v[4] = {0, 0, 0, 1};
      switch (s.channels.path[c]) {
        case ChannelPath::Translation: sample_channel(s, c, params.time, v); t[node] = {v[0], v[1], v[2]}; break;
        case ChannelPath::Scale: sample_channel(s, c, params.time, v); sc[node] = {v[0], v[1], v[2]}; break;
        case ChannelPath::Rotation:
          sample_channel(s, c, params.time, v);
          r[node] = normalized_quat({v[0], v[1], v[2], v[3]});
          break;
        case ChannelPath::Weights: {
          std::vector<double> w(s.channels.width[c]);
          sample_channel(s, c, params.time, w.data());
          for (size_t o = 0; o < s.objects.size(); ++o)
            if (size_t(s.objects.node[o]) == node)
              for (size_t k = 0; k < w.size() && k < s.objects.morph_count[o]; ++k)
                weights[s.objects.weight_begin[o] + k] = float(w[k]);
          continue;
        }
      }
      animated[node] = 1;
    }
  }
  local.resize(n.size());
  for (size_t i = 0; i < n.size(); ++i)
    local[i] = (n.has_matrix[i] && !animated[i]) ? n.matrix[i] : compose_trs(t[i], r[i], sc[i]);
}

void pose_vertices(const Scene& s, ScenePose& pose) {
  const SceneObjects& o = s.objects;
  pose.positions.resize(s.positions.size());
  std::vector<Mat4> joint_matrix;
  for (size_t i = 0; i < o.size(); ++i) {
    const int skin = o.skin[i];
    if (skin >= 0) {
      const size_t jb = s.skins.joint_begin[size_t(skin)], jc = s.skins.joint_count[size_t(skin)];
      joint_matrix.resize(jc);
      for (size_t j = 0; j < jc; ++j)
        joint_matrix[j] = pose.node_world[size_t(s.skins.joints[jb + j])] * s.skins.inverse_bind[jb + j];
    }
    const Mat4& world = pose.node_world[size_t(o.node[i])];
    const size_t vb = o.vertex_begin[i], vc = o.vertex_count[i];
    for (size_t v = 0; v < vc; ++v) {
      const auto& r = s.positions[vb + v];
      P3 p = {r[0], r[1], r[2]};
      for (size_t k = 0; k < o.morph_count[i]; ++k) {
        const double w = pose.weights[o.weight_begin[i] + k];
        const auto& d = s.morph_deltas[o.morph_begin[i] + k * vc + v];
        for (int c = 0; c < 3; ++c) p[size_t(c)] += w * d[size_t(c)];
      }
      if (skin < 0) {
        pose.positions[vb + v] = transform_point(world, p);
        continue;
      }
      P3 q = {0, 0, 0};
      for (size_t c = 0; c < 4; ++c) {
        const double w = s.weights[vb + v][c];
        if (w == 0) continue;
        const P3 m = transform_point(joint_matrix[s.joints[vb + v][c]], p);
        for (size_t e = 0; e < 3; ++e) q[e] += w * m[e];
      }
      pose.positions[vb + v] = q;
    }
  }
}

// Twice the area vector of triangle t in `pos`.
P3 area_vector(const std::vector<P3>& pos, const std::array<uint32_t, 3>& t) {
  const P3 &a = pos[t[0]], &b = pos[t[1]], &c = pos[t[2]];
  const P3 u = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, v = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
  return {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
}

double length(const P3& n) { return std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]); }

}  // namespace

void sample_channel(const Scene& s, size_t c, double time, double* out) {
  const SceneChannels& ch = s.channels;
  const uint32_t width = ch.width[c], n = ch.key_count[c];
  const bool cubic = ch.interpolation[c] == Interpolation::CubicSpline;
  const size_t stride = size_t(width) * (cubic ? 3 : 1), value_at = cubic ? width : 0;
  const float* times = s.key_times.data() + ch.key_begin[c];
  const float* values = s.key_values.data() + ch.value_begin[c];
  // k: the last key at or before `time` (0 before the first key).
  const size_t k = size_t(std::max<ptrdiff_t>(0, std::upper_bound(times, times + n, time) - times - 1));
  const float* v0 = values + k * stride;
  if (k + 1 >= n || time <= times[0] || ch.interpolation[c] == Interpolation::Step) {
    for (uint32_t i = 0; i < width; ++i) out[i] = v0[value_at + i];
    return;
  }
  const float* v1 = v0 + stride;
  const double dt = double(times[k + 1]) - times[k], u = (time - times[k]) / dt;
  if (cubic) {
    hermite(v0, v1, width, dt, u, out);
  } else if (ch.path[c] == ChannelPath::Rotation) {
    const Quat q = slerp({v0[0], v0[1], v0[2], v0[3]}, {v1[0], v1[1], v1[2], v1[3]}, u);
    std::copy(q.begin(), q.end(), out);
  } else {
    for (uint32_t i = 0; i < width; ++i) out[i] = (1 - u) * v0[i] + u * v1[i];
  }
  if (ch.path[c] == ChannelPath::Rotation) {
    const Quat q = normalized_quat({out[0], out[1], out[2], out[3]});
    std::copy(q.begin(), q.end(), out);
  }
}

ScenePose evaluate_scene(const Scene& s, const PoseParams& params) {
  if (params.clip < -1 || params.clip >= int(s.clips.size()))
    throw InvalidInput("clip " + std::to_string(params.clip) + " does not exist");
  ScenePose pose;
  pose.weights = s.default_weights;
  std::vector<Mat4> local;
  local_matrices(s, params, local, pose.weights);
  pose.node_world.resize(s.nodes.size());
  for (int32_t i : s.nodes.order) {
    const int32_t p = s.nodes.parent[size_t(i)];
    pose.node_world[size_t(i)] = p < 0 ? local[size_t(i)] : pose.node_world[size_t(p)] * local[size_t(i)];
  }
  pose_vertices(s, pose);
  pose.face_normals.resize(s.triangles.size());
  pose.area_stretch.resize(s.triangles.size());
  for (size_t t = 0; t < s.triangles.size(); ++t) {
    const P3 n = area_vector(pose.positions, s.triangles[t]);
    const double len = length(n), rest = t < s.rest_area.size() ? s.rest_area[t] : 0.0;
    pose.face_normals[t] = len > 0 ? P3{n[0] / len, n[1] / len, n[2] / len} : P3{0, 0, 0};
    pose.area_stretch[t] = rest > 0 ? std::sqrt(0.5 * len / rest) : 1.0;
  }
  return pose;
}

void compute_rest_areas(Scene& s) {
  s.rest_area.clear();
  const ScenePose rest = evaluate_scene(s, {});
  s.rest_area.resize(s.triangles.size());
  for (size_t t = 0; t < s.triangles.size(); ++t)
    s.rest_area[t] = 0.5 * length(area_vector(rest.positions, s.triangles[t]));
}

int find_clip(const Scene& s, std::string_view name) {
  for (size_t i = 0; i < s.clips.size(); ++i)
    if (s.clips.name[i] == name) return int(i);
  std::string known;
  for (const auto& n : s.clips.name) known += (known.empty() ? "" : ", ") + n;
  throw InvalidInput("no clip named '" + std::string(name) + "' (known: " +
                     (known.empty() ? "none" : known) + ")");
}

}  // namespace stipple
