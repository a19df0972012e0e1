// SPDX-License-Identifier: Apache-2.0
#include "clients/cli/render/histogram_plot.h"

#include <algorithm>
#include <cmath>

#include "absl/strings/str_format.h"
#include "clients/cli/render/color_map.h"
#include "clients/cli/render/surface.h"
#include "core/status_macros.h"

namespace meshadapt::render {
namespace {

constexpr double kBinWidth = 0.05;

// A "nice" tick step (1, 2 or 5 x 10^k) giving about `ticks` ticks up to `max`.
double TickStep(double max, int ticks) {
  const double raw = std::max(max, 1.0) / ticks;
  const double p = std::pow(10, std::floor(std::log10(raw)));
  for (double m : {1.0, 2.0, 5.0}) {
    if (m * p >= raw) return m * p;
  }
  return 10 * p;
}

}  // namespace

absl::Status DrawHistogramPlot(const std::string& path, int width, int height, const std::vector<Series>& series) {
  double lo = 1;
  for (const Series& s : series) {
    for (double v : s.values) lo = std::min(lo, v);
  }
  lo = std::max(-1.0, std::min(1 - kBinWidth, std::floor(lo / kBinWidth + 1e-9) * kBinWidth));
  const int bins = static_cast<int>(std::lround((1 - lo) / kBinWidth));
  std::vector<std::vector<int64_t>> counts(series.size(), std::vector<int64_t>(bins, 0));
  int64_t top = 1;
  for (size_t i = 0; i < series.size(); ++i) {
    for (double v : series[i].values) {
      const int b = std::clamp(static_cast<int>(std::floor((v - lo) / kBinWidth)), 0, bins - 1);
      top = std::max(top, ++counts[i][b]);
    }
  }
  ASSIGN_OR_RETURN(Canvas canvas, Canvas::Create(path, width, height));
  cairo_t* cr = canvas.cr();
  const double left = 78, right = width - 24.0, plot_top = 56, bottom = height - 62.0;
  if (right - left < 40 || bottom - plot_top < 40) return absl::InvalidArgumentError("the plot size is too small");
  const double step = TickStep(static_cast<double>(top), 5);
  const double ymax = std::ceil(top / step) * step;
  auto x_of = [&](double q) { return left + (q - lo) / (1 - lo) * (right - left); };
  auto y_of = [&](double n) { return bottom - n / ymax * (bottom - plot_top); };
  // Grid lines and y ticks.
  cairo_set_line_width(cr, 1);
  for (double n = 0; n <= ymax + 1e-9; n += step) {
    cairo_set_source_rgb(cr, 0.88, 0.88, 0.88);
    cairo_move_to(cr, left, std::round(y_of(n)) + 0.5);
    cairo_line_to(cr, right, std::round(y_of(n)) + 0.5);
    cairo_stroke(cr);
    cairo_set_source_rgb(cr, 0.15, 0.15, 0.15);
    DrawText(cr, absl::StrFormat("%.0f", n), left - 8, y_of(n), 12, 1, 0.5);
  }
  // Bars: series side by side within each bin.
  const double bin_px = (right - left) / bins;
  const double bar = 0.8 * bin_px / std::max<size_t>(1, series.size());
  for (size_t i = 0; i < series.size(); ++i) {
    const Rgb c = CategoryColor(static_cast<int>(i));
    for (int b = 0; b < bins; ++b) {
      if (counts[i][b] == 0) continue;
      const double x = x_of(lo + b * kBinWidth) + 0.1 * bin_px + i * bar;
      cairo_rectangle(cr, x, y_of(static_cast<double>(counts[i][b])), bar,
                      bottom - y_of(static_cast<double>(counts[i][b])));
      cairo_set_source_rgb(cr, c.r, c.g, c.b);
      cairo_fill(cr);
    }
  }
  // Axes, x ticks every 0.1 (0.2 on a wide range), labels.
  cairo_set_source_rgb(cr, 0.15, 0.15, 0.15);
  cairo_move_to(cr, left, plot_top);
  cairo_line_to(cr, left, bottom);
  cairo_line_to(cr, right, bottom);
  cairo_stroke(cr);
  const double xtick = 1 - lo > 1.01 ? 0.2 : 0.1;
  for (double q = 1; q >= lo - 1e-9; q -= xtick) {
    cairo_move_to(cr, x_of(q), bottom);
    cairo_line_to(cr, x_of(q), bottom + 5);
    cairo_stroke(cr);
    DrawText(cr, absl::StrFormat("%.1f", std::abs(q) < 1e-9 ? 0.0 : q), x_of(q), bottom + 8, 12, 0.5, 0);
  }
  DrawText(cr, "scaled Jacobian", (left + right) / 2, height - 22.0, 14, 0.5, 0.5);
  cairo_save(cr);
  cairo_translate(cr, 20, (plot_top + bottom) / 2);
  cairo_rotate(cr, -M_PI / 2);
  DrawText(cr, "cells", 0, 0, 14, 0.5, 0.5);
  cairo_restore(cr);
  DrawText(cr, "Cell quality before and after coarsening", (left + right) / 2, 20, 16, 0.5, 0.5, /*bold=*/true);
  // Legend, top left inside the plot (the bars crowd towards quality 1, on the right).
  double y = plot_top + 10;
  for (size_t i = 0; i < series.size(); ++i, y += 22) {
    const Rgb c = CategoryColor(static_cast<int>(i));
    cairo_rectangle(cr, left + 14, y, 16, 14);
    cairo_set_source_rgb(cr, c.r, c.g, c.b);
    cairo_fill(cr);
    cairo_set_source_rgb(cr, 0.15, 0.15, 0.15);
    DrawText(cr, series[i].label, left + 38, y + 7, 13, 0, 0.5);
  }
  return canvas.Finish();
}

}  // namespace meshadapt::render
