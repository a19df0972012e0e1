// SPDX-License-Identifier: Apache-2.0
// The picture `meshadapt render` draws: one or more meshes side by side, each under its title, coloured per
// cell, with one legend below.
#ifndef MESHADAPT_CLIENTS_CLI_RENDER_PICTURE_H_
#define MESHADAPT_CLIENTS_CLI_RENDER_PICTURE_H_

#include <string>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "clients/cli/render/color_map.h"
#include "clients/cli/render/view.h"
#include "core/mesh.h"

namespace meshadapt::render {

struct Panel {
  std::string title;
  const core::Mesh* mesh = nullptr;
  std::vector<Rgb> cell_colors;  // ncells() entries
};

// A colour bar (QualityColor from `min` to `max`) or discrete swatches.
struct Legend {
  std::string title;
  bool continuous = true;
  double min = 0, max = 1;
  std::vector<std::pair<std::string, Rgb>> swatches;
};

// Draws `panels` left to right at one scale (so before / after compare), faces from VisibleFaces with flat
// shading and their edges, the legend at the bottom; writes `path` (.png, .svg or .pdf) of width x height.
// height <= 0: as tall as the meshes need at that width (within [240, 3/4 x width]); the height drawn goes to
// `drawn_height` when given.
absl::Status DrawMeshPicture(const std::string& path, int width, int height, const std::vector<Panel>& panels,
                             const Legend& legend, const Camera& camera, int* drawn_height = nullptr);

}  // namespace meshadapt::render

#endif  // MESHADAPT_CLIENTS_CLI_RENDER_PICTURE_H_
