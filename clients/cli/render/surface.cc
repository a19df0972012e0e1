// SPDX-License-Identifier: Apache-2.0
#include "clients/cli/render/surface.h"

#include <cairo-pdf.h>
#include <cairo-svg.h>

#include <string>
#include <utility>

#include "absl/strings/ascii.h"
#include "absl/strings/str_cat.h"

namespace meshadapt::render {

absl::StatusOr<ImageFormat> ImageFormatFromPath(absl::string_view path) {
  const size_t dot = path.rfind('.');
  const std::string ext = dot == absl::string_view::npos ? "" : absl::AsciiStrToLower(path.substr(dot));
  if (ext == ".png") return ImageFormat::kPng;
  if (ext == ".svg") return ImageFormat::kSvg;
  if (ext == ".pdf") return ImageFormat::kPdf;
  return absl::InvalidArgumentError(
      absl::StrCat(path, ": unknown picture extension '", ext, "'; expected .png, .svg or .pdf"));
}

absl::StatusOr<Canvas> Canvas::Create(const std::string& path, int width, int height) {
  const absl::StatusOr<ImageFormat> format = ImageFormatFromPath(path);
  if (!format.ok()) return format.status();
  if (width <= 0 || height <= 0) return absl::InvalidArgumentError("the picture size must be positive");
  cairo_surface_t* surface = nullptr;
  switch (*format) {
    case ImageFormat::kPng:
      surface = cairo_image_surface_create(CAIRO_FORMAT_ARGB32, width, height);
      break;
    case ImageFormat::kSvg:
      surface = cairo_svg_surface_create(path.c_str(), width, height);
      break;
    case ImageFormat::kPdf:
      surface = cairo_pdf_surface_create(path.c_str(), width, height);
      // A fixed creation date (cairo writes the clock's otherwise): the same mesh gives the same bytes.
      cairo_pdf_surface_set_metadata(surface, CAIRO_PDF_METADATA_CREATOR, "meshadapt render");
      cairo_pdf_surface_set_metadata(surface, CAIRO_PDF_METADATA_CREATE_DATE, "2000-01-01T00:00:00Z");
      break;
  }
  if (cairo_surface_status(surface) != CAIRO_STATUS_SUCCESS) {
    const std::string why = cairo_status_to_string(cairo_surface_status(surface));
    cairo_surface_destroy(surface);
    return absl::PermissionDeniedError(absl::StrCat(path, ": cannot create the picture (", why, ")"));
  }
  return Canvas(path, *format, surface, width, height);
}

Canvas::Canvas(std::string path, ImageFormat format, cairo_surface_t* surface, int width, int height)
    : path_(std::move(path)),
      format_(format),
      surface_(surface),
      cr_(cairo_create(surface)),
      width_(width),
      height_(height) {
  cairo_set_source_rgb(cr_, 1, 1, 1);
  cairo_paint(cr_);
}

Canvas::Canvas(Canvas&& other) noexcept
    : path_(std::move(other.path_)),
      format_(other.format_),
      surface_(std::exchange(other.surface_, nullptr)),
      cr_(std::exchange(other.cr_, nullptr)),
      width_(other.width_),
      height_(other.height_) {}

Canvas::~Canvas() {
  if (cr_ != nullptr) cairo_destroy(cr_);
  if (surface_ != nullptr) cairo_surface_destroy(surface_);
}

absl::Status Canvas::Finish() {
  cairo_status_t status = cairo_status(cr_);
  if (status == CAIRO_STATUS_SUCCESS) {
    if (format_ == ImageFormat::kPng) {
      status = cairo_surface_write_to_png(surface_, path_.c_str());
    } else {
      cairo_surface_finish(surface_);
      status = cairo_surface_status(surface_);
    }
  }
  if (status != CAIRO_STATUS_SUCCESS) {
    return absl::PermissionDeniedError(
        absl::StrCat(path_, ": cannot write the picture (", cairo_status_to_string(status), ")"));
  }
  return absl::OkStatus();
}

void DrawText(cairo_t* cr, absl::string_view text, double x, double y, double size, double ax, double ay, bool bold) {
  const std::string s(text);
  cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL,
                         bold ? CAIRO_FONT_WEIGHT_BOLD : CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, size);
  cairo_text_extents_t e;
  cairo_text_extents(cr, s.c_str(), &e);
  // Anchored on the advance width and the font's cap height, so labels of one row line up.
  const double h = 0.72 * size;
  cairo_move_to(cr, x - ax * e.x_advance, y - ay * h + h);
  cairo_show_text(cr, s.c_str());
}

}  // namespace meshadapt::render
