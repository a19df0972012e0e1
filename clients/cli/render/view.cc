// SPDX-License-Identifier: Apache-2.0
#include "clients/cli/render/view.h"

#include <cmath>

#include "absl/strings/str_cat.h"

namespace meshadapt::render {
namespace {

using Vec = std::array<double, 3>;

Vec Cross(const Vec& a, const Vec& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}

Vec Normalized(const Vec& a) {
  const double n = std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
  return {a[0] / n, a[1] / n, a[2] / n};
}

// The frame looking along -toward with `up` projected upright.
Camera Frame(const Vec& toward, const Vec& up) {
  Camera c;
  c.toward = Normalized(toward);
  c.right = Normalized(Cross(up, c.toward));
  c.up = Cross(c.toward, c.right);
  return c;
}

}  // namespace

absl::StatusOr<View> ParseView(absl::string_view text) {
  if (text == "iso") return View::kIso;
  if (text == "x") return View::kX;
  if (text == "y") return View::kY;
  if (text == "z") return View::kZ;
  return absl::InvalidArgumentError(absl::StrCat("--view: unknown view '", text, "' (expected iso, x, y or z)"));
}

Camera CameraFor(View view) {
  switch (view) {
    case View::kIso:
      return Frame({1, -1, 1}, {0, 0, 1});
    case View::kX:
      return Frame({1, 0, 0}, {0, 0, 1});
    case View::kY:
      return Frame({0, -1, 0}, {0, 0, 1});
    case View::kZ:
      break;
  }
  return Frame({0, 0, 1}, {0, 1, 0});
}

}  // namespace meshadapt::render
