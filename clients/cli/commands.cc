// SPDX-License-Identifier: Apache-2.0
#include "clients/cli/commands.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>

#include "absl/strings/str_format.h"
#include "core/quality.h"
#include "core/validate.h"
#include "nlohmann/json.hpp"

namespace meshadapt::cli {
namespace {

using Clock = std::chrono::steady_clock;

double Seconds(Clock::time_point since) { return std::chrono::duration<double>(Clock::now() - since).count(); }

struct Info {
  io::MeshFile file;
  core::ValidationReport report;
  absl::Status validation;
  core::QualitySummary quality;
  double read_seconds = 0;
};

// The bounding box over the nodes the cells use (unused nodes may be anywhere).
void BoundingBox(const core::Mesh& mesh, double lo[3], double hi[3]) {
  for (int k = 0; k < 3; ++k) {
    lo[k] = std::numeric_limits<double>::infinity();
    hi[k] = -std::numeric_limits<double>::infinity();
  }
  for (core::Id v = 0; v < mesh.nverts(); ++v) {
    for (int k = 0; k < 3; ++k) {
      lo[k] = std::min(lo[k], mesh.coords[3 * static_cast<int64_t>(v) + k]);
      hi[k] = std::max(hi[k], mesh.coords[3 * static_cast<int64_t>(v) + k]);
    }
  }
}

std::map<int32_t, int64_t> CountBy(const std::vector<int32_t>& tags) {
  std::map<int32_t, int64_t> counts;
  for (int32_t t : tags) ++counts[t];
  return counts;
}

std::map<std::string, int64_t> LowerCounts(const core::LowerDimCells& lower) {
  std::map<std::string, int64_t> counts;
  for (core::LowerCellType t : lower.types) ++counts[std::string(core::LowerCellTypeName(t))];
  return counts;
}

void PrintText(const std::string& path, const Info& info, std::ostream& out) {
  const core::Mesh& mesh = info.file.mesh;
  out << "file:       " << path << "\n";
  out << "cell type:  " << core::CellTypeName(mesh.cell_type) << "\n";
  out << "nodes:      " << mesh.nverts() << "\n";
  out << "cells:      " << mesh.ncells() << "\n";
  double lo[3], hi[3];
  BoundingBox(mesh, lo, hi);
  out << absl::StrFormat("bounds:     [%g, %g] x [%g, %g] x [%g, %g]\n", lo[0], hi[0], lo[1], hi[1], lo[2], hi[2]);
  out << "blocks:    ";
  for (const auto& [block, n] : CountBy(mesh.cell_blocks)) out << " " << block << " (" << n << " cells)";
  out << "\n";
  if (info.file.lower.ncells() > 0) {
    out << "lower-dim: ";
    for (const auto& [type, n] : LowerCounts(info.file.lower)) out << " " << n << " " << type;
    out << " (tags:";
    for (const auto& [tag, n] : CountBy(info.file.lower.tags)) out << " " << tag;
    out << ")\n";
  }
  if (info.validation.ok()) {
    out << absl::StrFormat("quality:    scaled Jacobian min %.4f (cell %d), mean %.4f, max %.4f\n", info.quality.min,
                           info.quality.min_cell, info.quality.mean, info.quality.max);
    out << "histogram: ";
    constexpr double kWidth = 2.0 / core::QualitySummary::kBins;
    for (int b = 0; b < core::QualitySummary::kBins; ++b) {
      if (info.quality.histogram[b] == 0) continue;
      out << absl::StrFormat(" [%.1f,%.1f):%d", -1 + b * kWidth, -1 + (b + 1) * kWidth, info.quality.histogram[b]);
    }
    out << "\n";
    out << "validation: valid\n";
  } else {
    out << "validation: INVALID: " << info.validation.message() << "\n";
  }
  for (const std::string& w : info.file.warnings) out << "warning:    " << w << "\n";
  for (const std::string& w : info.report.warnings) out << "warning:    " << w << "\n";
}

void PrintJson(const std::string& path, const Info& info, std::ostream& out) {
  const core::Mesh& mesh = info.file.mesh;
  nlohmann::ordered_json j;
  j["file"] = path;
  j["cell_type"] = std::string(core::CellTypeName(mesh.cell_type));
  j["nodes"] = mesh.nverts();
  j["cells"] = mesh.ncells();
  double lo[3], hi[3];
  BoundingBox(mesh, lo, hi);
  j["bounds"] = {{"min", {lo[0], lo[1], lo[2]}}, {"max", {hi[0], hi[1], hi[2]}}};
  nlohmann::ordered_json blocks = nlohmann::ordered_json::array();
  for (const auto& [block, n] : CountBy(mesh.cell_blocks)) blocks.push_back({{"id", block}, {"cells", n}});
  j["blocks"] = blocks;
  nlohmann::ordered_json lower = nlohmann::ordered_json::object();
  for (const auto& [type, n] : LowerCounts(info.file.lower)) lower[type] = n;
  j["lower_dim_cells"] = lower;
  nlohmann::ordered_json lower_tags = nlohmann::ordered_json::array();
  for (const auto& [tag, n] : CountBy(info.file.lower.tags)) lower_tags.push_back({{"tag", tag}, {"cells", n}});
  j["lower_dim_tags"] = lower_tags;
  if (info.validation.ok()) {
    j["quality"] = {{"scaled_jacobian_min", info.quality.min},       {"scaled_jacobian_mean", info.quality.mean},
                    {"scaled_jacobian_max", info.quality.max},       {"min_cell", info.quality.min_cell},
                    {"histogram_bins", core::QualitySummary::kBins}, {"histogram", info.quality.histogram}};
  }
  j["valid"] = info.validation.ok();
  if (!info.validation.ok()) j["error"] = std::string(info.validation.message());
  std::vector<std::string> warnings = info.file.warnings;
  warnings.insert(warnings.end(), info.report.warnings.begin(), info.report.warnings.end());
  j["warnings"] = warnings;
  j["read_seconds"] = info.read_seconds;
  out << j.dump(2) << "\n";
}

}  // namespace

int RunInfo(const InfoOptions& options, std::ostream& out, std::ostream& err) {
  const auto start = Clock::now();
  absl::StatusOr<io::MeshFile> file = io::ReadMeshFile(options.path);
  if (!file.ok()) {
    err << "meshadapt: " << file.status().message() << "\n";
    return kExitInvalid;
  }
  Info info;
  info.file = *std::move(file);
  info.read_seconds = Seconds(start);
  info.validation = core::Validate(&info.file.mesh, &info.report);
  if (info.validation.ok()) info.quality = core::Summarize(core::ScaledJacobians(info.file.mesh));
  if (options.json) {
    PrintJson(options.path, info, out);
  } else {
    PrintText(options.path, info, out);
  }
  return info.validation.ok() ? kExitOk : kExitInvalid;
}

int RunValidate(const std::string& path, std::ostream& out, std::ostream& err) {
  absl::StatusOr<io::MeshFile> file = io::ReadMeshFile(path);
  if (!file.ok()) {
    err << "meshadapt: " << file.status().message() << "\n";
    return kExitInvalid;
  }
  core::ValidationReport report;
  const absl::Status status = core::Validate(&file->mesh, &report);
  for (const std::string& w : file->warnings) err << "warning: " << w << "\n";
  for (const std::string& w : report.warnings) err << "warning: " << w << "\n";
  if (!status.ok()) {
    err << path << ": invalid: " << status.message() << "\n";
    return kExitInvalid;
  }
  out << path << ": valid " << core::CellTypeName(file->mesh.cell_type) << " mesh, " << file->mesh.ncells()
      << " cells, " << file->mesh.nverts() << " nodes\n";
  return kExitOk;
}

int RunConvert(const ConvertOptions& options, std::ostream& out, std::ostream& err) {
  absl::StatusOr<io::FileFormat> format = io::FormatFromPath(options.out);
  if (!format.ok()) {
    err << "meshadapt: " << format.status().message() << "\n";
    return kExitUsage;
  }
  if (options.write.encoding == io::Encoding::kBase64 && *format != io::FileFormat::kVtu) {
    err << "meshadapt: --base64 applies to .vtu output only\n";
    return kExitUsage;
  }
  const auto start = Clock::now();
  absl::StatusOr<io::MeshFile> file = io::ReadMeshFile(options.in);
  if (!file.ok()) {
    err << "meshadapt: " << file.status().message() << "\n";
    return kExitInvalid;
  }
  const double read_seconds = Seconds(start);
  if (options.validate) {
    core::ValidationReport report;
    const absl::Status status = core::Validate(&file->mesh, &report);
    for (const std::string& w : report.warnings) err << "warning: " << w << "\n";
    if (!status.ok()) {
      err << options.in << ": invalid: " << status.message() << " (use --no-validate to convert anyway)\n";
      return kExitInvalid;
    }
  }
  const auto write_start = Clock::now();
  const absl::Status written = io::WriteMeshFile(options.out, *file, options.write);
  if (!written.ok()) {
    err << "meshadapt: " << written.message() << "\n";
    return kExitInvalid;
  }
  out << absl::StrFormat(
      "%s -> %s: %d %s cells, %d nodes, %d lower-dimensional cells; %s %s%s (read %.3f s, write %.3f s)\n", options.in,
      options.out, file->mesh.ncells(), core::CellTypeName(file->mesh.cell_type), file->mesh.nverts(),
      file->lower.ncells(), io::FileFormatName(*format), io::EncodingName(options.write.encoding),
      *format == io::FileFormat::kGmsh ? " " + options.write.gmsh_version : "", read_seconds, Seconds(write_start));
  return kExitOk;
}

}  // namespace meshadapt::cli
