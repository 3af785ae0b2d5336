#include "preview/vector_output.h"

#include <cairo-pdf.h>
#include <cairo.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <system_error>

#include "errors/errors.h"
#include "preview/atomic_file.h"

namespace stipple::preview {
namespace {

namespace fs = std::filesystem;

// The 8-bit colour GL writes for a float colour.
std::string hex_color(const std::array<float, 3>& c) {
  char buf[8];
  auto b = [](float v) { return int(std::lround(std::clamp(v, 0.0f, 1.0f) * 255.0f)); };
  std::snprintf(buf, sizeof buf, "#%02x%02x%02x", b(c[0]), b(c[1]), b(c[2]));
  return buf;
}

// Below half a pixel a stipple is drawn as GL draws it: radius 0.5, fainter, with the same ink.
constexpr float kMinRadius = 0.5f;
float drawn_radius(const Stipple& d) { return std::max(d.radius, kMinRadius); }
float opacity(const Stipple& d) {
  const float r = drawn_radius(d);
  return d.radius * d.radius / (r * r);
}

struct FileCloser {
  void operator()(std::FILE* f) const {
    if (f) std::fclose(f);
  }
};

void write_svg(const StippleShapes& s, const VectorParams& p, const fs::path& path) {
  std::unique_ptr<std::FILE, FileCloser> f(std::fopen(path.c_str(), "wb"));
  if (!f) throw Internal(path.string() + ": cannot write SVG");
  std::FILE* o = f.get();
  const double mm = 25.4 / p.dpi;
  std::fprintf(o,
               "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
               "<svg xmlns=\"http://www.w3.org/2000/svg\" version=\"1.1\" width=\"%.3fmm\" "
               "height=\"%.3fmm\" viewBox=\"0 0 %d %d\">\n"
               "<rect width=\"%d\" height=\"%d\" fill=\"%s\"/>\n<g fill=\"%s\">\n",
               s.width * mm, s.height * mm, s.width, s.height, s.width, s.height,
               hex_color(p.paper_color).c_str(), hex_color(p.stipple_color).c_str());
  for (const Stipple& d : s.stipples) {
    // Ink from colour: each circle its own fill (the group's is the stipple colour).
    const std::string fill = s.coloured ? " fill=\"" + hex_color(d.colour) + "\"" : std::string();
    if (d.radius < kMinRadius)
      std::fprintf(o, "<circle cx=\"%.2f\" cy=\"%.2f\" r=\"%.2f\"%s fill-opacity=\"%.3f\"/>\n", d.x,
                   d.y, drawn_radius(d), fill.c_str(), opacity(d));
    else
      std::fprintf(o, "<circle cx=\"%.2f\" cy=\"%.2f\" r=\"%.2f\"%s/>\n", d.x, d.y, d.radius,
                   fill.c_str());
  }
  std::fputs("</g>\n", o);
  if (!s.edges.empty()) {
    std::fprintf(o, "<path fill=\"none\" stroke=\"%s\" stroke-width=\"%.2f\" d=\"",
                 hex_color(p.stipple_color).c_str(), p.edge_width_px);
    for (const EdgeSegment& e : s.edges)
      std::fprintf(o, "M%.2f %.2fL%.2f %.2f", e.x0, e.y0, e.x1, e.y1);
    std::fputs("\"/>\n", o);
  }
  std::fputs("</svg>\n", o);
  if (std::ferror(o) || std::fclose(f.release()) != 0)
    throw Internal(path.string() + ": cannot write SVG");
}

void write_pdf(const StippleShapes& s, const VectorParams& p, const fs::path& path) {
  const double pt = 72.0 / p.dpi;
  cairo_surface_t* surface = cairo_pdf_surface_create(path.c_str(), s.width * pt, s.height * pt);
  cairo_t* cr = cairo_create(surface);
  cairo_scale(cr, pt, pt);  // draw in pixels
  const auto& paper = p.paper_color;
  const auto& ink = p.stipple_color;
  cairo_set_source_rgb(cr, paper[0], paper[1], paper[2]);
  cairo_paint(cr);
  for (const Stipple& d : s.stipples) {
    const auto& c = s.coloured ? d.colour : ink;  // ink from colour: the stipple's own
    cairo_set_source_rgba(cr, c[0], c[1], c[2], opacity(d));
    cairo_arc(cr, d.x, d.y, drawn_radius(d), 0, 2 * M_PI);
    cairo_fill(cr);
  }
  if (!s.edges.empty()) {
    cairo_set_source_rgb(cr, ink[0], ink[1], ink[2]);
    cairo_set_line_width(cr, p.edge_width_px);
    for (const EdgeSegment& e : s.edges) {
      cairo_move_to(cr, e.x0, e.y0);
      cairo_line_to(cr, e.x1, e.y1);
    }
    cairo_stroke(cr);
  }
  cairo_show_page(cr);
  const cairo_status_t status = cairo_status(cr);
  cairo_destroy(cr);
  cairo_surface_finish(surface);
  const cairo_status_t finished = cairo_surface_status(surface);
  cairo_surface_destroy(surface);
  if (status != CAIRO_STATUS_SUCCESS || finished != CAIRO_STATUS_SUCCESS)
    throw Internal(path.string() + ": cannot write PDF: " +
                   cairo_status_to_string(status != CAIRO_STATUS_SUCCESS ? status : finished));
}

}  // namespace

void write_vector(const StippleShapes& shapes, const VectorParams& params, VectorFormat format,
                  const fs::path& path) {
  if (shapes.width <= 0 || shapes.height <= 0 || !(params.dpi > 0))
    throw Internal("write_vector: empty page or dpi <= 0");
  const fs::path tmp = detail::temp_path(path);
  try {
    if (format == VectorFormat::kSvg)
      write_svg(shapes, params, tmp);
    else
      write_pdf(shapes, params, tmp);
  } catch (...) {
    std::error_code ec;
    fs::remove(tmp, ec);
    throw;
  }
  detail::commit_temp(path, format == VectorFormat::kSvg ? "SVG" : "PDF");
}

}  // namespace stipple::preview
