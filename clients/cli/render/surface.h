// SPDX-License-Identifier: Apache-2.0
// A cairo drawing surface chosen by the output path's extension: .png (raster), .svg or .pdf (vector).
#ifndef MESHADAPT_CLIENTS_CLI_RENDER_SURFACE_H_
#define MESHADAPT_CLIENTS_CLI_RENDER_SURFACE_H_

#include <cairo.h>

#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"

namespace meshadapt::render {

enum class ImageFormat { kPng, kSvg, kPdf };

// .png, .svg or .pdf (case-insensitive); INVALID_ARGUMENT naming the path otherwise.
absl::StatusOr<ImageFormat> ImageFormatFromPath(absl::string_view path);

// Owns a surface and its context, width x height pixels (points for SVG / PDF) on a white background.
class Canvas {
 public:
  // PERMISSION_DENIED / INVALID_ARGUMENT when the file cannot be created or the size is not positive.
  static absl::StatusOr<Canvas> Create(const std::string& path, int width, int height);
  Canvas(Canvas&& other) noexcept;
  Canvas& operator=(Canvas&&) = delete;
  Canvas(const Canvas&) = delete;
  ~Canvas();

  cairo_t* cr() const { return cr_; }
  int width() const { return width_; }
  int height() const { return height_; }

  // Writes the file (PNG) or finishes it (SVG, PDF); the error names the path.
  absl::Status Finish();

 private:
  Canvas(std::string path, ImageFormat format, cairo_surface_t* surface, int width, int height);
  std::string path_;
  ImageFormat format_;
  cairo_surface_t* surface_ = nullptr;
  cairo_t* cr_ = nullptr;
  int width_ = 0, height_ = 0;
};

// Text helpers for the titles, legends and axes: sans-serif at `size` pixels, anchored by (ax, ay) in
// [0, 1] of the text's box (0, 0: top left; 0.5, 1: bottom centre...).
void DrawText(cairo_t* cr, absl::string_view text, double x, double y, double size, double ax, double ay,
              bool bold = false);

}  // namespace meshadapt::render

#endif  // MESHADAPT_CLIENTS_CLI_RENDER_SURFACE_H_
