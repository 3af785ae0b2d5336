#include "gltf_test_scenes.h"

#include <algorithm>
#include <cmath>

#include "mesh_generators.h"

namespace stipple::test {
namespace {

using nlohmann::json;

TriangleMesh cylinder() {
  TriangleMesh m;
  const int s = kCylinderSegments;
  for (int i = 0; i < kCylinderRings; ++i)
    for (int j = 0; j < s; ++j) {
      const double a = 2 * M_PI * j / s;
      m.positions.push_back({float(0.2 * std::cos(a)), float(i * 0.1), float(0.2 * std::sin(a))});
    }
  // Counter-clockwise seen from outside: (ring i, j), (ring i+1, j), (ring i, j+1).
  for (uint32_t i = 0; i + 1 < uint32_t(kCylinderRings); ++i)
    for (uint32_t j = 0; j < uint32_t(s); ++j) {
      const uint32_t a = i * s + j, b = (i + 1) * s + j, c = i * s + (j + 1) % s,
                     d = (i + 1) * s + (j + 1) % s;
      m.triangles.push_back({a, b, c});
      m.triangles.push_back({c, b, d});
    }
  return m;
}

// A mesh with one morph target moving every vertex by `push` times its position.
int pulsing_mesh(GltfDoc& doc, const TriangleMesh& m, const std::string& name, float push) {
  std::vector<float> delta;
  for (const auto& p : m.positions)
    for (float c : p) delta.push_back(push * c);
  const int target = doc.add_floats(delta, "VEC3", kArrayBuffer, true);
  const int mesh = doc.add_triangle_mesh(m, name);
  doc.json["meshes"][size_t(mesh)]["primitives"][0]["targets"] = json::array({{{"POSITION", target}}});
  doc.json["meshes"][size_t(mesh)]["weights"] = {0.0};
  return mesh;
}

TriangleMesh scaled(TriangleMesh m, float s) {
  for (auto& p : m.positions)
    for (float& c : p) c *= s;
  return m;
}

}  // namespace

GltfDoc make_bending_cylinder() {
  GltfDoc doc;
  const TriangleMesh m = cylinder();
  std::vector<uint8_t> joints;
  std::vector<float> weights;
  for (const auto& p : m.positions) {
    // Unused joint slots are 0 with weight 0, as the validator asks.
    const float w1 = std::clamp((p[1] - 0.8f) / 0.4f, 0.0f, 1.0f);
    const bool blend = w1 > 0 && w1 < 1;
    joints.insert(joints.end(), {uint8_t(w1 >= 1 ? 1 : 0), uint8_t(blend ? 1 : 0), 0, 0});
    weights.insert(weights.end(), {blend ? 1 - w1 : 1.0f, blend ? w1 : 0.0f, 0, 0});
  }
  const int ja = doc.add_accessor(joints.data(), joints.size(), kGlUbyte, "VEC4", m.positions.size(),
                                  kArrayBuffer);
  const int wa = doc.add_floats(weights, "VEC4", kArrayBuffer, false);
  const int mesh = doc.add_triangle_mesh(m, "tube", {{"JOINTS_0", ja}, {"WEIGHTS_0", wa}});
  const int body = doc.add_node({{"name", "cylinder"}, {"mesh", mesh}, {"skin", 0}});
  const int upper = doc.add_node({{"name", "upper"}, {"translation", {0.0, 1.0, 0.0}}});
  const int root = doc.add_node({{"name", "root"}, {"children", {upper}}});
  // Inverse bind matrices: the joints' world transforms at rest are I and translate(0, 1, 0).
  std::vector<float> ibm = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1,
                            1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, -1, 0, 1};
  const int ib = doc.add_floats(ibm, "MAT4", 0, false);
  doc.json["skins"] = json::array({{{"name", "spine"}, {"joints", {root, upper}},
                                    {"inverseBindMatrices", ib}, {"skeleton", root}}});
  const float h = float(std::sqrt(0.5));
  json bend = {{"name", "bend"}};
  doc.add_channel(bend, upper, "rotation", {0, 1}, {0, 0, 0, 1, 0, 0, h, h}, "LINEAR", "VEC4");
  doc.json["animations"] = json::array({bend});
  doc.set_scene_roots({body, root});
  return doc;
}

GltfDoc make_heartbeat() {
  GltfDoc doc;
  const int shell_mesh = pulsing_mesh(doc, make_icosphere(3), "shell_mesh", 0.15f);
  const int heart_mesh = pulsing_mesh(doc, scaled(make_icosphere(2), 0.5f), "heart_mesh", 0.4f);
  const int shell = doc.add_node({{"name", "shell"}, {"mesh", shell_mesh}});
  const int heart = doc.add_node({{"name", "heart"}, {"mesh", heart_mesh}});
  json beat = {{"name", "beat"}};
  doc.add_channel(beat, heart, "weights", {0, 0.3f, 0.6f}, {0, 1, 0}, "LINEAR", "SCALAR");
  doc.add_channel(beat, shell, "weights", {0, 0.5f, 1}, {0, 1, 0}, "LINEAR", "SCALAR");
  doc.json["animations"] = json::array({beat});
  doc.set_scene_roots({shell, heart});
  return doc;
}

GltfDoc make_inflating_sphere() {
  GltfDoc doc;
  const int mesh = pulsing_mesh(doc, make_icosphere(3), "ball_mesh", 0.5f);
  const int ball = doc.add_node({{"name", "ball"}, {"mesh", mesh}});
  json inflate = {{"name", "inflate"}};
  doc.add_channel(inflate, ball, "weights", {0, 1}, {0, 1}, "LINEAR", "SCALAR");
  doc.json["animations"] = json::array({inflate});
  doc.set_scene_roots({ball});
  return doc;
}

GltfDoc make_static_three() {
  GltfDoc doc;
  const int cube = doc.add_triangle_mesh(make_cube(2), "cube");
  const int ball = doc.add_triangle_mesh(make_icosphere(1), "ball");
  const int a = doc.add_node({{"name", "box"}, {"mesh", cube}, {"translation", {-3.0, 0.0, 0.0}}});
  const int b = doc.add_node({{"name", "box"}, {"mesh", cube}});
  const int c = doc.add_node({{"mesh", ball}, {"scale", {2.0, 2.0, 2.0}}});
  const int group = doc.add_node({{"name", "group"}, {"translation", {3.0, 0.0, 0.0}}, {"children", {c}}});
  std::vector<float> pts = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  const int pa = doc.add_floats(pts, "VEC3", kArrayBuffer, true);
  const int wire_mesh = doc.add_mesh(
      {{"name", "wire"},
       {"primitives", json::array({{{"attributes", {{"POSITION", pa}}}, {"mode", 0}},
                                   {{"attributes", {{"POSITION", pa}}}, {"mode", 3}}})}});
  const int wire = doc.add_node({{"name", "wire"}, {"mesh", wire_mesh}});
  doc.set_scene_roots({a, b, group, wire});
  return doc;
}

GltfDoc make_keyed_triangle() {
  GltfDoc doc;
  TriangleMesh tri;
  tri.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  tri.triangles = {{0, 1, 2}};
  const int mover = doc.add_node({{"name", "mover"}, {"mesh", doc.add_triangle_mesh(tri, "tri")}});
  const std::vector<float> times = {0, 1, 3}, values = {0, 0, 0, 1, 0, 0, 1, 2, 0};
  json linear = {{"name", "linear"}}, step = {{"name", "step"}}, cubic = {{"name", "cubic"}};
  doc.add_channel(linear, mover, "translation", times, values, "LINEAR", "VEC3");
  doc.add_channel(step, mover, "translation", times, values, "STEP", "VEC3");
  // Per key: in-tangent, value, out-tangent.
  doc.add_channel(cubic, mover, "translation", times,
                  {0, 0, 0, 0, 0, 0, 2, 0, 0,  1, 1, 0, 1, 0, 0, 0, 1, 0,  0, 0, 0, 1, 2, 0, 0, 0, 0},
                  "CUBICSPLINE", "VEC3");
  doc.json["animations"] = json::array({linear, step, cubic});
  doc.set_scene_roots({mover});
  return doc;
}

GltfDoc make_strip_and_fan() {
  GltfDoc doc;
  const std::vector<float> quad = {0, 0, 0, 1, 0, 0, 0, 1, 0, 1, 1, 0};
  const int qa = doc.add_floats(quad, "VEC3", kArrayBuffer, true);
  const int strip_mesh =
      doc.add_mesh({{"primitives", json::array({{{"attributes", {{"POSITION", qa}}}, {"mode", 5}}})}});
  std::vector<float> hex = {0, 0, 0};
  for (int k = 0; k < 6; ++k) hex.insert(hex.end(), {float(std::cos(k * M_PI / 3)), float(std::sin(k * M_PI / 3)), 0});
  const int ha = doc.add_floats(hex, "VEC3", kArrayBuffer, true);
  const int hi = doc.add_indices({0, 1, 2, 3, 4, 5, 6, 1});
  const int fan_mesh = doc.add_mesh(
      {{"primitives", json::array({{{"attributes", {{"POSITION", ha}}}, {"indices", hi}, {"mode", 6}}})}});
  const int strip = doc.add_node({{"name", "strip"}, {"mesh", strip_mesh}});
  const int fan = doc.add_node({{"name", "fan"}, {"mesh", fan_mesh}, {"translation", {0.0, 0.0, 1.0}}});
  doc.set_scene_roots({strip, fan});
  return doc;
}

}  // namespace stipple::test
