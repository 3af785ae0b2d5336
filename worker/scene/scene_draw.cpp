// Layers as passes, each a StippleRenderer whose mesh carries two zero-area "anchor" triangles at
// the corners of the frame box (they draw nothing, but give every pass the same bounding sphere
// and so the same camera):
//   stipples of stippled objects, depth-tested against the opaque (stippled and shaded) objects;
//   stipples of transparent objects: where an opaque object covers the pixel, their front-facing
//     stipples depth-tested against it, elsewhere all their stipples, back ones too;
//   shaded objects: the grey Lambert view of the opaque objects, kept where it differs from the
//     view of the stippled objects alone (there a shaded object is in front).
// The passes are multiplied on the paper (ink darkens, as stipples over a grey polygon do).
#include "scene/scene_draw.h"

#include <algorithm>
#include <cmath>
#include <optional>

#include "errors/errors.h"

namespace stipple {
namespace {

using preview::Image;

TriangleMesh anchored_mesh(const SceneFrame& f, const std::vector<ObjectStyle>& styles,
                           std::initializer_list<ObjectStyle> keep, const Box& box) {
  TriangleMesh m;
  m.positions = {box[0], box[0], box[0], box[1], box[1], box[1]};
  m.triangles = {{0, 1, 2}, {3, 4, 5}};
  std::vector<uint32_t> index(f.mesh.positions.size(), UINT32_MAX);
  for (size_t k = 0; k + 1 < f.face_begin.size(); ++k) {
    if (std::find(keep.begin(), keep.end(), styles[k]) == keep.end()) continue;
    for (uint32_t t = f.face_begin[k]; t < f.face_begin[k + 1]; ++t) {
      std::array<uint32_t, 3> tri;
      for (size_t c = 0; c < 3; ++c) {
        uint32_t& v = index[f.mesh.triangles[t][c]];
        if (v == UINT32_MAX) {
          v = uint32_t(m.positions.size());
          m.positions.push_back(f.mesh.positions[f.mesh.triangles[t][c]]);
        }
        tri[c] = v;
      }
      m.triangles.push_back(tri);
    }
  }
  return m;
}

// The points of the objects whose style is `style`, sorted by radius (the renderer's order).
std::optional<PointHierarchy> points_of(const SceneFrame& f, const std::vector<ObjectStyle>& styles,
                                        ObjectStyle style) {
  SceneFrame part;
  part.point_begin = {0};
  for (size_t k = 0; k + 1 < f.point_begin.size(); ++k) {
    if (styles[k] != style) continue;
    const uint32_t b = f.point_begin[k], e = f.point_begin[k + 1];
    auto take = [&](auto& to, const auto& from) {
      to.insert(to.end(), from.begin() + b, from.begin() + e);
    };
    take(part.points.position, f.points.position);
    take(part.points.normal, f.points.normal);
    take(part.points.radius, f.points.radius);
    take(part.points.level, f.points.level);
    take(part.points.face, f.points.face);
    take(part.points.uv, f.points.uv);
    if (f.points.albedo.size() == f.points.size() && f.points.colour.size() == f.points.size()) {
      take(part.points.albedo, f.points.albedo);  // issue 11: the tone follows the colour
      take(part.points.colour, f.points.colour);
    }
    part.point_begin.push_back(uint32_t(part.points.size()));
  }
  if (part.points.size() == 0) return std::nullopt;
  return sorted_by_radius(part);
}

Image stipple_pass(const PointHierarchy& points, const TriangleMesh& mesh,
                   const preview::ViewParams& view, preview::StippleParams p, bool depth) {
  p.depth_pass = depth;
  p.cpu_culling = false;  // radii are stretched per frame: the prefix bound is not the rest one
  preview::StippleRenderer r(points, &mesh);
  return r.render(view, p).image;
}

Image shaded_pass(const TriangleMesh& mesh, const PointHierarchy& any_points,
                  const preview::ViewParams& view, const preview::StippleParams& p) {
  preview::StippleRenderer r(any_points, &mesh);
  return r.render_shaded(view, p);
}

bool is_paper(const Image& im, size_t px, const std::array<uint8_t, 3>& paper) {
  for (size_t c = 0; c < 3; ++c)
    if (std::abs(int(im.rgba[4 * px + c]) - int(paper[c])) > 1) return false;
  return true;
}

}  // namespace

ObjectStyle object_style_named(std::string_view name) {
  if (name == "stippled") return ObjectStyle::Stippled;
  if (name == "transparent") return ObjectStyle::Transparent;
  if (name == "shaded") return ObjectStyle::Shaded;
  if (name == "hidden") return ObjectStyle::Hidden;
  throw InvalidInput("style '" + std::string(name.substr(0, 40)) +
                     "' is not one of stippled, transparent, shaded, hidden");
}

std::vector<ObjectStyle> parse_object_styles(std::string_view text,
                                             const std::vector<std::string>& names,
                                             const std::vector<std::string>& defaults) {
  std::vector<ObjectStyle> styles(names.size(), ObjectStyle::Stippled);
  for (size_t k = 0; k < styles.size() && k < defaults.size(); ++k)
    if (!defaults[k].empty()) styles[k] = object_style_named(defaults[k]);
  while (!text.empty()) {
    const size_t comma = text.find(',');
    const std::string_view item = text.substr(0, comma);
    text = comma == std::string_view::npos ? std::string_view() : text.substr(comma + 1);
    const size_t eq = item.rfind('=');
    if (eq == std::string_view::npos)
      throw InvalidInput("--style: '" + std::string(item.substr(0, 80)) + "' is not NAME=STYLE");
    const std::string_view name = item.substr(0, eq);
    const auto it = std::find(names.begin(), names.end(), name);
    if (it == names.end()) {
      std::string known;
      for (const auto& n : names) known += (known.empty() ? "" : ", ") + n;
      throw InvalidInput("--style: no object '" + std::string(name.substr(0, 80)) +
                         "' (the objects: " + known + ")");
    }
    styles[size_t(it - names.begin())] = object_style_named(item.substr(eq + 1));
  }
  return styles;
}

Box clip_box(const Scene& scene, int clip, int samples) {
  Box box{{{1e30f, 1e30f, 1e30f}, {-1e30f, -1e30f, -1e30f}}};
  const int n = clip < 0 ? 1 : std::max(samples, 2);
  for (int i = 0; i < n; ++i) {
    PoseParams at{clip, clip < 0 ? 0.0 : scene.clips.duration[size_t(clip)] * i / (n - 1)};
    for (const auto& p : evaluate_scene(scene, at).positions)
      for (size_t e = 0; e < 3; ++e) {
        box[0][e] = std::min(box[0][e], float(p[e]));
        box[1][e] = std::max(box[1][e], float(p[e]));
      }
  }
  return box;
}

Image draw_scene_frame(const SceneFrame& frame, const Box& box, const preview::ViewParams& view,
                       const SceneDrawParams& params) {
  std::vector<ObjectStyle> styles = params.styles;
  styles.resize(frame.point_begin.size() - 1, ObjectStyle::Stippled);
  using S = ObjectStyle;
  const TriangleMesh opaque = anchored_mesh(frame, styles, {S::Stippled, S::Shaded}, box);
  const TriangleMesh stippled_mesh = anchored_mesh(frame, styles, {S::Stippled}, box);
  const TriangleMesh anchors = anchored_mesh(frame, styles, {}, box);
  const auto stippled = points_of(frame, styles, S::Stippled);
  const auto transparent = points_of(frame, styles, S::Transparent);
  preview::StippleParams sp = params.stipple;
  // One fade range for every pass: the whole scene's, not each pass's share of the levels.
  if (sp.fade == 0.0f)
    sp.fade = preview::fade_from_level_counts(preview::level_counts_of(frame.points));
  std::array<uint8_t, 3> paper;
  for (size_t c = 0; c < 3; ++c)
    paper[c] = uint8_t(std::lround(std::clamp(sp.paper_color[c], 0.0f, 1.0f) * 255));

  Image out;
  out.width = view.width;
  out.height = view.height;
  out.rgba.assign(size_t(view.width) * view.height * 4, 255);
  for (size_t px = 0; px < size_t(view.width) * view.height; ++px)
    for (size_t c = 0; c < 3; ++c) out.rgba[4 * px + c] = paper[c];
  // Any points will do for the shaded views (they draw the mesh only).
  const PointHierarchy* any = stippled ? &*stippled : transparent ? &*transparent : nullptr;
  PointHierarchy one;
  if (!any) {
    one.resize(1);
    one.position[0] = box[0];
    one.normal[0] = {0, 0, 1};
    one.radius[0] = 1e-6f;
    any = &one;
  }
  const bool has_shaded = std::find(styles.begin(), styles.end(), S::Shaded) != styles.end();
  // Where an opaque object covers the picture (only needed by the shaded and transparent passes).
  const Image cover = has_shaded || transparent ? shaded_pass(opaque, *any, view, sp) : out;
  if (has_shaded) {
    const Image behind = shaded_pass(stippled_mesh, *any, view, sp);
    for (size_t px = 0; px < size_t(view.width) * view.height; ++px)
      if (!is_paper(cover, px, paper) &&
          !std::equal(&cover.rgba[4 * px], &cover.rgba[4 * px + 3], &behind.rgba[4 * px]))
        std::copy(&cover.rgba[4 * px], &cover.rgba[4 * px + 3], &out.rgba[4 * px]);
  }
  auto multiply = [&](const Image& layer, const Image* elsewhere) {
    for (size_t px = 0; px < size_t(view.width) * view.height; ++px) {
      const Image& src = elsewhere && is_paper(cover, px, paper) ? *elsewhere : layer;
      for (size_t c = 0; c < 3; ++c) {
        const double f = paper[c] > 0 ? double(src.rgba[4 * px + c]) / paper[c] : 1.0;
        out.rgba[4 * px + c] = uint8_t(std::lround(std::min(255.0, out.rgba[4 * px + c] * f)));
      }
    }
  };
  if (stippled) multiply(stipple_pass(*stippled, opaque, view, sp, true), nullptr);
  if (transparent) {
    const Image all = stipple_pass(*transparent, anchors, view, sp, false);
    multiply(stipple_pass(*transparent, opaque, view, sp, true), &all);
  }
  return out;
}

void write_scene_previews(const std::filesystem::path& dir) {
  const SceneResult result = read_scene_result(dir);
  const Scene& s = result.scene;
  const int clip = s.clips.size() > 0 ? 0 : -1;
  const Box box = clip_box(s, clip);
  SceneAnimator animator(result);
  SceneDrawParams params;  // the styles the build chose (stippled where it named none)
  params.styles = parse_object_styles("", s.objects.name, result.styles);
  std::vector<Image> views;
  for (int i = 0; i < 3; ++i) {
    preview::ViewParams v;
    if (clip < 0) v.azimuth_deg = 45.0 * i;  // no clip: three sides of the rest pose
    const double t = clip < 0 ? 0.0 : s.clips.duration[size_t(clip)] * i / 3.0;
    views.push_back(draw_scene_frame(animator.frame({clip, t}), box, v, params));
  }
  preview::write_png(preview::side_by_side(views, {255, 255, 255}), dir / "preview.png");
  preview::ViewParams small;
  small.width = small.height = 256;
  preview::write_png(draw_scene_frame(animator.frame({clip, 0.0}), box, small, params),
                     dir / "thumbnail.png");
}

}  // namespace stipple
