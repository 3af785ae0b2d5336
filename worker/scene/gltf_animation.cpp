// glTF animations -> Scene clips: every channel's keys checked (times finite, increasing; output
// counts matching the interpolation and the target) and stored flat.
#include <cmath>

#include "scene/gltf_internal.h"

namespace stipple::gltf_detail {
namespace {

constexpr int kFloat = TINYGLTF_COMPONENT_TYPE_FLOAT;
constexpr int kByte = TINYGLTF_COMPONENT_TYPE_BYTE;
constexpr int kUbyte = TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE;
constexpr int kShort = TINYGLTF_COMPONENT_TYPE_SHORT;
constexpr int kUshort = TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT;

// Morph target count of the object placed by `node`; 0 when it has none.
uint32_t node_targets(const Scene& s, int node) {
  for (size_t o = 0; o < s.objects.size(); ++o)
    if (s.objects.node[o] == node) return s.objects.morph_count[o];
  return 0;
}

Interpolation interpolation_of(const std::string& text, const std::string& at, std::string_view name) {
  if (text == "LINEAR" || text.empty()) return Interpolation::Linear;
  if (text == "STEP") return Interpolation::Step;
  if (text == "CUBICSPLINE") return Interpolation::CubicSpline;
  fail(name, at + " has the unknown interpolation '" + text.substr(0, 40) + "'");
}

// One channel into scene.channels; returns its last key time.
double add_channel(const tinygltf::Model& m, const tinygltf::Animation& a, const tinygltf::AnimationChannel& c,
                   const std::string& at, std::string_view name, Scene& s) {
  ChannelPath path;
  AccessorUse out_use{"animation output", 0, {kFloat}};
  uint32_t width = 3;
  if (c.target_path == "translation" || c.target_path == "scale") {
    path = c.target_path == "scale" ? ChannelPath::Scale : ChannelPath::Translation;
    out_use.components = 3;
  } else if (c.target_path == "rotation") {
    path = ChannelPath::Rotation;
    out_use = {"animation output", 4, {kFloat, kByte, kUbyte, kShort, kUshort}};
    width = 4;
  } else if (c.target_path == "weights") {
    path = ChannelPath::Weights;
    out_use = {"animation output", 1, {kFloat, kByte, kUbyte, kShort, kUshort}};
    width = node_targets(s, c.target_node);
    if (width == 0) fail(name, at + " animates the weights of a node without morph targets");
  } else {
    fail(name, at + " animates the unknown path '" + c.target_path.substr(0, 40) + "'");
  }
  if (path != ChannelPath::Weights && s.nodes.has_matrix[size_t(c.target_node)])
    fail(name, at + " animates node " + std::to_string(c.target_node) + ", which has a matrix");
  if (c.sampler < 0 || size_t(c.sampler) >= a.samplers.size()) fail(name, at + " names a missing sampler");
  const tinygltf::AnimationSampler& sm = a.samplers[size_t(c.sampler)];
  const Interpolation interp = interpolation_of(sm.interpolation, at, name);
  const auto times = read_floats(m, sm.input, {"animation input", 1, {kFloat}}, name);
  for (size_t k = 0; k < times.size(); ++k)
    if (times[k] < 0 || (k > 0 && !(times[k] > times[k - 1])))
      fail(name, at + " has key times that are negative or not increasing");
  const auto values = read_floats(m, sm.output, out_use, name);
  const size_t per_key = size_t(width) * (interp == Interpolation::CubicSpline ? 3 : 1);
  if (values.size() != times.size() * per_key)
    fail(name, at + " has " + std::to_string(values.size()) + " output numbers for " +
                   std::to_string(times.size()) + " keys");
  if (interp == Interpolation::CubicSpline && times.size() < 2)
    fail(name, at + " is CUBICSPLINE with fewer than two keys");
  SceneChannels& ch = s.channels;
  ch.node.push_back(c.target_node);
  ch.path.push_back(path);
  ch.interpolation.push_back(interp);
  ch.key_begin.push_back(uint32_t(s.key_times.size()));
  ch.key_count.push_back(uint32_t(times.size()));
  ch.value_begin.push_back(uint32_t(s.key_values.size()));
  ch.width.push_back(width);
  s.key_times.insert(s.key_times.end(), times.begin(), times.end());
  s.key_values.insert(s.key_values.end(), values.begin(), values.end());
  return times.back();
}

}  // namespace

void read_animations(const tinygltf::Model& m, std::string_view name, Scene& s) {
  std::unordered_set<std::string> names;
  for (size_t i = 0; i < m.animations.size(); ++i) {
    const tinygltf::Animation& a = m.animations[i];
    const size_t first = s.channels.size();
    double duration = 0;
    for (size_t k = 0; k < a.channels.size(); ++k) {
      const tinygltf::AnimationChannel& c = a.channels[k];
      const std::string at = "animation " + std::to_string(i) + " channel " + std::to_string(k);
      if (c.target_node < 0) continue;  // no node: an extension's target, not ours
      if (size_t(c.target_node) >= m.nodes.size()) fail(name, at + " targets a missing node");
      duration = std::max(duration, add_channel(m, a, c, at, name, s));
    }
    s.clips.name.push_back(unique_name(a.name.empty() ? "clip" + std::to_string(i) : a.name, names));
    s.clips.duration.push_back(duration);
    s.clips.channel_begin.push_back(uint32_t(first));
    s.clips.channel_count.push_back(uint32_t(s.channels.size() - first));
  }
}

}  // namespace stipple::gltf_detail
