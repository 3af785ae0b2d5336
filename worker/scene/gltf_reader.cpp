// glTF 2.0 -> Scene: nodes, objects (triangle primitives, skins, morph targets), skins. The
// container checks live in gltf_container.cpp, accessor checks in gltf_accessors.cpp, animations
// in gltf_animation.cpp.
#include "scene/gltf_reader.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <numeric>

#include "scene/gltf_internal.h"
#include "scene/scene_eval.h"

namespace stipple {
namespace gltf_detail {

std::string unique_name(const std::string& base, std::unordered_set<std::string>& used) {
  std::string name = base;
  for (int k = 2; !used.insert(name).second; ++k) name = base + "_" + std::to_string(k);
  return name;
}

}  // namespace gltf_detail

namespace {

using namespace gltf_detail;
constexpr int kFloat = TINYGLTF_COMPONENT_TYPE_FLOAT;
constexpr int kUbyte = TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE;
constexpr int kUshort = TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT;
constexpr int kUint = TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT;

template <size_t N>
std::array<double, N> fixed(const std::vector<double>& v, std::array<double, N> fallback,
                            const char* what, int node, std::string_view name) {
  if (v.empty()) return fallback;
  if (v.size() != N)
    fail(name, "node " + std::to_string(node) + " has a " + what + " of " +
                   std::to_string(v.size()) + " numbers");
  std::array<double, N> out;
  for (size_t i = 0; i < N; ++i) {
    if (!std::isfinite(v[i]))
      fail(name, "node " + std::to_string(node) + " has a non-finite " + what);
    out[i] = v[i];
  }
  return out;
}

// Parents from the children lists; refuses two parents and cycles; orders parents first.
void read_nodes(const tinygltf::Model& m, std::string_view name, SceneNodes& nodes) {
  const size_t n = m.nodes.size();
  nodes.parent.assign(n, -1);
  for (size_t i = 0; i < n; ++i) {
    const tinygltf::Node& node = m.nodes[i];
    for (int c : node.children) {
      if (c < 0 || size_t(c) >= n)
        fail(name, "node " + std::to_string(i) + " has child " + std::to_string(c) +
                       ", which does not exist");
      if (nodes.parent[size_t(c)] != -1 || size_t(c) == i)
        fail(name,
             "node " + std::to_string(c) + " has two parents or is its own ancestor (node cycle)");
      nodes.parent[size_t(c)] = int32_t(i);
    }
    const int idx = int(i);
    nodes.name.push_back(node.name);
    nodes.translation.push_back(fixed<3>(node.translation, {0, 0, 0}, "translation", idx, name));
    nodes.rotation.push_back(
        normalized_quat(fixed<4>(node.rotation, {0, 0, 0, 1}, "rotation", idx, name)));
    nodes.scale.push_back(fixed<3>(node.scale, {1, 1, 1}, "scale", idx, name));
    nodes.has_matrix.push_back(node.matrix.empty() ? 0 : 1);
    nodes.matrix.push_back(fixed<16>(node.matrix, identity_mat4(), "matrix", idx, name));
  }
  // Breadth first from the roots: a node on a cycle has a parent yet no root above it.
  std::vector<std::vector<int32_t>> children(n);
  for (size_t i = 0; i < n; ++i)
    if (nodes.parent[i] >= 0) children[size_t(nodes.parent[i])].push_back(int32_t(i));
  for (size_t i = 0; i < n; ++i)
    if (nodes.parent[i] < 0) nodes.order.push_back(int32_t(i));
  for (size_t k = 0; k < nodes.order.size(); ++k)
    for (int32_t c : children[size_t(nodes.order[k])]) nodes.order.push_back(c);
  if (nodes.order.size() != n) {
    std::vector<uint8_t> seen(n, 0);
    for (int32_t i : nodes.order) seen[size_t(i)] = 1;
    const size_t k = size_t(std::find(seen.begin(), seen.end(), 0) - seen.begin());
    fail(name, "node cycle through node " + std::to_string(k));
  }
}

// Triangle list of one primitive by its mode, as glTF numbers triangles of strips and fans.
std::vector<std::array<uint32_t, 3>> primitive_triangles(const std::vector<uint32_t>& idx,
                                                         int mode) {
  std::vector<std::array<uint32_t, 3>> t;
  const size_t n = idx.size();
  if (mode == TINYGLTF_MODE_TRIANGLES) {
    for (size_t i = 0; i + 2 < n; i += 3) t.push_back({idx[i], idx[i + 1], idx[i + 2]});
  } else if (mode == TINYGLTF_MODE_TRIANGLE_STRIP) {
    for (size_t i = 0; i + 2 < n; ++i)
      t.push_back({idx[i], idx[i + 1 + i % 2], idx[i + 2 - i % 2]});
  } else {  // TRIANGLE_FAN
    for (size_t i = 0; i + 2 < n; ++i) t.push_back({idx[i + 1], idx[i + 2], idx[0]});
  }
  return t;
}

int attribute(const tinygltf::Primitive& p, const char* key) {
  auto it = p.attributes.find(key);
  return it == p.attributes.end() ? -1 : it->second;
}

struct ObjectBuilder {
  const tinygltf::Model& m;
  std::string_view name;
  const GltfReadParams& params;
  Scene& s;
  SceneReadStats& stats;
  ColourReader* colour;                                   // null: colour is not read
  std::vector<std::vector<std::array<float, 3>>> deltas;  // per morph target, object vertices

  void add_primitive(const tinygltf::Primitive& p, uint32_t index, int mesh, int skin);
  void add_skin_attributes(const tinygltf::Primitive& p, size_t n, int skin, const std::string& at);
};

void ObjectBuilder::add_skin_attributes(const tinygltf::Primitive& p, size_t n, int skin,
                                        const std::string& at) {
  if (m.skins.empty()) return;
  if (skin < 0) {
    s.joints.resize(s.joints.size() + n, {0, 0, 0, 0});
    s.weights.resize(s.weights.size() + n, {1, 0, 0, 0});
    return;
  }
  const int ja = attribute(p, "JOINTS_0"), wa = attribute(p, "WEIGHTS_0");
  if (ja < 0 || wa < 0) fail(name, at + " is skinned but lacks JOINTS_0 or WEIGHTS_0");
  const auto j = read_uints(m, ja, {"JOINTS_0", 4, {kUbyte, kUshort}}, name);
  const auto w = read_floats(m, wa, {"WEIGHTS_0", 4, {kFloat, kUbyte, kUshort}}, name);
  if (j.size() != 4 * n || w.size() != 4 * n)
    fail(name, at + ": JOINTS_0 / WEIGHTS_0 counts differ from POSITION");
  const uint32_t joint_count = s.skins.joint_count[size_t(skin)];
  for (size_t v = 0; v < n; ++v) {
    std::array<uint16_t, 4> jv;
    for (size_t c = 0; c < 4; ++c) {
      if (j[4 * v + c] >= joint_count)
        fail(name, at + ": JOINTS_0 names joint " + std::to_string(j[4 * v + c]) + " of skin " +
                       std::to_string(skin) + ", which has " + std::to_string(joint_count));
      jv[c] = uint16_t(j[4 * v + c]);
    }
    s.joints.push_back(jv);
    s.weights.push_back({w[4 * v], w[4 * v + 1], w[4 * v + 2], w[4 * v + 3]});
  }
}

void ObjectBuilder::add_primitive(const tinygltf::Primitive& p, uint32_t index, int mesh,
                                  int skin) {
  const std::string at = "mesh " + std::to_string(mesh) + " primitive " + std::to_string(index);
  const int pa = attribute(p, "POSITION");
  if (pa < 0) fail(name, at + " has no POSITION");
  const auto pos = read_floats(m, pa, {"POSITION", 3, {kFloat}}, name);
  const size_t n = pos.size() / 3, base = s.positions.size();
  if (base + n > std::numeric_limits<uint32_t>::max()) fail(name, "too many vertices");
  std::vector<uint32_t> idx(n);
  if (p.indices >= 0)
    idx = read_uints(m, p.indices, {"indices", 1, {kUbyte, kUshort, kUint}}, name);
  else
    std::iota(idx.begin(), idx.end(), 0u);
  for (uint32_t i : idx)
    if (i >= n)
      fail(name, at + " has index " + std::to_string(i) + " of " + std::to_string(n) + " vertices");
  auto tris = primitive_triangles(idx, p.mode);
  const size_t triangles_before = s.triangles.size();
  size_t kept = 0;
  for (uint32_t k = 0; k < tris.size(); ++k) {
    const auto& t = tris[k];
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) {
      ++stats.degenerate_dropped;
      continue;
    }
    s.triangles.push_back({uint32_t(base + t[0]), uint32_t(base + t[1]), uint32_t(base + t[2])});
    s.source_primitive.push_back(index);
    s.source_triangle.push_back(k);
    tris[kept++] = t;
  }
  tris.resize(kept);
  if (colour) colour->add_primitive(p, at, n, tris, triangles_before, s.colour);
  if (s.triangles.size() > params.max_triangles)
    fail(name, "more than " + std::to_string(params.max_triangles) + " triangles");
  for (size_t v = 0; v < n; ++v)
    s.positions.push_back({pos[3 * v], pos[3 * v + 1], pos[3 * v + 2]});
  add_skin_attributes(p, n, skin, at);
  if (p.targets.size() != deltas.size())
    fail(name, at + " has " + std::to_string(p.targets.size()) +
                   " morph targets, unlike the mesh's first primitive");
  for (size_t k = 0; k < deltas.size(); ++k) {
    auto it = p.targets[k].find("POSITION");
    std::vector<float> d(3 * n, 0.0f);
    if (it != p.targets[k].end())
      d = read_floats(m, it->second, {"morph POSITION", 3, {kFloat}}, name);
    if (d.size() != 3 * n)
      fail(name, at + ": morph target " + std::to_string(k) + " count differs from POSITION");
    for (size_t v = 0; v < n; ++v) deltas[k].push_back({d[3 * v], d[3 * v + 1], d[3 * v + 2]});
  }
  ++stats.primitives_read;
}

// The object of node `ni`, if its mesh has triangles; names it.
void add_object(const tinygltf::Model& m, int ni, std::string_view name,
                const GltfReadParams& params, Scene& s, SceneReadStats& stats,
                std::unordered_set<std::string>& names, ColourReader* colour) {
  const tinygltf::Node& node = m.nodes[size_t(ni)];
  if (node.mesh < 0) return;
  if (size_t(node.mesh) >= m.meshes.size())
    fail(name, "node " + std::to_string(ni) + " names a missing mesh");
  if (node.skin >= int(s.skins.size()))
    fail(name, "node " + std::to_string(ni) + " names a missing skin");
  const tinygltf::Mesh& mesh = m.meshes[size_t(node.mesh)];
  const size_t v0 = s.positions.size(), t0 = s.triangles.size();
  ObjectBuilder b{m, name, params, s, stats, colour, {}};
  b.deltas.resize(mesh.primitives.empty() ? 0 : mesh.primitives[0].targets.size());
  for (size_t p = 0; p < mesh.primitives.size(); ++p) {
    const int mode = mesh.primitives[p].mode;
    if (mode == TINYGLTF_MODE_POINTS)
      ++stats.point_primitives_skipped;
    else if (mode >= TINYGLTF_MODE_LINE && mode <= TINYGLTF_MODE_LINE_STRIP)
      ++stats.line_primitives_skipped;
    else if (mode >= TINYGLTF_MODE_TRIANGLES && mode <= TINYGLTF_MODE_TRIANGLE_FAN)
      b.add_primitive(mesh.primitives[p], uint32_t(p), node.mesh, node.skin);
    else
      fail(name, "mesh " + std::to_string(node.mesh) + " primitive " + std::to_string(p) +
                     " has mode " + std::to_string(mode));
  }
  if (s.triangles.size() == t0) {  // only index-degenerate triangles: no object, no vertices
    s.positions.resize(v0);
    s.joints.resize(std::min(s.joints.size(), v0));
    s.weights.resize(std::min(s.weights.size(), v0));
    return;
  }
  SceneObjects& o = s.objects;
  const std::string base = !node.name.empty()   ? node.name
                           : !mesh.name.empty() ? mesh.name
                                                : "object" + std::to_string(ni);
  o.name.push_back(unique_name(base, names));
  o.node.push_back(ni);
  o.skin.push_back(node.skin);
  o.vertex_begin.push_back(uint32_t(v0));
  o.vertex_count.push_back(uint32_t(s.positions.size() - v0));
  o.triangle_begin.push_back(uint32_t(t0));
  o.triangle_count.push_back(uint32_t(s.triangles.size() - t0));
  o.morph_begin.push_back(uint32_t(s.morph_deltas.size()));
  o.morph_count.push_back(uint32_t(b.deltas.size()));
  o.weight_begin.push_back(uint32_t(s.default_weights.size()));
  for (const auto& d : b.deltas) s.morph_deltas.insert(s.morph_deltas.end(), d.begin(), d.end());
  const std::vector<double>& w = !node.weights.empty() ? node.weights : mesh.weights;
  if (!w.empty() && w.size() != b.deltas.size())
    fail(name, "node " + std::to_string(ni) + " has " + std::to_string(w.size()) +
                   " morph weights for " + std::to_string(b.deltas.size()) + " targets");
  for (size_t k = 0; k < b.deltas.size(); ++k)
    s.default_weights.push_back(w.empty() ? 0.0f : float(w[k]));
}

void read_skins(const tinygltf::Model& m, std::string_view name, SceneSkins& skins) {
  for (size_t i = 0; i < m.skins.size(); ++i) {
    const tinygltf::Skin& sk = m.skins[i];
    const std::string at = "skin " + std::to_string(i);
    if (sk.joints.empty() || sk.joints.size() > 65536)
      fail(name, at + " has " + std::to_string(sk.joints.size()) + " joints");
    skins.name.push_back(sk.name);
    skins.joint_begin.push_back(uint32_t(skins.joints.size()));
    skins.joint_count.push_back(uint32_t(sk.joints.size()));
    for (int j : sk.joints) {
      if (j < 0 || size_t(j) >= m.nodes.size())
        fail(name, at + " names joint node " + std::to_string(j) + ", which does not exist");
      skins.joints.push_back(j);
    }
    if (sk.inverseBindMatrices < 0) {
      skins.inverse_bind.resize(skins.joints.size(), identity_mat4());
      continue;
    }
    const auto f =
        read_floats(m, sk.inverseBindMatrices, {"inverseBindMatrices", 16, {kFloat}}, name);
    if (f.size() != 16 * sk.joints.size())
      fail(name, at + " has inverse bind matrices for another joint count");
    for (size_t j = 0; j < sk.joints.size(); ++j) {
      Mat4 mat;
      for (size_t e = 0; e < 16; ++e) mat[e] = f[16 * j + e];
      skins.inverse_bind.push_back(mat);
    }
  }
}

// Elements accessor `a` can hold at most: its count, bounded by its buffer view (the exact
// checks, with their own messages, come when it is read).
uint64_t bounded_count(const tinygltf::Model& m, int a) {
  if (a < 0 || size_t(a) >= m.accessors.size()) return 0;
  const tinygltf::Accessor& acc = m.accessors[size_t(a)];
  if (acc.bufferView < 0 || size_t(acc.bufferView) >= m.bufferViews.size()) return 0;
  return std::min<uint64_t>(acc.count, m.bufferViews[size_t(acc.bufferView)].byteLength);
}

// Whether primitive p has base colour (a non-white factor, a texture or COLOR_0).
bool coloured(const tinygltf::Model& m, const tinygltf::Primitive& p) {
  if (p.attributes.count("COLOR_0")) return true;
  if (p.material < 0 || size_t(p.material) >= m.materials.size()) return false;
  const auto& pbr = m.materials[size_t(p.material)].pbrMetallicRoughness;
  return pbr.baseColorTexture.index >= 0 ||
         std::any_of(
             pbr.baseColorFactor.begin(),
             pbr.baseColorFactor.begin() + long(std::min<size_t>(3, pbr.baseColorFactor.size())),
             [](double f) { return f != 1.0; });
}

// What the Scene will hold for this file, in bytes, counted before anything is copied: glTF lets
// many nodes share a mesh and many targets or channels share an accessor, so a small file could
// otherwise ask for terabytes of copies.
// In double: counts times shares may exceed 64 bits.
double projected_bytes(const tinygltf::Model& m, const std::vector<uint8_t>& in_scene) {
  double bytes = 0;
  for (size_t ni = 0; ni < m.nodes.size(); ++ni) {
    const int mesh = m.nodes[ni].mesh;
    if (!in_scene[ni] || mesh < 0 || size_t(mesh) >= m.meshes.size()) continue;
    for (const tinygltf::Primitive& p : m.meshes[size_t(mesh)].primitives) {
      auto it = p.attributes.find("POSITION");
      const double nv = it == p.attributes.end() ? 0 : double(bounded_count(m, it->second));
      const double nt = p.indices >= 0 ? double(bounded_count(m, p.indices)) : nv;
      // positions, joints and weights, morph deltas; triangles with their two source numbers;
      // with colour, per corner its RGB and texture coordinates and per triangle its texture
      bytes +=
          nv * (12 + 32 + 12 * double(p.targets.size())) + nt * (20 + (coloured(m, p) ? 22 : 0));
    }
  }
  for (const tinygltf::Animation& a : m.animations)
    for (const tinygltf::AnimationChannel& c : a.channels) {
      if (c.sampler < 0 || size_t(c.sampler) >= a.samplers.size()) continue;
      const tinygltf::AnimationSampler& sm = a.samplers[size_t(c.sampler)];
      bytes += 4 * double(bounded_count(m, sm.input)) + 16 * double(bounded_count(m, sm.output));
    }
  return bytes;
}

SceneReadResult convert(const tinygltf::Model& m, std::string_view name,
                        const GltfReadParams& params, uint64_t input_bytes, SceneReadStats stats) {
  SceneReadResult r;
  r.stats = stats;
  Scene& s = r.scene;
  read_nodes(m, name, s.nodes);
  read_skins(m, name, s.skins);
  if (m.scenes.empty()) fail(name, "has no scene");
  const int si = m.defaultScene >= 0 ? m.defaultScene : 0;
  if (size_t(si) >= m.scenes.size())
    fail(name, "default scene " + std::to_string(si) + " does not exist");
  std::vector<uint8_t> in_scene(m.nodes.size(), 0);
  for (int root : m.scenes[size_t(si)].nodes) {
    if (root < 0 || size_t(root) >= m.nodes.size() || s.nodes.parent[size_t(root)] != -1)
      fail(name, "scene " + std::to_string(si) + " names node " + std::to_string(root) +
                     ", not a root node");
    in_scene[size_t(root)] = 1;
  }
  for (int32_t ni : s.nodes.order)  // parents first: children inherit membership
    if (s.nodes.parent[size_t(ni)] >= 0)
      in_scene[size_t(ni)] = in_scene[size_t(s.nodes.parent[size_t(ni)])];
  const double limit = double(input_bytes) * double(params.max_bytes_per_input_byte) + (16 << 20);
  if (projected_bytes(m, in_scene) > limit)  // before anything is copied
    fail(name,
         "expands to more scene data than its size allows (shared meshes, targets or "
         "accessors repeated too often)");
  std::unordered_set<std::string> names;
  ColourReader colour(m, name, params);
  for (int32_t ni : s.nodes.order)
    if (in_scene[size_t(ni)])
      add_object(m, ni, name, params, s, r.stats, names, params.read_colour ? &colour : nullptr);
  if (s.objects.size() == 0) fail(name, "the default scene has no triangles");
  r.stats.images_used = colour.images_used();
  r.stats.images_ignored -= colour.images_used();
  read_animations(m, name, s);
  compute_rest_areas(s);
  return r;
}

}  // namespace

SceneReadResult read_gltf_from_bytes(std::span<const uint8_t> bytes, std::string_view name,
                                     const GltfReadParams& params) {
  SceneReadStats stats;
  tinygltf::Model model = load_model(bytes, name, params, stats);
  uint64_t external = 0;  // buffer files beside a .gltf count as input like its own bytes
  for (const tinygltf::Buffer& b : model.buffers)
    if (!b.uri.empty() && b.uri.rfind("data:", 0) != 0) external += b.data.size();
  const uint64_t decoded = expand_draco_primitives(model, name, params);
  return convert(model, name, params, bytes.size() + external + decoded, stats);
}

SceneReadResult read_gltf(const std::filesystem::path& path, const GltfReadParams& params) {
  const std::string name = path.string();
  std::string ext = path.extension().string();
  for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
  if (ext != ".gltf" && ext != ".glb") throw Unsupported(name + ": not a .gltf or .glb file");
  std::error_code ec;
  const uint64_t size = std::filesystem::file_size(path, ec);
  if (ec) gltf_detail::fail(name, "cannot be read (" + ec.message() + ")");
  if (size > params.max_file_bytes)
    gltf_detail::fail(name, "file of " + std::to_string(size) + " bytes exceeds the limit of " +
                                std::to_string(params.max_file_bytes));
  std::ifstream in(path, std::ios::binary);
  std::vector<uint8_t> bytes(size);
  if (!in.read(reinterpret_cast<char*>(bytes.data()), std::streamsize(size)))
    gltf_detail::fail(name, "cannot be read");
  if (!params.asset_dir.empty()) return read_gltf_from_bytes(bytes, name, params);
  GltfReadParams beside = params;  // external images resolve in the file's own folder
  beside.asset_dir = path.parent_path().empty() ? std::filesystem::path(".") : path.parent_path();
  return read_gltf_from_bytes(bytes, name, beside);
}

}  // namespace stipple
