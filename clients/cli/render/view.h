// SPDX-License-Identifier: Apache-2.0
// The orthographic views of `meshadapt render --view`.
#ifndef MESHADAPT_CLIENTS_CLI_RENDER_VIEW_H_
#define MESHADAPT_CLIENTS_CLI_RENDER_VIEW_H_

#include <array>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"

namespace meshadapt::render {

enum class View { kIso, kX, kY, kZ };

// "iso", "x", "y" or "z"; INVALID_ARGUMENT naming the text otherwise.
absl::StatusOr<View> ParseView(absl::string_view text);

// An orthonormal screen frame: a point p is drawn at (p . right, p . up), and its depth is p . toward (the
// unit vector from the scene to the viewer: larger is nearer).
struct Camera {
  std::array<double, 3> right, up, toward;
};

// iso: from the (+x, -y, +z) corner, z up; x: from +x (y right, z up); y: from -y (x right, z up);
// z: from +z (x right, y up), the plane a QUAD4 mesh usually lies in.
Camera CameraFor(View view);

}  // namespace meshadapt::render

#endif  // MESHADAPT_CLIENTS_CLI_RENDER_VIEW_H_
