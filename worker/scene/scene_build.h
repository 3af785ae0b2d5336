#pragma once
// `stipple build scene.glb`: one point hierarchy per object of a scene, built on its rest pose by
// the existing pipeline (worker/pipeline), with the points shared between objects by area.
// The layout of the output folder is proto/scene-format.md (version 1).
#include <cstdint>
#include <filesystem>

#include <nlohmann/json.hpp>

#include "job/job_options.h"
#include "pipeline/pipeline.h"

namespace stipple {

struct SceneBuildParams {
  // Fewest points an object gets, however small its share of the area.
  int64_t min_object_points = 100;
};

struct SceneBuildResult {
  int64_t points = 0;    // over all objects
  nlohmann::json index;  // the content of scene.json
};

// True for the files build_scene() reads: .gltf and .glb (by extension, case-insensitive), .obj
// files with two or more groups (count_obj_groups), and .zip archives whose model is a .gltf or
// .glb (mesh_archive.h; an OBJ in a zip stays one mesh). Any other file is one mesh, as before.
bool is_scene_file(const std::filesystem::path& path);

// True for .gltf and .glb (by extension, case-insensitive): what the worker builds as a scene.
// (Server uploads of OBJ files stay single meshes until the viewer draws scene results.)
bool is_gltf_file(const std::filesystem::path& path);

// Reads the scene (read_gltf, or read_obj_groups for an .obj), evaluates its rest pose, and for
// object k runs run_pipeline() on the object's rest triangles with
// max(min_object_points, options.points * area_k / area) points and the seed options.seed + k,
// into output_dir/objects/<k>/ (directories are numbered, never named after the untrusted object
// names). Then writes output_dir/scene.glb (scene_glb.h: the faces the hierarchies index, skins,
// morph targets, clips) and output_dir/scene.json last.
// A .zip is extracted into a private folder first (with_extracted_model: its limits, and errors
// naming the archive and entry). Throws what the readers and run_pipeline throw; nothing is
// written before the scene is read.
SceneBuildResult build_scene(const std::filesystem::path& scene_path,
                             const std::filesystem::path& output_dir, const JobOptions& options,
                             const SceneBuildParams& params = {}, const ProgressFn& progress = {});

}  // namespace stipple
