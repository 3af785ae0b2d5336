// `stipple export FILE.drc -o FILE.ply`: hierarchy.drc back to the hierarchy PLY (the values as
// decoded: quantized ones stay quantized), with the metadata in `comment stipple` lines.
#include <cstdio>
#include <filesystem>
#include <string>

#include "cli/arg_parser.h"
#include "cli/commands.h"
#include "errors/errors.h"
#include "format/hierarchy_draco.h"
#include "format/hierarchy_ply.h"
#include "scene/scene_render.h"

namespace stipple::cli {

int run_export(const Args& args) {
  constexpr const char* kUsage =
      "usage: stipple export FILE.drc -o FILE.ply | SCENE_DIR -o FILE.ply "
      "[--time SECONDS] [--clip NAME]";
  ArgParser p(args, {"-o", "--output", "--time", "--clip"}, {}, kUsage);
  if (p.help_requested()) return 0;
  if (p.positional().size() != 1) throw InvalidInput(kUsage);
  auto out = p.get("-o") ? p.get("-o") : p.get("--output");
  if (!out) throw InvalidInput("usage: stipple export FILE.drc -o FILE.ply (missing -o)");
  const std::filesystem::path in = p.positional()[0];
  const std::filesystem::path dst = *out;
  // A missing output folder is the user's mistake, not an internal failure.
  const std::filesystem::path parent = dst.has_parent_path() ? dst.parent_path() : ".";
  std::error_code ec;
  if (!std::filesystem::is_directory(parent, ec)) {
    throw InvalidInput(dst.string() + ": output folder does not exist");
  }
  if (is_scene_result(in)) {  // the points of every object at a time (scene_render.h)
    const SceneResult scene = read_scene_result(in);
    int clip = scene.scene.clips.size() > 0 ? 0 : -1;
    if (auto name = p.get("--clip")) clip = find_clip(scene.scene, *name);
    const double t = p.get_double("--time", 0.0, 0.0, 1e9);
    write_frame_ply(reference_frame(scene, {clip, t}), dst,
                    "stipple scene points clip " +
                        (clip < 0 ? std::string("(rest)") : std::to_string(clip)) + " time " +
                        std::to_string(t));
    return 0;
  }
  const DecodedHierarchy d = read_hierarchy_drc(in);
  write_hierarchy_ply(d.points, d.info, dst);
  return 0;
}

}  // namespace stipple::cli
