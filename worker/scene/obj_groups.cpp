// OBJ groups: a scan of the file's `v`, `f`, `o` and `g` lines gives every fan triangle its group
// and face; load_mesh()'s triangles (the same fans in the same order, some dropped) are matched to
// them by their corner positions, which repairs keep.
#include "scene/obj_groups.h"

#include <algorithm>
#include <charconv>
#include <fstream>
#include <limits>
#include <unordered_map>

#include "errors/errors.h"
#include "mesh/mesh_prescan.h"
#include "scene/scene_eval.h"
#include "scene/triangle_match.h"

namespace stipple {
namespace {

using P3f = std::array<float, 3>;

struct FanTriangle {
  std::array<uint32_t, 3> corner;  // file vertex indices, 0-based
  uint32_t group, face, fan;
};

struct ObjScan {
  std::vector<P3f> vertices;
  std::vector<std::string> groups{"default"};
  std::vector<FanTriangle> fans;
};

std::string_view trim(std::string_view s) {
  while (!s.empty() && mesh_input::is_space(s.front())) s.remove_prefix(1);
  while (!s.empty() && mesh_input::is_space(s.back())) s.remove_suffix(1);
  return s;
}

// The fan triangles of one `f` line, repeated corners removed first (as OpenMesh's reader does).
void scan_face(std::string_view rest, uint32_t group, uint32_t face, ObjScan& scan) {
  std::vector<uint32_t> c;
  size_t j = 0;
  std::string_view word;
  while (mesh_input::next_word(rest, j, word)) {
    int64_t v = 0;
    if (std::from_chars(word.data(), word.data() + word.size(), v).ec == std::errc()) {
      v = v < 0 ? int64_t(scan.vertices.size()) + v : v - 1;
      if (v >= 0 && v < int64_t(scan.vertices.size()) &&
          std::find(c.begin(), c.end(), uint32_t(v)) == c.end())
        c.push_back(uint32_t(v));
    }
  }
  for (size_t i = 1; i + 1 < c.size(); ++i)
    scan.fans.push_back({{c[0], c[i], c[i + 1]}, group, face, uint32_t(i - 1)});
}

ObjScan scan_obj(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  ObjScan scan;
  std::unordered_map<std::string, uint32_t> index{{"default", 0}};
  uint32_t group = 0, face = 0;
  std::string line;
  std::string_view key, rest;
  while (std::getline(in, line)) {
    if (!mesh_input::obj_keyword(line, key, rest)) continue;
    if (key == "v") {
      P3f p{};
      const char* s = rest.data();
      const char* end = rest.data() + rest.size();
      for (float& c : p) {
        while (s < end && mesh_input::is_space(*s)) ++s;
        if (s < end && *s == '+') ++s;  // from_chars takes no '+'; OpenMesh's stream does
        s = std::from_chars(s, end, c).ptr;
      }
      scan.vertices.push_back(p);
    } else if (key == "f") {
      scan_face(rest, group, face++, scan);
    } else if (key == "o" || key == "g") {
      const std::string name(trim(rest));
      auto [it, added] =
          index.emplace(name.empty() ? "default" : name, uint32_t(scan.groups.size()));
      if (added) scan.groups.push_back(it->first);
      group = it->second;
    }
  }
  return scan;
}

constexpr uint32_t kNone = std::numeric_limits<uint32_t>::max();

// One static object (and its identity node) from the loaded triangles of one group. `local` maps
// loaded vertices to the scene's; it is all kNone on entry and on return.
void add_group(const TriangleMesh& m, const std::string& name,
               const std::vector<std::pair<uint32_t, const FanTriangle*>>& tris,
               std::vector<uint32_t>& local, Scene& s) {
  const uint32_t v0 = uint32_t(s.positions.size()), t0 = uint32_t(s.triangles.size());
  std::vector<uint32_t> touched;
  for (const auto& [t, fan] : tris) {
    std::array<uint32_t, 3> tri;
    for (size_t k = 0; k < 3; ++k) {
      uint32_t& l = local[m.triangles[t][k]];
      if (l == kNone) {
        l = uint32_t(s.positions.size());
        s.positions.push_back(m.positions[m.triangles[t][k]]);
        touched.push_back(m.triangles[t][k]);
      }
      tri[k] = l;
    }
    s.triangles.push_back(tri);
    s.source_primitive.push_back(fan->face);
    s.source_triangle.push_back(fan->fan);
  }
  for (uint32_t v : touched) local[v] = kNone;
  const int32_t node = int32_t(s.nodes.size());
  s.nodes.name.push_back(name);
  s.nodes.parent.push_back(-1);
  s.nodes.translation.push_back({0, 0, 0});
  s.nodes.rotation.push_back({0, 0, 0, 1});
  s.nodes.scale.push_back({1, 1, 1});
  s.nodes.has_matrix.push_back(0);
  s.nodes.matrix.push_back(identity_mat4());
  s.nodes.order.push_back(node);
  SceneObjects& o = s.objects;
  o.name.push_back(name);
  o.node.push_back(node);
  o.skin.push_back(-1);
  o.vertex_begin.push_back(v0);
  o.vertex_count.push_back(uint32_t(s.positions.size()) - v0);
  o.triangle_begin.push_back(t0);
  o.triangle_count.push_back(uint32_t(s.triangles.size()) - t0);
  o.morph_begin.push_back(0);
  o.morph_count.push_back(0);
  o.weight_begin.push_back(0);
}

}  // namespace

size_t count_obj_groups(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::unordered_map<std::string, bool> has_faces{{"default", false}};
  std::string group = "default", line;
  std::string_view key, rest;
  while (std::getline(in, line)) {
    if (!mesh_input::obj_keyword(line, key, rest)) continue;
    if (key == "f") {
      has_faces[group] = true;
    } else if (key == "o" || key == "g") {
      const std::string_view name = trim(rest);
      group = name.empty() ? "default" : std::string(name);
      has_faces.emplace(group, false);
    }
  }
  return size_t(
      std::count_if(has_faces.begin(), has_faces.end(), [](const auto& e) { return e.second; }));
}

SceneReadResult read_obj_groups(const std::filesystem::path& path, const LoadParams& params) {
  const LoadResult loaded = load_mesh(path, params);  // validates before we trust the scan
  const TriangleMesh& m = loaded.mesh;
  const ObjScan scan = scan_obj(path);
  std::vector<TriangleCorners> corners(scan.fans.size());
  for (size_t f = 0; f < scan.fans.size(); ++f)
    for (size_t k = 0; k < 3; ++k) corners[f][k] = scan.vertices[scan.fans[f].corner[k]];
  const std::vector<uint32_t> origin = match_loaded_triangles(m, corners);
  std::vector<std::vector<std::pair<uint32_t, const FanTriangle*>>> by_group(scan.groups.size());
  for (size_t t = 0; t < m.triangles.size(); ++t)
    by_group[scan.fans[origin[t]].group].push_back({uint32_t(t), &scan.fans[origin[t]]});
  SceneReadResult r;
  r.stats.degenerate_dropped = loaded.stats.degenerate_dropped;
  std::vector<uint32_t> local(m.positions.size(), kNone);
  for (uint32_t g = 0; g < scan.groups.size(); ++g)
    if (!by_group[g].empty()) add_group(m, scan.groups[g], by_group[g], local, r.scene);
  r.stats.primitives_read = int64_t(r.scene.objects.size());
  compute_rest_areas(r.scene);
  return r;
}

}  // namespace stipple
