// `stipple render DIR -o OUT.png|OUT.svg|OUT.pdf [view and style options]`: any view of a build
// directory as a stipple drawing, raster (tiled beyond the GL limit, streamed row by row) or
// vector (the server's on-demand views spawn this).
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli/arg_parser.h"
#include "cli/commands.h"
#include "cli/scene_render_command.h"
#include "errors/errors.h"
#include "preview/previews.h"
#include "preview/stipple_renderer.h"
#include "preview/vector_output.h"
#include "preview/view_refinement.h"
#include "scene/scene_render.h"

namespace stipple::cli {
namespace {

constexpr const char* kRenderUsage =
    "usage: stipple render DIR -o OUT.png|OUT.svg|OUT.pdf [--format png|svg|pdf] [--width W]\n"
    "         [--height H] [--dpi DPI] [--azimuth DEG]\n"
    "         [--elevation DEG] [--distance RADII] [--fov DEG] [--light X,Y,Z[,I][;X,Y,Z[,I]...]]\n"
    "         [--gamma G] [--max-size PX|Npx|Nmm] [--saturation S] [--silhouettes] [--edges]\n"
    "         [--edge-angle DEG] [--transparent] [--stipple-color RRGGBB] [--paper-color RRGGBB]\n"
    "         [--tone lighting|colour|both] [--ink-from-colour] [--refine-points N] [--stats]\n"
    "       stipple render DIR --previews [--stats]   (re)writes DIR/preview.png and "
    "thumbnail.png\n"
    "       stipple render SCENE_DIR -o OUT.png [--time SECONDS] [--clip NAME]\n"
    "         [--style NAME=stippled|transparent|shaded|hidden,...] [view and style options]\n"
    "       stipple render SCENE_DIR --frames N [--fps F] -o DIR/   (DIR/frame_0000.png ...)\n";

std::vector<double> split_numbers(const std::string& text, const std::string& option) {
  std::vector<double> out;
  std::stringstream ss(text);
  std::string part;
  while (std::getline(ss, part, ',')) {
    size_t used = 0;
    double v = 0;
    try {
      v = std::stod(part, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != part.size() || !std::isfinite(v))
      throw InvalidInput("option " + option + ": '" + part + "' is not a number");
    out.push_back(v);
  }
  return out;
}

std::vector<preview::Light> parse_lights(const std::string& text) {
  std::vector<preview::Light> lights;
  std::stringstream ss(text);
  std::string one;
  while (std::getline(ss, one, ';')) {
    auto v = split_numbers(one, "--light");
    if (v.size() != 3 && v.size() != 4)
      throw InvalidInput("option --light: expected X,Y,Z or X,Y,Z,INTENSITY, got '" + one + "'");
    preview::Light l;
    l.direction = {float(v[0]), float(v[1]), float(v[2])};
    if (v.size() == 4) l.intensity = float(v[3]);
    lights.push_back(l);
  }
  if (lights.empty() || lights.size() > 4)
    throw InvalidInput("option --light: give 1 to 4 lights separated by ';'");
  return lights;
}

std::array<float, 3> parse_color(const std::string& text, const std::string& option) {
  std::string hex = !text.empty() && text[0] == '#' ? text.substr(1) : text;
  if (hex.size() != 6 || hex.find_first_not_of("0123456789abcdefABCDEF") != std::string::npos)
    throw InvalidInput("option " + option + " must be a colour RRGGBB, got '" + text + "'");
  std::array<float, 3> c{};
  for (int i = 0; i < 3; ++i) c[i] = float(std::stoi(hex.substr(2 * i, 2), nullptr, 16)) / 255.0f;
  return c;
}

enum class OutputFormat { kPng, kSvg, kPdf };

OutputFormat output_format(const std::string& out, const std::optional<std::string>& forced) {
  std::string f = forced ? *forced : std::filesystem::path(out).extension().string();
  if (!f.empty() && f[0] == '.') f = f.substr(1);
  std::transform(f.begin(), f.end(), f.begin(), [](unsigned char c) { return std::tolower(c); });
  if (f == "png") return OutputFormat::kPng;
  if (f == "svg") return OutputFormat::kSvg;
  if (f == "pdf") return OutputFormat::kPdf;
  throw InvalidInput(out +
                     ": the output format must be png, svg or pdf (by extension or --format)");
}

// "--max-size 3", "3px" or "0.3mm" (with --dpi) -> pixels.
double parse_size_px(const std::string& text, double dpi) {
  std::string number = text;
  double scale = 1.0;
  if (text.size() > 2 && text.compare(text.size() - 2, 2, "mm") == 0) {
    number = text.substr(0, text.size() - 2);
    scale = dpi / 25.4;
  } else if (text.size() > 2 && text.compare(text.size() - 2, 2, "px") == 0) {
    number = text.substr(0, text.size() - 2);
  }
  const std::vector<double> v = split_numbers(number, "--max-size");
  if (v.size() != 1 || !(v[0] * scale >= 0.1 && v[0] * scale <= 256.0))
    throw InvalidInput("option --max-size: '" + text + "' must be 0.1 to 256 px (N, Npx or Nmm)");
  return v[0] * scale;
}

preview::ViewParams parse_view(const ArgParser& p) {
  preview::ViewParams view;
  view.width = int(p.get_int("--width", 1024, 1, preview::kMaxViewSize));
  view.height = int(p.get_int("--height", view.width, 1, preview::kMaxViewSize));
  view.azimuth_deg = p.get_double("--azimuth", 0, -1e6, 1e6);
  view.elevation_deg = p.get_double("--elevation", 0, -89.9, 89.9);
  view.distance = p.get_double("--distance", 3.0, 1e-3, 1e6);
  view.fov_deg = p.get_double("--fov", 40.0, 1.0, 170.0);
  return view;
}

preview::StippleParams parse_style(const ArgParser& p, double dpi) {
  preview::StippleParams style;
  if (auto l = p.get("--light")) style.lights = parse_lights(*l);
  style.gamma = float(p.get_double("--gamma", 1.0, 1e-3, 100.0));
  if (auto m = p.get("--max-size")) style.max_size_px = float(parse_size_px(*m, dpi));
  style.saturation = float(p.get_double("--saturation", 0.6, 0.0, 1.0));
  style.silhouettes = p.has("--silhouettes");
  style.sharp_edges = p.has("--edges");
  style.edge_angle_deg = float(p.get_double("--edge-angle", 40.0, 0.0, 179.0));
  style.depth_pass = !p.has("--transparent");
  if (auto c = p.get("--stipple-color")) style.stipple_color = parse_color(*c, "--stipple-color");
  if (auto c = p.get("--paper-color")) style.paper_color = parse_color(*c, "--paper-color");
  if (auto t = p.get("--tone")) {  // issue 11; default: both with colour, lighting without
    if (*t == "lighting")
      style.tone = preview::Tone::Lighting;
    else if (*t == "colour" || *t == "color")
      style.tone = preview::Tone::Colour;
    else if (*t == "both")
      style.tone = preview::Tone::Both;
    else
      throw InvalidInput("option --tone: '" + *t + "' is not lighting, colour or both");
  }
  style.ink_from_colour = p.has("--ink-from-colour");
  return style;
}

// Writes the picture; returns the --stats fields of the format.
nlohmann::json write_output(preview::StippleRenderer& renderer, const preview::ViewParams& view,
                            const preview::StippleParams& style, OutputFormat format,
                            const std::string& out, double dpi) {
  nlohmann::json j;
  if (format != OutputFormat::kPng) {
    const preview::StippleShapes s = renderer.shapes(view, style);
    preview::VectorParams vp;
    vp.dpi = dpi;
    vp.stipple_color = style.stipple_color;
    vp.paper_color = style.paper_color;
    preview::write_vector(
        s, vp,
        format == OutputFormat::kSvg ? preview::VectorFormat::kSvg : preview::VectorFormat::kPdf,
        out);
    j["stipples"] = s.stipples.size();  // circles written
    j["stipples_sized"] = s.sized;
    j["stipples_drawn"] = s.drawn;  // with a fragment passing the depth test: what the PNG shows
    j["edge_pieces"] = s.edges.size();
    j["render_seconds"] = s.seconds;
    return j;
  }
  preview::StippleResult r;
  if (view.width <= renderer.max_tile_size() && view.height <= renderer.max_tile_size()) {
    r = renderer.render(view, style);
    preview::write_png(r.image, out);
  } else {  // a poster: tiles, streamed to the file strip by strip
    preview::PngRowWriter png(out, view.width, view.height, dpi);
    r = renderer.render_strips(view, style,
                               [&](const preview::Image& strip, int) { png.write_rows(strip); });
    png.finish();
  }
  j["points_submitted"] = r.points_submitted;
  j["chunks_drawn"] = r.chunks_drawn;
  j["chunks_total"] = r.chunks_total;
  j["render_seconds"] = r.seconds;
  return j;
}

}  // namespace

int run_render(const Args& args) {
  ArgParser p(
      args, {"-o",           "--width",      "--height",        "--azimuth",     "--elevation",
             "--distance",   "--fov",        "--light",         "--gamma",       "--max-size",
             "--saturation", "--edge-angle", "--stipple-color", "--paper-color", "--format",
             "--dpi",        "--time",       "--clip",          "--style",       "--frames",
             "--fps",        "--tone",       "--refine-points"},
      {"--silhouettes", "--edges", "--transparent", "--stats", "--previews", "--ink-from-colour"},
      kRenderUsage);
  if (p.help_requested()) return 0;
  if (p.positional().size() != 1)
    throw InvalidInput("expected one build directory (see stipple render --help)");
  if (p.has("--previews")) {
    const preview::PreviewResult r = preview::render_previews(p.positional()[0]);
    if (p.has("--stats")) {
      nlohmann::json j = {{"preview", r.preview.string()},
                          {"thumbnail", r.thumbnail.string()},
                          {"points_submitted", r.points_submitted},
                          {"seconds", r.seconds}};
      std::printf("%s\n", j.dump().c_str());
    }
    return 0;
  }
  const auto out = p.get("-o");
  if (!out) throw InvalidInput("missing -o OUT.png|OUT.svg|OUT.pdf");
  {
    std::error_code ec;
    const auto parent = std::filesystem::absolute(*out, ec).parent_path();
    if (ec || !std::filesystem::is_directory(parent, ec))
      throw InvalidInput(*out + ": the output folder does not exist");
  }

  const double dpi = p.get_double("--dpi", 96.0, 10.0, 4800.0);
  if (is_scene_result(p.positional()[0]))  // a scene folder: scene_render_command.cpp
    return render_scene(p, parse_view(p), parse_style(p, dpi), *out);
  const OutputFormat format = output_format(*out, p.get("--format"));
  const preview::ViewParams view = parse_view(p);
  const preview::StippleParams style = parse_style(p, dpi);

  const preview::BuildDirContent content = preview::load_build_dir(p.positional()[0]);
  const TriangleMesh* mesh = content.mesh ? &*content.mesh : nullptr;
  // Finer levels on demand where the view needs more density than the file has (issue 13).
  RefinementParams refine;
  refine.max_points = p.get_int("--refine-points", refine.max_points, 0, 50000000);
  if (refine.max_points == 0) refine.max_levels = 0;
  const preview::RefinedView refined =
      preview::refine_for_view(content.points, mesh, content.info.seed, view, style, refine);
  preview::StippleRenderer renderer(refined.points, mesh);
  nlohmann::json j = write_output(renderer, view, style, format, *out, dpi);
  if (p.has("--stats")) {
    j["refined_points"] = refined.extra_points;
    j["refinement_levels"] = refined.levels;
    j["refinement_capped"] = refined.capped;
    j["refinement_seconds"] = refined.seconds;
    j["output"] = *out;
    j["width"] = view.width;
    j["height"] = view.height;
    j["points"] = content.points.size();
    j["has_mesh"] = content.mesh.has_value();
    std::printf("%s\n", j.dump().c_str());
  }
  return 0;
}

}  // namespace stipple::cli
