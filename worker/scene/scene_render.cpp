#include "scene/scene_render.h"

#include <algorithm>
#include <fstream>
#include <numeric>

#include <nlohmann/json.hpp>

#include "errors/errors.h"
#include "format/hierarchy_draco.h"
#include "job/job_options.h"
#include "preview/point_deformer.h"
#include "scene/gltf_reader.h"

namespace stipple {
namespace {

namespace fs = std::filesystem;
using P3 = std::array<double, 3>;

P3 cross3(const P3& a, const P3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
P3 sub3(const P3& a, const P3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }

nlohmann::json read_index(const fs::path& dir) {
  const fs::path path = dir / "scene.json";
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InvalidInput(path.string() + ": cannot be read");
  nlohmann::json j = nlohmann::json::parse(in, nullptr, false);
  if (j.is_discarded() || !j.is_object() || j.value("format", "") != "stipple-scene")
    throw InvalidInput(path.string() + ": not a stipple scene index");
  // Version 2 differs only in a Draco-compressed scene.glb, which read_gltf reads either way.
  if (!j["version"].is_number_integer() || j["version"].get<int>() < 1 ||
      j["version"].get<int>() > 2)
    throw InvalidInput(path.string() + ": scene format version " + j["version"].dump() +
                       " is not supported (only 1 and 2)");
  return j;
}

// The objects' albedo and colour (issue 11) appended to `out` in object order: nothing when no
// object has colour, else each object's own or white (albedo 255: the lighting alone) for the
// objects without.
void append_colour(const SceneResult& r, PointHierarchy& out) {
  const bool any = std::any_of(r.objects.begin(), r.objects.end(),
                               [](const PointHierarchy& h) { return !h.albedo.empty(); });
  if (!any) return;
  for (const PointHierarchy& h : r.objects) {
    if (h.albedo.empty()) {
      out.albedo.insert(out.albedo.end(), h.size(), uint8_t(255));
      out.colour.insert(out.colour.end(), h.size(), std::array<uint8_t, 3>{255, 255, 255});
      continue;
    }
    out.albedo.insert(out.albedo.end(), h.albedo.begin(), h.albedo.end());
    if (h.colour.size() == h.size())
      out.colour.insert(out.colour.end(), h.colour.begin(), h.colour.end());
    else
      for (uint8_t a : h.albedo) out.colour.push_back({a, a, a});
  }
}

// +1 when the hierarchy's normal at point i agrees with its rest face's winding, else -1.
float side_of(const Scene& s, const ScenePose& rest, size_t k, const PointHierarchy& h, size_t i) {
  const auto& t = s.triangles[s.objects.triangle_begin[k] + size_t(h.face[i])];
  const P3 n = cross3(sub3(rest.positions[t[1]], rest.positions[t[0]]),
                      sub3(rest.positions[t[2]], rest.positions[t[0]]));
  const double d = n[0] * h.normal[i][0] + n[1] * h.normal[i][1] + n[2] * h.normal[i][2];
  return d < 0 ? -1.0f : 1.0f;
}

}  // namespace

bool is_scene_result(const fs::path& dir) {
  std::error_code ec;
  return fs::is_regular_file(dir / "scene.json", ec);
}

SceneResult read_scene_result(const fs::path& dir) {
  const nlohmann::json index = read_index(dir);
  SceneResult r;
  r.scene = read_gltf(dir / "scene.glb").scene;
  const Scene& s = r.scene;
  if (!index["objects"].is_array() || index["objects"].size() != s.objects.size())
    throw InvalidInput((dir / "scene.json").string() + ": its objects differ from scene.glb's");
  for (size_t k = 0; k < s.objects.size(); ++k) {
    const fs::path file = dir / "objects" / std::to_string(k) / "hierarchy.drc";
    PointHierarchy h = read_hierarchy_drc(file).points;
    for (int32_t f : h.face)
      if (f < 0 || uint32_t(f) >= s.objects.triangle_count[k])
        throw InvalidInput(file.string() + ": face " + std::to_string(f) +
                           " is not in scene.glb's object " + std::to_string(k));
    r.objects.push_back(std::move(h));
    const nlohmann::json& entry = index["objects"][k];
    const nlohmann::json style = entry.is_object() ? entry.value("style", nlohmann::json("")) : "";
    const bool known =
        style == "" || std::any_of(std::begin(kObjectStyles), std::end(kObjectStyles),
                                   [&](const char* n) { return style == n; });
    if (!known || !style.is_string())
      throw InvalidInput((dir / "scene.json").string() + ": object " + std::to_string(k) +
                         " has a style that is none of stippled, transparent, shaded, hidden");
    r.styles.push_back(style.get<std::string>());
  }
  return r;
}

struct SceneAnimator::Impl {
  const SceneResult& result;
  std::unique_ptr<preview::PointDeformer> deformer;
  std::vector<uint32_t> point_begin, face_begin;
  std::vector<float> twice_rest_area;
};

SceneAnimator::SceneAnimator(const SceneResult& result)
    : impl_(std::make_unique<Impl>(Impl{result, nullptr, {}, {}, {}})) {
  const Scene& s = result.scene;
  const ScenePose rest = evaluate_scene(s);
  preview::DeformPoints points;
  Impl& m = *impl_;
  uint32_t faces = 0;
  for (size_t k = 0; k < result.objects.size(); ++k) {
    const PointHierarchy& h = result.objects[k];
    m.point_begin.push_back(uint32_t(points.face.size()));
    m.face_begin.push_back(faces);
    for (size_t i = 0; i < h.size(); ++i) {
      points.face.push_back(faces + uint32_t(h.face[i]));
      points.uv.push_back(h.uv[i]);
      points.radius.push_back(h.radius[i]);
      points.side.push_back(side_of(s, rest, k, h, i));
    }
    faces += s.objects.triangle_count[k];
  }
  m.point_begin.push_back(uint32_t(points.face.size()));
  m.face_begin.push_back(faces);
  for (double a : s.rest_area) m.twice_rest_area.push_back(float(2 * a));
  m.deformer = std::make_unique<preview::PointDeformer>(points);
}

SceneAnimator::~SceneAnimator() = default;

SceneFrame SceneAnimator::frame(const PoseParams& pose) {
  const Impl& m = *impl_;
  const Scene& s = m.result.scene;
  const ScenePose now = evaluate_scene(s, pose);
  SceneFrame f;
  std::vector<std::array<float, 3>> corners;
  corners.reserve(3 * s.triangles.size());
  f.mesh.positions.reserve(now.positions.size());
  for (const auto& p : now.positions)
    f.mesh.positions.push_back({float(p[0]), float(p[1]), float(p[2])});
  for (const auto& t : s.triangles) {
    f.mesh.triangles.push_back({t[0], t[1], t[2]});
    for (uint32_t c : t) corners.push_back(f.mesh.positions[c]);
  }
  const preview::DeformedPoints d = m.deformer->deform(corners, m.twice_rest_area);
  f.point_begin = m.point_begin;
  f.face_begin = m.face_begin;
  f.points.position = d.position;
  f.points.normal = d.normal;
  f.points.radius = d.radius;
  for (const PointHierarchy& h : m.result.objects) {
    f.points.level.insert(f.points.level.end(), h.level.begin(), h.level.end());
    f.points.face.insert(f.points.face.end(), h.face.begin(), h.face.end());
    f.points.uv.insert(f.points.uv.end(), h.uv.begin(), h.uv.end());
  }
  append_colour(m.result, f.points);
  return f;
}

SceneFrame reference_frame(const SceneResult& result, const PoseParams& pose) {
  const Scene& s = result.scene;
  const ScenePose rest = evaluate_scene(s), now = evaluate_scene(s, pose);
  SceneFrame f;
  for (const auto& p : now.positions)
    f.mesh.positions.push_back({float(p[0]), float(p[1]), float(p[2])});
  for (const auto& t : s.triangles) f.mesh.triangles.push_back({t[0], t[1], t[2]});
  for (size_t k = 0; k < result.objects.size(); ++k) {
    const PointHierarchy& h = result.objects[k];
    f.point_begin.push_back(uint32_t(f.points.size()));
    f.face_begin.push_back(s.objects.triangle_begin[k]);
    for (size_t i = 0; i < h.size(); ++i) {
      const size_t t = s.objects.triangle_begin[k] + size_t(h.face[i]);
      const auto& c = s.triangles[t];
      const double u = h.uv[i][0], v = h.uv[i][1];
      std::array<float, 3> p, n;
      const float side = side_of(s, rest, k, h, i);
      for (size_t e = 0; e < 3; ++e) {
        p[e] = float((1 - u - v) * now.positions[c[0]][e] + u * now.positions[c[1]][e] +
                     v * now.positions[c[2]][e]);
        n[e] = side * float(now.face_normals[t][e]);
      }
      f.points.position.push_back(p);
      f.points.normal.push_back(n);
      f.points.radius.push_back(float(h.radius[i] * now.area_stretch[t]));
      f.points.level.push_back(h.level[i]);
      f.points.face.push_back(h.face[i]);
      f.points.uv.push_back(h.uv[i]);
    }
  }
  append_colour(result, f.points);
  f.point_begin.push_back(uint32_t(f.points.size()));
  f.face_begin.push_back(uint32_t(s.triangles.size()));
  return f;
}

void write_frame_ply(const SceneFrame& f, const fs::path& path, const std::string& comment) {
  const fs::path tmp = path.string() + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary);
    out << "ply\nformat binary_little_endian 1.0\ncomment " << comment << "\nelement vertex "
        << f.points.size()
        << "\nproperty float x\nproperty float y\nproperty float z\nproperty float nx\n"
           "property float ny\nproperty float nz\nproperty float radius\nproperty int object\n"
           "property int level\nproperty int face\nproperty float u\nproperty float v\n"
           "end_header\n";
    for (size_t k = 0; k + 1 < f.point_begin.size(); ++k)
      for (uint32_t i = f.point_begin[k]; i < f.point_begin[k + 1]; ++i) {
        const auto& p = f.points;
        const float a[7] = {p.position[i][0], p.position[i][1], p.position[i][2], p.normal[i][0],
                            p.normal[i][1],   p.normal[i][2],   p.radius[i]};
        const int32_t b[3] = {int32_t(k), p.level[i], p.face[i]};
        out.write(reinterpret_cast<const char*>(a), sizeof a);
        out.write(reinterpret_cast<const char*>(b), sizeof b);
        out.write(reinterpret_cast<const char*>(p.uv[i].data()), 2 * sizeof(float));
      }
    if (!out) throw Internal(path.string() + ": cannot write");
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) throw Internal(path.string() + ": cannot write: " + ec.message());
}

PointHierarchy sorted_by_radius(const SceneFrame& frame, std::vector<int32_t>* object_of) {
  const PointHierarchy& p = frame.points;
  std::vector<uint32_t> order(p.size());
  std::iota(order.begin(), order.end(), 0u);
  std::stable_sort(order.begin(), order.end(),
                   [&](uint32_t a, uint32_t b) { return p.radius[a] > p.radius[b]; });
  PointHierarchy out;
  out.resize(p.size());
  const bool coloured = p.albedo.size() == p.size() && p.colour.size() == p.size() && p.size();
  if (coloured) {
    out.albedo.resize(p.size());
    out.colour.resize(p.size());
  }
  if (object_of) object_of->resize(p.size());
  for (size_t j = 0; j < order.size(); ++j) {
    const uint32_t i = order[j];
    out.position[j] = p.position[i];
    out.normal[j] = p.normal[i];
    out.radius[j] = p.radius[i];
    out.level[j] = p.level[i];
    out.face[j] = p.face[i];
    out.uv[j] = p.uv[i];
    if (coloured) {
      out.albedo[j] = p.albedo[i];
      out.colour[j] = p.colour[i];
    }
    if (object_of) {
      const auto it = std::upper_bound(frame.point_begin.begin(), frame.point_begin.end(), i);
      (*object_of)[j] = int32_t(it - frame.point_begin.begin()) - 1;
    }
  }
  return out;
}

}  // namespace stipple
