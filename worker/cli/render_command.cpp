// `stipple render DIR -o OUT.png [view and style options]`: any view of a build directory as a
// stipple drawing (the server's on-demand preview spawns this).
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli/arg_parser.h"
#include "cli/commands.h"
#include "errors/errors.h"
#include "preview/previews.h"
#include "preview/stipple_renderer.h"

namespace stipple::cli {
namespace {

constexpr const char* kRenderUsage =
    "usage: stipple render DIR -o OUT.png [--width W] [--height H] [--azimuth DEG]\n"
    "         [--elevation DEG] [--distance RADII] [--fov DEG] [--light X,Y,Z[,I][;X,Y,Z[,I]...]]\n"
    "         [--gamma G] [--max-size PX] [--saturation S] [--silhouettes] [--edges]\n"
    "         [--edge-angle DEG] [--transparent] [--stipple-color RRGGBB] [--paper-color RRGGBB]\n"
    "         [--stats]\n"
    "       stipple render DIR --previews [--stats]   (re)writes DIR/preview.png and "
    "thumbnail.png\n";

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

}  // namespace

int run_render(const Args& args) {
  ArgParser p(
      args,
      {"-o", "--width", "--height", "--azimuth", "--elevation", "--distance", "--fov", "--light",
       "--gamma", "--max-size", "--saturation", "--edge-angle", "--stipple-color", "--paper-color"},
      {"--silhouettes", "--edges", "--transparent", "--stats", "--previews", "--help"});
  if (p.has("--help")) {
    std::fputs(kRenderUsage, stdout);
    return 0;
  }
  if (p.positional().size() != 1)
    throw InvalidInput(std::string("expected one build directory\n") + kRenderUsage);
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
  if (!out) throw InvalidInput("missing -o OUT.png");
  {
    std::error_code ec;
    const auto parent = std::filesystem::absolute(*out, ec).parent_path();
    if (ec || !std::filesystem::is_directory(parent, ec))
      throw InvalidInput(*out + ": the output folder does not exist");
  }

  preview::ViewParams view;
  view.width = int(p.get_int("--width", 1024, 1, 8192));
  view.height = int(p.get_int("--height", view.width, 1, 8192));
  view.azimuth_deg = p.get_double("--azimuth", 0, -1e6, 1e6);
  view.elevation_deg = p.get_double("--elevation", 0, -89.9, 89.9);
  view.distance = p.get_double("--distance", 3.0, 1e-3, 1e6);
  view.fov_deg = p.get_double("--fov", 40.0, 1.0, 170.0);

  preview::StippleParams style;
  if (auto l = p.get("--light")) style.lights = parse_lights(*l);
  style.gamma = float(p.get_double("--gamma", 1.0, 1e-3, 100.0));
  style.max_size_px = float(p.get_double("--max-size", 3.0, 0.1, 256.0));
  style.saturation = float(p.get_double("--saturation", 0.6, 0.0, 1.0));
  style.silhouettes = p.has("--silhouettes");
  style.sharp_edges = p.has("--edges");
  style.edge_angle_deg = float(p.get_double("--edge-angle", 40.0, 0.0, 179.0));
  style.depth_pass = !p.has("--transparent");
  if (auto c = p.get("--stipple-color")) style.stipple_color = parse_color(*c, "--stipple-color");
  if (auto c = p.get("--paper-color")) style.paper_color = parse_color(*c, "--paper-color");

  const preview::BuildDirContent content = preview::load_build_dir(p.positional()[0]);
  preview::StippleRenderer renderer(content.points, content.mesh ? &*content.mesh : nullptr);
  const preview::StippleResult r = renderer.render(view, style);
  preview::write_png(r.image, *out);
  if (p.has("--stats")) {
    nlohmann::json j = {{"output", *out},
                        {"width", view.width},
                        {"height", view.height},
                        {"points", content.points.size()},
                        {"points_submitted", r.points_submitted},
                        {"chunks_drawn", r.chunks_drawn},
                        {"chunks_total", r.chunks_total},
                        {"render_seconds", r.seconds},
                        {"has_mesh", content.mesh.has_value()}};
    std::printf("%s\n", j.dump().c_str());
  }
  return 0;
}

}  // namespace stipple::cli
