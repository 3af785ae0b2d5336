// scene.glb: one buffer, one buffer view per uncompressed accessor and per Draco payload (4-byte
// aligned), written with nlohmann::json.
#include "scene/scene_glb.h"

#include <algorithm>
#include <cstring>
#include <limits>
#include <string>

#include <nlohmann/json.hpp>

#include "errors/errors.h"
#include "scene/gltf_draco.h"

namespace stipple {
namespace {

using nlohmann::json;

constexpr int kFloat = 5126, kUshort = 5123, kUint = 5125;
constexpr int kArrayBuffer = 34962, kElementArrayBuffer = 34963;
constexpr const char* kDracoExtension = "KHR_draco_mesh_compression";

class GlbBuilder {
 public:
  json doc = {{"asset", {{"version", "2.0"}}},
              {"accessors", json::array()},
              {"bufferViews", json::array()}};
  std::vector<uint8_t> bin;

  int accessor(const void* bytes, size_t size, int component, const char* type, size_t count,
               int target) {
    while (bin.size() % 4 != 0) bin.push_back(0);
    json view = {{"buffer", 0}, {"byteOffset", bin.size()}, {"byteLength", size}};
    if (target != 0) view["target"] = target;
    const auto* p = static_cast<const uint8_t*>(bytes);
    bin.insert(bin.end(), p, p + size);
    doc["bufferViews"].push_back(view);
    doc["accessors"].push_back({{"bufferView", doc["bufferViews"].size() - 1},
                                {"componentType", component},
                                {"count", count},
                                {"type", type}});
    return int(doc["accessors"].size()) - 1;
  }

  // A buffer view without target over `bytes` (a Draco payload); returns its index.
  int view(const std::vector<uint8_t>& bytes) {
    while (bin.size() % 4 != 0) bin.push_back(0);
    doc["bufferViews"].push_back(
        {{"buffer", 0}, {"byteOffset", bin.size()}, {"byteLength", bytes.size()}});
    bin.insert(bin.end(), bytes.begin(), bytes.end());
    return int(doc["bufferViews"].size()) - 1;
  }

  // An accessor without buffer view: its data is a Draco payload's.
  int decoded(int component, const char* type, size_t count) {
    doc["accessors"].push_back({{"componentType", component}, {"count", count}, {"type", type}});
    return int(doc["accessors"].size()) - 1;
  }

  // FLOAT accessor of `c` components; bounds when asked (POSITION and animation inputs).
  int floats(const std::vector<float>& v, size_t c, const char* type, int target, bool bounds) {
    const int a = accessor(v.data(), v.size() * 4, kFloat, type, v.size() / c, target);
    if (bounds && !v.empty()) {
      std::vector<float> lo(c, std::numeric_limits<float>::max()), hi(c, -lo[0]);
      for (size_t i = 0; i < v.size(); ++i) {
        lo[i % c] = std::min(lo[i % c], v[i]);
        hi[i % c] = std::max(hi[i % c], v[i]);
      }
      doc["accessors"][size_t(a)]["min"] = lo;
      doc["accessors"][size_t(a)]["max"] = hi;
    }
    return a;
  }

  std::vector<uint8_t> glb() const {
    json j = doc;
    std::vector<uint8_t> data = bin;
    while (data.size() % 4 != 0) data.push_back(0);
    j["buffers"] = json::array({json::object({{"byteLength", data.size()}})});
    std::string text = j.dump();
    while (text.size() % 4 != 0) text += ' ';
    std::vector<uint8_t> out;
    auto u32 = [&](size_t v) {
      for (int i = 0; i < 4; ++i) out.push_back(uint8_t(v >> (8 * i)));
    };
    u32(0x46546C67);
    u32(2);
    u32(12 + 8 + text.size() + 8 + data.size());
    u32(text.size());
    u32(0x4E4F534A);
    out.insert(out.end(), text.begin(), text.end());
    u32(data.size());
    u32(0x004E4942);
    out.insert(out.end(), data.begin(), data.end());
    return out;
  }
};

json node_json(const SceneNodes& n, size_t i) {
  json node = json::object();
  if (!n.name[i].empty()) node["name"] = n.name[i];
  if (n.has_matrix[i]) {
    node["matrix"] = n.matrix[i];
    return node;
  }
  node["translation"] = n.translation[i];
  node["rotation"] = n.rotation[i];
  node["scale"] = n.scale[i];
  return node;
}

json plain_primitive(const std::vector<float>& pos, const std::vector<uint32_t>& idx,
                     const std::vector<uint16_t>& joints, const std::vector<float>& weights,
                     GlbBuilder& b) {
  json attributes = {{"POSITION", b.floats(pos, 3, "VEC3", kArrayBuffer, true)}};
  if (!joints.empty()) {
    attributes["JOINTS_0"] =
        b.accessor(joints.data(), joints.size() * 2, kUshort, "VEC4", pos.size() / 3, kArrayBuffer);
    attributes["WEIGHTS_0"] = b.floats(weights, 4, "VEC4", kArrayBuffer, false);
  }
  return {{"attributes", attributes},
          {"indices", b.accessor(idx.data(), idx.size() * 4, kUint, "SCALAR", idx.size(),
                                 kElementArrayBuffer)}};
}

// KHR_draco_mesh_compression, sequential (vertex i and triangle f kept: `face` and the morph
// targets, which stay uncompressed, still line up); the accessors describe the decoded data.
json draco_primitive(const std::vector<float>& pos, const std::vector<uint32_t>& idx,
                     const std::vector<uint16_t>& joints, const std::vector<float>& weights,
                     const SceneGlbParams& params, GlbBuilder& b) {
  const size_t n = pos.size() / 3;
  DracoPrimitiveInput in;
  in.positions = {reinterpret_cast<const std::array<float, 3>*>(pos.data()), n};
  in.triangles = {reinterpret_cast<const std::array<uint32_t, 3>*>(idx.data()), idx.size() / 3};
  if (!joints.empty()) {
    in.joints = {reinterpret_cast<const std::array<uint16_t, 4>*>(joints.data()), n};
    in.weights = {reinterpret_cast<const std::array<float, 4>*>(weights.data()), n};
  }
  DracoPrimitiveParams dp;
  dp.position_bits = params.position_bits;
  const DracoPrimitiveResult r = encode_draco_primitive(in, dp);
  std::vector<float> lo(3, std::numeric_limits<float>::max()), hi(3, -lo[0]);
  for (const auto& q : r.positions)
    for (size_t e = 0; e < 3; ++e) lo[e] = std::min(lo[e], q[e]), hi[e] = std::max(hi[e], q[e]);
  const int p = b.decoded(kFloat, "VEC3", n);
  b.doc["accessors"][size_t(p)]["min"] = lo;
  b.doc["accessors"][size_t(p)]["max"] = hi;
  json attributes = {{"POSITION", p}};
  json ids = {{"POSITION", kDracoPositionId}};
  if (!joints.empty()) {
    attributes["JOINTS_0"] = b.decoded(kUshort, "VEC4", n);
    attributes["WEIGHTS_0"] = b.decoded(kFloat, "VEC4", n);
    ids["JOINTS_0"] = kDracoJointsId;
    ids["WEIGHTS_0"] = kDracoWeightsId;
  }
  json primitive = {{"attributes", attributes},
                    {"indices", b.decoded(kUint, "SCALAR", idx.size())}};
  primitive["extensions"][kDracoExtension] = {{"bufferView", b.view(r.bytes)}, {"attributes", ids}};
  return primitive;
}

// Mesh of object k from its kept triangles; unused vertices left out, order kept.
json object_mesh(const Scene& s, size_t k, const std::vector<uint32_t>& kept,
                 const SceneGlbParams& params, GlbBuilder& b) {
  const SceneObjects& o = s.objects;
  const uint32_t v0 = o.vertex_begin[k], nv = o.vertex_count[k], t0 = o.triangle_begin[k];
  std::vector<uint32_t> remap(nv, UINT32_MAX);
  for (uint32_t t : kept) {
    if (t >= o.triangle_count[k]) throw Internal("scene.glb: triangle out of range");
    for (uint32_t c : s.triangles[t0 + t]) remap[c - v0] = 0;
  }
  std::vector<uint32_t> used;
  for (uint32_t v = 0; v < nv; ++v)
    if (remap[v] == 0) remap[v] = uint32_t(used.size()), used.push_back(v);
  std::vector<float> pos;
  for (uint32_t v : used)
    pos.insert(pos.end(), s.positions[v0 + v].begin(), s.positions[v0 + v].end());
  std::vector<uint32_t> idx;
  for (uint32_t t : kept)
    for (uint32_t c : s.triangles[t0 + t]) idx.push_back(remap[c - v0]);
  std::vector<uint16_t> joints;
  std::vector<float> weights;
  for (uint32_t v : used)
    if (o.skin[k] >= 0) {
      joints.insert(joints.end(), s.joints[v0 + v].begin(), s.joints[v0 + v].end());
      weights.insert(weights.end(), s.weights[v0 + v].begin(), s.weights[v0 + v].end());
    }
  json primitive = params.draco ? draco_primitive(pos, idx, joints, weights, params, b)
                                : plain_primitive(pos, idx, joints, weights, b);
  json mesh = {{"name", o.name[k]}};
  if (o.morph_count[k] > 0) {
    json targets = json::array();
    for (uint32_t m = 0; m < o.morph_count[k]; ++m) {
      std::vector<float> d;
      for (uint32_t v : used) {
        const auto& dv = s.morph_deltas[o.morph_begin[k] + size_t(m) * nv + v];
        d.insert(d.end(), dv.begin(), dv.end());
      }
      targets.push_back({{"POSITION", b.floats(d, 3, "VEC3", kArrayBuffer, true)}});
    }
    primitive["targets"] = targets;
    mesh["weights"] =
        std::vector<float>(s.default_weights.begin() + o.weight_begin[k],
                           s.default_weights.begin() + o.weight_begin[k] + o.morph_count[k]);
  }
  mesh["primitives"] = json::array({primitive});
  return mesh;
}

json skin_json(const Scene& s, size_t i, GlbBuilder& b) {
  const SceneSkins& sk = s.skins;
  std::vector<float> ibm;
  for (uint32_t j = 0; j < sk.joint_count[i]; ++j)
    for (double x : sk.inverse_bind[sk.joint_begin[i] + j]) ibm.push_back(float(x));
  json skin = {
      {"joints", std::vector<int32_t>(sk.joints.begin() + sk.joint_begin[i],
                                      sk.joints.begin() + sk.joint_begin[i] + sk.joint_count[i])},
      {"inverseBindMatrices", b.floats(ibm, 16, "MAT4", 0, false)}};
  if (!sk.name[i].empty()) skin["name"] = sk.name[i];
  return skin;
}

const char* path_name(ChannelPath p) {
  switch (p) {
    case ChannelPath::Translation:
      return "translation";
    case ChannelPath::Rotation:
      return "rotation";
    case ChannelPath::Scale:
      return "scale";
    case ChannelPath::Weights:
      return "weights";
  }
  return "";
}

const char* interpolation_name(Interpolation i) {
  switch (i) {
    case Interpolation::Linear:
      return "LINEAR";
    case Interpolation::Step:
      return "STEP";
    case Interpolation::CubicSpline:
      return "CUBICSPLINE";
  }
  return "";
}

json clip_json(const Scene& s, size_t c, const std::vector<int>& node_targets, GlbBuilder& b) {
  const SceneChannels& ch = s.channels;
  json samplers = json::array(), channels = json::array();
  for (uint32_t i = s.clips.channel_begin[c];
       i < s.clips.channel_begin[c] + s.clips.channel_count[c]; ++i) {
    const bool weights = ch.path[i] == ChannelPath::Weights;
    if (weights && node_targets[size_t(ch.node[i])] != int(ch.width[i])) continue;
    const size_t per_key =
        ch.width[i] * (ch.interpolation[i] == Interpolation::CubicSpline ? 3 : 1);
    const std::vector<float> times(s.key_times.begin() + ch.key_begin[i],
                                   s.key_times.begin() + ch.key_begin[i] + ch.key_count[i]);
    const std::vector<float> values(
        s.key_values.begin() + ch.value_begin[i],
        s.key_values.begin() + ch.value_begin[i] + ch.key_count[i] * per_key);
    const size_t c_out = weights ? 1 : ch.width[i];
    const char* type = weights ? "SCALAR" : ch.width[i] == 4 ? "VEC4" : "VEC3";
    samplers.push_back({{"input", b.floats(times, 1, "SCALAR", 0, true)},
                        {"output", b.floats(values, c_out, type, 0, false)},
                        {"interpolation", interpolation_name(ch.interpolation[i])}});
    channels.push_back({{"sampler", samplers.size() - 1},
                        {"target", {{"node", ch.node[i]}, {"path", path_name(ch.path[i])}}}});
  }
  return {{"name", s.clips.name[c]}, {"samplers", samplers}, {"channels", channels}};
}

}  // namespace

SceneGlbResult build_scene_glb(const Scene& s, const std::vector<std::vector<uint32_t>>& kept,
                               const SceneGlbParams& params) {
  if (kept.size() != s.objects.size())
    throw Internal("scene.glb: one triangle list per object expected");
  GlbBuilder b;
  b.doc["asset"]["generator"] = params.generator;
  json nodes = json::array();
  for (size_t i = 0; i < s.nodes.size(); ++i) nodes.push_back(node_json(s.nodes, i));
  std::vector<int> node_targets(s.nodes.size(), -1);
  json meshes = json::array();
  for (size_t k = 0; k < s.objects.size(); ++k) {
    json& node = nodes[size_t(s.objects.node[k])];
    if (node.contains("mesh")) throw Internal("scene.glb: two objects on one node");
    meshes.push_back(object_mesh(s, k, kept[k], params, b));
    node["mesh"] = k;
    node["name"] = s.objects.name[k];
    if (s.objects.skin[k] >= 0) node["skin"] = s.objects.skin[k];
    node_targets[size_t(s.objects.node[k])] = int(s.objects.morph_count[k]);
  }
  std::vector<std::vector<size_t>> children(s.nodes.size());
  json roots = json::array();
  for (size_t i = 0; i < s.nodes.size(); ++i) {
    if (s.nodes.parent[i] < 0)
      roots.push_back(i);
    else
      children[size_t(s.nodes.parent[i])].push_back(i);
  }
  for (size_t i = 0; i < s.nodes.size(); ++i)
    if (!children[i].empty()) nodes[i]["children"] = children[i];
  b.doc["nodes"] = nodes;
  b.doc["meshes"] = meshes;
  if (params.draco) {
    b.doc["extensionsUsed"] = json::array({kDracoExtension});
    b.doc["extensionsRequired"] = json::array({kDracoExtension});
  }
  b.doc["scene"] = 0;
  b.doc["scenes"] = json::array({json::object({{"nodes", roots}})});
  if (s.skins.size() > 0) {
    json skins = json::array();
    for (size_t i = 0; i < s.skins.size(); ++i) skins.push_back(skin_json(s, i, b));
    b.doc["skins"] = skins;
  }
  if (s.clips.size() > 0) {
    json animations = json::array();
    for (size_t c = 0; c < s.clips.size(); ++c)
      animations.push_back(clip_json(s, c, node_targets, b));
    b.doc["animations"] = animations;
  }
  return {b.glb()};
}

}  // namespace stipple
