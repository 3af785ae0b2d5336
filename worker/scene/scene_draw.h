#pragma once
// Drawing one frame of a scene with per-object layer styles (proto/scene-format.md, "Layers"):
// stippled (opaque, the default), transparent (stipples only: its back stipples drawn too, all of
// them hidden behind opaque objects in front), shaded (grey Lambert polygons under the same
// lights), hidden. Composed from passes of the single-mesh stipple renderer.
#include <array>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "preview/stipple_renderer.h"
#include "scene/scene_render.h"

namespace stipple {

enum class ObjectStyle { Stippled, Transparent, Shaded, Hidden };

// "stippled", "transparent", "shaded", "hidden"; InvalidInput naming the four otherwise.
ObjectStyle object_style_named(std::string_view name);

// Styles from "NAME=STYLE,NAME=STYLE" over the objects `names`; every other object keeps its
// entry of `defaults` (SceneResult::styles: the build's choice), stippled where that is empty or
// missing. InvalidInput for a name that is no object (the message lists the known objects) or a
// bad style.
std::vector<ObjectStyle> parse_object_styles(std::string_view text,
                                             const std::vector<std::string>& names,
                                             const std::vector<std::string>& defaults = {});

// The box every frame of a clip is framed by (so the camera holds still while the scene moves):
// the deformed vertices at `samples` evenly spaced times of the clip (the rest pose for -1).
using Box = std::array<std::array<float, 3>, 2>;
Box clip_box(const Scene& scene, int clip, int samples = 33);

struct SceneDrawParams {
  std::vector<ObjectStyle> styles;  // per object; missing entries are stippled
  preview::StippleParams stipple;   // depth_pass and cpu_culling are set per pass
};

// The frame as a picture: `box` (clip_box) fixes the camera of every pass.
// Throws InvalidInput for parameters out of range.
preview::Image draw_scene_frame(const SceneFrame& frame, const Box& box,
                                const preview::ViewParams& view, const SceneDrawParams& params);

// preview.png and thumbnail.png of a scene folder (the worker's previews of a scene job): three
// frames of the first clip at 0, 1/3 and 2/3 of its duration side by side, 3 x 512 x 512 (three
// views of the rest pose, like a mesh's, when there is no clip), and the first frame at 256 x 256.
// Throws what read_scene_result and the renderer throw.
void write_scene_previews(const std::filesystem::path& dir);

}  // namespace stipple
