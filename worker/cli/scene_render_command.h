#pragma once
// `stipple render` of a scene build folder (proto/scene-format.md): scene_render_command.cpp.
#include <string>

#include "cli/arg_parser.h"
#include "preview/stipple_renderer.h"

namespace stipple::cli {

// Renders the scene folder p.positional()[0] at --time SECONDS (default 0) of --clip NAME (default
// the first clip; the rest pose when there is none) with --style NAME=STYLE,... into the PNG `out`;
// with --frames N [--fps F] (default 30) frames 0 .. N-1 at times i / F into the folder `out`
// (frame_0000.png, ...). Returns the exit code; throws InvalidInput for bad options.
int render_scene(const ArgParser& p, const preview::ViewParams& view,
                 const preview::StippleParams& style, const std::string& out);

}  // namespace stipple::cli
