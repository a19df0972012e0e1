// SPDX-License-Identifier: Apache-2.0
#include "clients/cli/render/picture.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "absl/strings/str_format.h"
#include "clients/cli/render/faces.h"
#include "clients/cli/render/surface.h"
#include "core/status_macros.h"

namespace meshadapt::render {
namespace {

constexpr double kTitleHeight = 34;
constexpr double kLegendHeight = 56;
constexpr double kMargin = 14;

struct Box {
  double x0 = std::numeric_limits<double>::infinity(), y0 = x0;
  double x1 = -std::numeric_limits<double>::infinity(), y1 = x1;
  void Add(double x, double y) {
    x0 = std::min(x0, x);
    x1 = std::max(x1, x);
    y0 = std::min(y0, y);
    y1 = std::max(y1, y);
  }
};

void SetColor(cairo_t* cr, const Rgb& c) { cairo_set_source_rgb(cr, c.r, c.g, c.b); }

void DrawLegend(cairo_t* cr, const Legend& legend, double width, double top) {
  const double mid = top + kLegendHeight / 2;
  cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
  if (legend.continuous) {
    const double bar_w = std::min(360.0, width * 0.45), bar_h = 14;
    const double x0 = (width - bar_w) / 2 + 40, y0 = mid - bar_h - 2;
    DrawText(cr, legend.title, x0 - 12, y0 + bar_h / 2, 14, 1, 0.5);
    cairo_pattern_t* gradient = cairo_pattern_create_linear(x0, 0, x0 + bar_w, 0);
    constexpr int kStops = 5;  // the colour map's stops: linear between them, as QualityColor is
    for (int i = 0; i <= kStops; ++i) {
      const Rgb c = QualityColor(static_cast<double>(i) / kStops);
      cairo_pattern_add_color_stop_rgb(gradient, static_cast<double>(i) / kStops, c.r, c.g, c.b);
    }
    cairo_rectangle(cr, x0, y0, bar_w, bar_h);
    cairo_set_source(cr, gradient);
    cairo_fill_preserve(cr);
    cairo_pattern_destroy(gradient);
    cairo_set_source_rgb(cr, 0.3, 0.3, 0.3);
    cairo_set_line_width(cr, 1);
    cairo_stroke(cr);
    cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
    DrawText(cr, absl::StrFormat("min %.3f", legend.min), x0, y0 + bar_h + 6, 13, 0, 0);
    DrawText(cr, absl::StrFormat("max %.3f", legend.max), x0 + bar_w, y0 + bar_h + 6, 13, 1, 0);
    return;
  }
  // Swatches in one centred row: title, then [colour] label ...
  constexpr double kSwatch = 16, kGap = 8, kSpace = 22;
  cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, 14);
  auto advance = [cr](const std::string& s) {
    cairo_text_extents_t e;
    cairo_text_extents(cr, s.c_str(), &e);
    return e.x_advance;
  };
  double total = advance(legend.title) + kSpace;
  for (const auto& [label, color] : legend.swatches) total += kSwatch + kGap + advance(label) + kSpace;
  double x = std::max(kMargin, (width - total) / 2);
  DrawText(cr, legend.title, x, mid, 14, 0, 0.5);
  x += advance(legend.title) + kSpace;
  for (const auto& [label, color] : legend.swatches) {
    cairo_rectangle(cr, x, mid - kSwatch / 2, kSwatch, kSwatch);
    SetColor(cr, color);
    cairo_fill_preserve(cr);
    cairo_set_source_rgb(cr, 0.3, 0.3, 0.3);
    cairo_set_line_width(cr, 1);
    cairo_stroke(cr);
    x += kSwatch + kGap;
    cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
    DrawText(cr, label, x, mid, 14, 0, 0.5);
    x += advance(label) + kSpace;
  }
}

}  // namespace

absl::Status DrawMeshPicture(const std::string& path, int width, int height, const std::vector<Panel>& panels,
                             const Legend& legend, const Camera& camera, int* drawn_height) {
  if (panels.empty()) return absl::InvalidArgumentError("nothing to draw");
  const double panel_w = static_cast<double>(width) / panels.size();
  std::vector<std::vector<ScreenFace>> faces;
  std::vector<Box> boxes(panels.size());
  double aspect = 0;  // the tallest panel's height / width
  for (size_t i = 0; i < panels.size(); ++i) {
    ASSIGN_OR_RETURN(std::vector<ScreenFace> f, VisibleFaces(*panels[i].mesh, camera));
    for (const ScreenFace& s : f) {
      for (int k = 0; k < 4; ++k) boxes[i].Add(s.xy[2 * k], s.xy[2 * k + 1]);
    }
    if (!f.empty())
      aspect = std::max(aspect, (boxes[i].y1 - boxes[i].y0) / std::max(boxes[i].x1 - boxes[i].x0, 1e-300));
    faces.push_back(std::move(f));
  }
  // height 0: as tall as the meshes need at this width (within [240, 3/4 x width]).
  if (height <= 0) {
    const double mesh_h = aspect * (panel_w - 2 * kMargin) + 2 * kMargin;
    height = static_cast<int>(
        std::clamp(std::ceil(mesh_h + kTitleHeight + kLegendHeight), 240.0, std::max(240.0, 0.75 * width)));
  }
  const double panel_h = height - kTitleHeight - kLegendHeight;
  if (panel_w < 4 * kMargin || panel_h < 4 * kMargin) {
    return absl::InvalidArgumentError(
        absl::StrFormat("--size %dx%d leaves no room for the mesh (at least %dx%d)", width, height,
                        static_cast<int>(4 * kMargin * panels.size()) + 1,
                        static_cast<int>(kTitleHeight + kLegendHeight + 4 * kMargin) + 1));
  }
  double scale = std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < panels.size(); ++i) {
    if (faces[i].empty()) continue;
    const double bw = std::max(boxes[i].x1 - boxes[i].x0, 1e-300), bh = std::max(boxes[i].y1 - boxes[i].y0, 1e-300);
    scale = std::min(scale, std::min((panel_w - 2 * kMargin) / bw, (panel_h - 2 * kMargin) / bh));
  }
  if (!std::isfinite(scale)) scale = 1;
  if (drawn_height != nullptr) *drawn_height = height;
  ASSIGN_OR_RETURN(Canvas canvas, Canvas::Create(path, width, height));
  cairo_t* cr = canvas.cr();
  cairo_set_line_join(cr, CAIRO_LINE_JOIN_ROUND);
  for (size_t i = 0; i < panels.size(); ++i) {
    const double left = i * panel_w;
    cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
    DrawText(cr, panels[i].title, left + panel_w / 2, kTitleHeight / 2, 17, 0.5, 0.5, /*bold=*/true);
    const std::vector<ScreenFace>& f = faces[i];
    if (f.empty()) continue;
    // Screen y grows downwards; the mesh is centred in its panel.
    const Box& b = boxes[i];
    const double ox = left + panel_w / 2 - scale * (b.x0 + b.x1) / 2;
    const double oy = kTitleHeight + panel_h / 2 + scale * (b.y0 + b.y1) / 2;
    // Edges thin enough for small cells: a tenth of the typical projected edge, within [0.2, 1.2] px.
    std::vector<double> lengths;
    for (size_t k = 0; k < f.size(); k += std::max<size_t>(1, f.size() / 512)) {
      lengths.push_back(scale * std::hypot(f[k].xy[2] - f[k].xy[0], f[k].xy[3] - f[k].xy[1]));
    }
    std::nth_element(lengths.begin(), lengths.begin() + lengths.size() / 2, lengths.end());
    const double line = std::clamp(0.1 * lengths[lengths.size() / 2], 0.2, 1.2);
    cairo_set_line_width(cr, line);
    for (const ScreenFace& s : f) {
      for (int k = 0; k < 4; ++k) {
        const double x = ox + scale * s.xy[2 * k], y = oy - scale * s.xy[2 * k + 1];
        if (k == 0) {
          cairo_move_to(cr, x, y);
        } else {
          cairo_line_to(cr, x, y);
        }
      }
      cairo_close_path(cr);
      SetColor(cr, Shade(panels[i].cell_colors[s.cell], s.light));
      cairo_fill_preserve(cr);
      cairo_set_source_rgba(cr, 0.12, 0.12, 0.14, 0.75);
      cairo_stroke(cr);
    }
  }
  DrawLegend(cr, legend, width, height - kLegendHeight);
  return canvas.Finish();
}

}  // namespace meshadapt::render
