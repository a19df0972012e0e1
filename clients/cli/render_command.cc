// SPDX-License-Identifier: Apache-2.0
// `meshadapt render`: pictures of one mesh, or of two side by side (before / after), with cairo.
#include <algorithm>
#include <filesystem>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "clients/cli/commands.h"
#include "clients/cli/render/color_map.h"
#include "clients/cli/render/picture.h"
#include "clients/cli/render/surface.h"
#include "clients/cli/render/view.h"
#include "core/quality.h"
#include "core/validate.h"

namespace meshadapt::cli {

absl::Status ParsePictureSize(const std::string& text, int* width, int* height) {
  const std::vector<std::string> parts = absl::StrSplit(text, 'x');
  if (parts.size() != 2 || !absl::SimpleAtoi(parts[0], width) || !absl::SimpleAtoi(parts[1], height) || *width < 160 ||
      *height < 160 || *width > 16384 || *height > 16384) {
    return absl::InvalidArgumentError(
        absl::StrCat("--size: '", text, "' is not WIDTHxHEIGHT with each in 160..16384 (e.g. 1200x800)"));
  }
  return absl::OkStatus();
}

int RunRender(const RenderOptions& options, std::ostream& out, std::ostream& err) {
  // Usage errors first, before any file is read.
  if (options.inputs.empty() || options.inputs.size() > 2) {
    err << "meshadapt: render takes one or two input meshes and the picture to write\n";
    return kExitUsage;
  }
  const absl::StatusOr<render::ImageFormat> format = render::ImageFormatFromPath(options.out);
  const absl::StatusOr<render::View> view = options.view.empty() ? render::View::kIso : render::ParseView(options.view);
  int width = 0, height = 0;
  absl::Status size = absl::OkStatus();
  if (options.size.empty()) {
    width = options.inputs.size() == 2 ? 1600 : 1200;
    height = 0;  // fitted to the meshes
  } else {
    size = ParsePictureSize(options.size, &width, &height);
  }
  const bool known_color = options.color == "quality" || options.color == "block" || options.color == "coarsened";
  for (const absl::Status& s : {format.status(), view.status(), size}) {
    if (!s.ok()) {
      err << "meshadapt: " << s.message() << "\n";
      return kExitUsage;
    }
  }
  if (!known_color) {
    err << "meshadapt: --color: unknown field '" << options.color << "' (expected quality, block or coarsened)\n";
    return kExitUsage;
  }
  for (const std::string& in : options.inputs) {
    std::error_code ec;
    if (!std::filesystem::is_regular_file(in, ec)) {
      err << "meshadapt: " << in << ": no such file\n";
      return kExitUsage;
    }
  }

  std::vector<io::MeshFile> files;
  for (const std::string& in : options.inputs) {
    absl::StatusOr<io::MeshFile> file = io::ReadMeshFile(in);
    if (!file.ok()) {
      err << "meshadapt: " << file.status().message() << "\n";
      return kExitInvalid;
    }
    core::ValidationReport report;  // reorients a fully reversed mesh, so its quality reads right
    const absl::Status valid = core::Validate(&file->mesh, &report);
    if (!valid.ok()) err << "warning: " << in << ": invalid: " << valid.message() << " (drawn anyway)\n";
    files.push_back(*std::move(file));
  }
  // A QUAD4 mesh is seen from +z unless a view is asked for; a HEX8 mesh from the iso corner.
  render::View chosen = *view;
  if (options.view.empty() && files[0].mesh.cell_type == core::CellType::kQuad4) chosen = render::View::kZ;

  std::vector<render::Panel> panels(files.size());
  render::Legend legend;
  if (options.color == "quality") {
    std::vector<std::vector<double>> q;
    double lo = 1, hi = -1;
    for (const io::MeshFile& f : files) {
      q.push_back(core::ScaledJacobians(f.mesh));
      for (double x : q.back()) lo = std::min(lo, x), hi = std::max(hi, x);
    }
    if (hi < lo) lo = hi = 1;
    legend.title = "scaled Jacobian";
    legend.min = lo;
    legend.max = hi;
    for (size_t i = 0; i < files.size(); ++i) {
      for (double x : q[i]) panels[i].cell_colors.push_back(render::QualityColor(hi > lo ? (x - lo) / (hi - lo) : 1));
    }
  } else if (options.color == "block") {
    std::set<int32_t> ids;
    std::map<int32_t, std::string> names;
    for (const io::MeshFile& f : files) {
      ids.insert(f.mesh.cell_blocks.begin(), f.mesh.cell_blocks.end());
      core::LowerDimCells rest;
      for (const auto& [id, name] : io::CollectSets(f, &rest).block_names) names.emplace(id, name);
    }
    std::map<int32_t, int> index;
    legend.title = "block";
    legend.continuous = false;
    for (int32_t id : ids) {
      const int i = static_cast<int>(index.size());
      index[id] = i;
      if (i < 12) {
        const auto it = names.find(id);
        legend.swatches.emplace_back(
            it == names.end() || it->second.empty() ? absl::StrCat(id) : absl::StrCat(id, " (", it->second, ")"),
            render::CategoryColor(i));
      }
    }
    if (ids.size() > 12)
      legend.swatches.emplace_back(absl::StrCat("... ", ids.size(), " blocks"), render::Rgb{1, 1, 1});
    for (size_t i = 0; i < files.size(); ++i) {
      for (int32_t b : files[i].mesh.cell_blocks) panels[i].cell_colors.push_back(render::CategoryColor(index[b]));
    }
  } else {
    bool any = false;
    for (const io::MeshFile& f : files) any = any || f.cell_data.count("coarsened") > 0;
    if (!any) {
      err << "meshadapt: --color coarsened: no input has the cell array 'coarsened' (write it with meshadapt "
             "coarsen --quality-field)\n";
      return kExitInvalid;
    }
    legend.title = "cells";
    legend.continuous = false;
    legend.swatches = {{"unchanged", render::kUnchangedColor}, {"coarsened", render::kCoarsenedColor}};
    for (size_t i = 0; i < files.size(); ++i) {
      // An input without the array (the mesh before coarsening) has no coarsened cell.
      const auto it = files[i].cell_data.find("coarsened");
      for (core::Id c = 0; c < files[i].mesh.ncells(); ++c) {
        const bool on = it != files[i].cell_data.end() && it->second[c] > 0.5;
        panels[i].cell_colors.push_back(on ? render::kCoarsenedColor : render::kUnchangedColor);
      }
    }
  }
  for (size_t i = 0; i < files.size(); ++i) {
    panels[i].mesh = &files[i].mesh;
    const std::string count = absl::StrCat(files[i].mesh.ncells(), " cells");
    panels[i].title = files.size() == 2
                          ? absl::StrCat(i == 0 ? "before: " : "after: ", count)
                          : absl::StrCat(std::filesystem::path(options.inputs[i]).filename().string(), ": ", count);
  }
  const absl::Status drawn =
      render::DrawMeshPicture(options.out, width, height, panels, legend, render::CameraFor(chosen), &height);
  if (!drawn.ok()) {
    err << "meshadapt: " << drawn.message() << "\n";
    return kExitInvalid;  // the sizes ParsePictureSize takes always leave room: a mesh or file problem
  }
  out << options.out << ": " << width << "x" << height << ", " << options.color << ", " << panels[0].title;
  if (panels.size() == 2) out << " | " << panels[1].title;
  out << "\n";
  return kExitOk;
}

}  // namespace meshadapt::cli
