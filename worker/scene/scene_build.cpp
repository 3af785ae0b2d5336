#include "scene/scene_build.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <numeric>

#include "errors/errors.h"
#include "format/hierarchy_draco.h"
#include "mesh/mesh_archive.h"
#include "scene/gltf_reader.h"
#include "scene/obj_groups.h"
#include "scene/scene_eval.h"
#include "scene/scene_glb.h"
#include "scene/triangle_match.h"

namespace stipple {
namespace {

namespace fs = std::filesystem;

// The rest triangles of object k, each with its own corners (float, as a file would store them).
std::vector<TriangleCorners> rest_corners(const Scene& s, const ScenePose& rest, size_t k) {
  std::vector<TriangleCorners> out(s.objects.triangle_count[k]);
  const size_t t0 = s.objects.triangle_begin[k];
  for (size_t t = 0; t < out.size(); ++t)
    for (size_t c = 0; c < 3; ++c) {
      const auto& p = rest.positions[s.triangles[t0 + t][c]];
      out[t][c] = {float(p[0]), float(p[1]), float(p[2])};
    }
  return out;
}

// Binary PLY of object k's rest mesh: the pipeline's input. Float positions round-trip exactly.
void write_rest_ply(const Scene& s, const ScenePose& rest, size_t k, const fs::path& path) {
  const uint32_t v0 = s.objects.vertex_begin[k], nv = s.objects.vertex_count[k];
  const uint32_t t0 = s.objects.triangle_begin[k], nt = s.objects.triangle_count[k];
  std::ofstream out(path, std::ios::binary);
  out << "ply\nformat binary_little_endian 1.0\nelement vertex " << nv
      << "\nproperty float x\nproperty float y\nproperty float z\nelement face " << nt
      << "\nproperty list uchar int vertex_indices\nend_header\n";
  for (uint32_t v = 0; v < nv; ++v) {
    const auto& p = rest.positions[v0 + v];
    const float f[3] = {float(p[0]), float(p[1]), float(p[2])};
    out.write(reinterpret_cast<const char*>(f), sizeof f);
  }
  for (uint32_t t = 0; t < nt; ++t) {
    const unsigned char three = 3;
    int32_t idx[3];
    for (size_t c = 0; c < 3; ++c) idx[c] = int32_t(s.triangles[t0 + t][c] - v0);
    out.write(reinterpret_cast<const char*>(&three), 1);
    out.write(reinterpret_cast<const char*>(idx), sizeof idx);
  }
  if (!out) throw Internal(path.string() + ": cannot write");
}

// How the faces of objects/<k>/mesh.drc map to the scene's triangles and to the glTF's own.
nlohmann::json face_map(const Scene& s, size_t k, const std::vector<uint32_t>& origin) {
  nlohmann::json triangle = nlohmann::json::array(), primitive = nlohmann::json::array(),
                 in_primitive = nlohmann::json::array();
  const size_t t0 = s.objects.triangle_begin[k];
  for (uint32_t o : origin) {
    triangle.push_back(o);
    primitive.push_back(s.source_primitive[t0 + o]);
    in_primitive.push_back(s.source_triangle[t0 + o]);
  }
  return {{"triangle", triangle}, {"primitive", primitive}, {"primitive_triangle", in_primitive}};
}

nlohmann::json clips_json(const Scene& s) {
  nlohmann::json clips = nlohmann::json::array();
  for (size_t c = 0; c < s.clips.size(); ++c)
    clips.push_back({{"name", s.clips.name[c]}, {"duration", s.clips.duration[c]}});
  return clips;
}

bool textured(const SurfaceColour& c, size_t t) {
  return !c.triangle_texture.empty() && c.triangle_texture[t] >= 0;
}

// The colour of object k as load_mesh() loaded its rest PLY: loaded triangle i is the object's
// triangle origin[i] with its corners rotated by rotation[i]. Empty when the object's triangles
// are all white and untextured (another object of the scene may have colour).
SurfaceColour object_colour(const Scene& s, size_t k, const std::vector<uint32_t>& origin,
                            const std::vector<uint8_t>& rotation) {
  const SurfaceColour& c = s.colour;
  SurfaceColour out;
  if (c.empty()) return out;
  const size_t t0 = s.objects.triangle_begin[k], nt = s.objects.triangle_count[k];
  bool any_rgb = false, any_texture = false;
  for (size_t t = t0; t < t0 + nt; ++t) {
    any_texture = any_texture || textured(c, t);
    for (size_t j = 0; j < 3; ++j)
      any_rgb = any_rgb || c.corner_rgb[3 * t + j] != std::array<float, 3>{1, 1, 1};
  }
  if (!any_rgb && !any_texture) return out;
  std::vector<int32_t> remap(c.textures.size(), -1);  // scene texture -> this object's
  for (size_t i = 0; i < origin.size(); ++i) {
    const size_t t = t0 + origin[i];
    for (size_t j = 0; j < 3; ++j) {
      const size_t from = 3 * t + (j + rotation[i]) % 3;
      out.corner_rgb.push_back(c.corner_rgb[from]);
      if (any_texture)
        out.corner_st.push_back(textured(c, t) ? c.corner_st[from] : std::array<float, 2>{0, 0});
    }
    if (!any_texture) continue;
    int32_t tex = textured(c, t) ? c.triangle_texture[t] : -1;
    if (tex >= 0 && remap[size_t(tex)] < 0) {
      remap[size_t(tex)] = int32_t(out.textures.size());
      out.textures.push_back(c.textures[size_t(tex)]);
    }
    out.triangle_texture.push_back(tex >= 0 ? remap[size_t(tex)] : -1);
  }
  return out;
}

// The objects' names for a message: at most 20 (80 bytes each), then how many more.
std::string known_objects(const Scene& s) {
  std::string known;
  for (size_t k = 0; k < s.objects.size() && k < 20; ++k)
    known += (k ? ", " : "") + clipped(s.objects.name[k], 80);
  if (s.objects.size() > 20) known += " and " + std::to_string(s.objects.size() - 20) + " more";
  return known;
}

// What object k asks the pipeline for: its own count when the options name one (at least the
// floor), else its share by area of what the named objects leave of options.points.
std::vector<int64_t> object_points(const Scene& s, const fs::path& path, const JobOptions& options,
                                   const SceneBuildParams& params, const std::vector<double>& area,
                                   double total_area) {
  for (const auto& [name, object] : options.objects)
    if (std::find(s.objects.name.begin(), s.objects.name.end(), name) == s.objects.name.end())
      throw InvalidInput(path.string() + ": option 'objects' names no object '" +
                         clipped(name, 80) + "' (the objects: " + known_objects(s) + ")");
  std::vector<int64_t> given(s.objects.size(), -1);
  int64_t named = 0;
  double shared_area = 0;
  for (size_t k = 0; k < s.objects.size(); ++k) {
    const auto it = options.objects.find(s.objects.name[k]);
    if (it != options.objects.end() && it->second.points >= 0) given[k] = it->second.points;
    named += std::max<int64_t>(given[k], 0);
    if (given[k] < 0) shared_area += area[k];
  }
  const bool any_named = std::any_of(given.begin(), given.end(), [](int64_t g) { return g >= 0; });
  const int64_t rest = std::max<int64_t>(0, options.points - named);
  std::vector<int64_t> points(s.objects.size());
  for (size_t k = 0; k < s.objects.size(); ++k) {
    const int64_t share = given[k] >= 0
                              ? given[k]
                              : std::llround(double(any_named ? rest : options.points) * area[k] /
                                             (any_named ? shared_area : total_area));
    points[k] = std::max(params.min_object_points, share);
  }
  return points;
}

// The content of scene.json (proto/scene-format.md) around the objects' entries.
nlohmann::json scene_index(const SceneReadResult& read, const fs::path& scene_path, int64_t points,
                           nlohmann::json objects) {
  nlohmann::json index = {{"format", "stipple-scene"},
                          {"version", 2},
                          {"scene", "scene.glb"},
                          {"input",
                           {{"file", scene_path.filename().string()},
                            {"primitives_read", read.stats.primitives_read},
                            {"point_primitives_skipped", read.stats.point_primitives_skipped},
                            {"line_primitives_skipped", read.stats.line_primitives_skipped},
                            {"degenerate_dropped", read.stats.degenerate_dropped},
                            {"images_ignored", read.stats.images_ignored}}},
                          {"points", points},
                          {"objects", std::move(objects)},
                          {"clips", clips_json(read.scene)}};
  if (read.stats.images_used > 0)  // only then: colourless scenes keep their bytes
    index["input"]["images_used"] = read.stats.images_used;
  return index;
}

// Each object's rest area, summed over its triangles in order.
std::vector<double> object_areas(const Scene& s) {
  std::vector<double> areas(s.objects.size());
  for (size_t k = 0; k < s.objects.size(); ++k) {
    const auto from = s.rest_area.begin() + long(s.objects.triangle_begin[k]);
    areas[k] = std::accumulate(from, from + long(s.objects.triangle_count[k]), 0.0);
  }
  return areas;
}

std::string lower_extension(const fs::path& path) {
  std::string ext = path.extension().string();
  for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

}  // namespace

bool is_gltf_file(const fs::path& path) {
  const std::string ext = lower_extension(path);
  return ext == ".gltf" || ext == ".glb";
}

bool is_scene_file(const fs::path& path) {
  const std::string ext = lower_extension(path);
  if (ext == ".zip") return is_gltf_file(mesh_input::archive_model_name(path));
  return ext == ".gltf" || ext == ".glb" || (ext == ".obj" && count_obj_groups(path) >= 2);
}

SceneBuildResult build_scene(const fs::path& scene_path, const fs::path& output_dir,
                             const JobOptions& options, const SceneBuildParams& params,
                             const ProgressFn& progress) {
  if (lower_extension(scene_path) == ".zip") {  // a glTF with its buffers and images
    SceneBuildResult r;
    mesh_input::with_extracted_model(scene_path, {}, [&](const fs::path& model) {
      r = build_scene(model, output_dir, options, params, progress);
    });
    return r;
  }
  const SceneReadResult read =
      lower_extension(scene_path) == ".obj" ? read_obj_groups(scene_path) : read_gltf(scene_path);
  const Scene& s = read.scene;
  const ScenePose rest = evaluate_scene(s);
  const double total_area = std::accumulate(s.rest_area.begin(), s.rest_area.end(), 0.0);
  if (!(total_area > 0))
    throw InvalidInput(scene_path.string() + ": the scene has no area at rest");
  const std::vector<double> areas = object_areas(s);
  const std::vector<int64_t> points =
      object_points(s, scene_path, options, params, areas, total_area);
  std::error_code ec;
  fs::create_directories(output_dir / "objects", ec);
  if (ec) throw Internal(output_dir.string() + ": cannot create: " + ec.message());

  SceneBuildResult result;
  nlohmann::json objects = nlohmann::json::array();
  std::vector<std::vector<uint32_t>> kept(s.objects.size());
  for (size_t k = 0; k < s.objects.size(); ++k) {
    const double area = areas[k];
    JobOptions o = options;
    o.objects.clear();  // the object's own files record its own options only
    o.points = points[k];
    o.seed = options.seed + k;
    const fs::path rest_ply = output_dir / ("objects/.rest-" + std::to_string(k) + ".ply");
    const fs::path dir = output_dir / "objects" / std::to_string(k);
    write_rest_ply(s, rest, k, rest_ply);
    struct Remove {
      const fs::path& p;
      ~Remove() {
        std::error_code e;
        fs::remove(p, e);
      }
    } remove_rest_ply{rest_ply};
    PipelineInput in{rest_ply, dir};
    // Scene objects keep their files as before (no tiles: proto/scene-format.md has none yet).
    in.tiles = false;
    // The pipeline's mesh.drc is load_mesh() of that file: match its faces to the scene's, and
    // give them the scene's colour (issue 11).
    in.colour_of = [&](const TriangleMesh& loaded) {
      std::vector<uint8_t> rotation;
      kept[k] = match_loaded_triangles(loaded, rest_corners(s, rest, k), &rotation);
      return object_colour(s, k, kept[k], rotation);
    };
    PipelineResult built = run_pipeline(in, o, progress);
    const auto& origin = kept[k];
    result.points += built.points;
    objects.push_back({{"name", s.objects.name[k]},
                       {"directory", "objects/" + std::to_string(k)},
                       {"points", built.points},
                       {"points_requested", o.points},
                       {"seed", o.seed},
                       {"surface_area", area},
                       {"skinned", s.objects.skin[k] >= 0},
                       {"morph_targets", s.objects.morph_count[k]},
                       {"faces", face_map(s, k, origin)}});
    const auto named = options.objects.find(s.objects.name[k]);
    if (named != options.objects.end() && !named->second.style.empty())
      objects.back()["style"] = named->second.style;  // only when given: the bytes stay
  }
  const std::vector<uint8_t> glb = build_scene_glb(s, kept).bytes;
  write_file_atomically(
      output_dir / "scene.glb",
      std::span<const char>(reinterpret_cast<const char*>(glb.data()), glb.size()));
  result.index = scene_index(read, scene_path, result.points, std::move(objects));
  const std::string text = result.index.dump(1) + "\n";
  write_file_atomically(output_dir / "scene.json", std::span<const char>(text.data(), text.size()));
  return result;
}

}  // namespace stipple
