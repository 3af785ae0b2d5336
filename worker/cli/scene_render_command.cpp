#include "cli/scene_render_command.h"

#include <cstdio>
#include <filesystem>

#include <nlohmann/json.hpp>

#include "errors/errors.h"
#include "scene/scene_draw.h"

namespace stipple::cli {
namespace {

namespace fs = std::filesystem;

std::string frame_name(int i) {
  char name[32];
  std::snprintf(name, sizeof name, "frame_%04d.png", i);
  return name;
}

}  // namespace

int render_scene(const ArgParser& p, const preview::ViewParams& view,
                 const preview::StippleParams& style, const std::string& out) {
  const fs::path dir = p.positional()[0];
  const SceneResult result = read_scene_result(dir);
  const Scene& s = result.scene;
  int clip = s.clips.size() > 0 ? 0 : -1;
  if (auto name = p.get("--clip")) clip = find_clip(s, *name);
  SceneDrawParams params;
  params.stipple = style;
  params.styles = parse_object_styles(p.get("--style").value_or(""), s.objects.name, result.styles);
  const Box box = clip_box(s, clip);
  SceneAnimator animator(result);
  nlohmann::json stats = {{"objects", s.objects.size()},
                          {"clip", clip < 0 ? "" : s.clips.name[size_t(clip)]}};
  if (p.get("--frames")) {
    const int64_t frames = p.get_int("--frames", 1, 1, 100000);
    const double fps = p.get_double("--fps", 30.0, 0.001, 1000.0);
    std::error_code ec;
    fs::create_directories(out, ec);
    if (ec) throw InvalidInput(out + ": cannot create the folder: " + ec.message());
    for (int64_t i = 0; i < frames; ++i) {
      const SceneFrame f = animator.frame({clip, double(i) / fps});
      preview::write_png(draw_scene_frame(f, box, view, params),
                         fs::path(out) / frame_name(int(i)));
    }
    stats["frames"] = frames;
    stats["fps"] = fps;
  } else {
    const double t = p.get_double("--time", 0.0, 0.0, 1e9);
    const SceneFrame f = animator.frame({clip, t});
    preview::write_png(draw_scene_frame(f, box, view, params), out);
    stats["time"] = t;
  }
  if (p.has("--stats")) std::printf("%s\n", stats.dump().c_str());
  return 0;
}

}  // namespace stipple::cli
