// SPDX-License-Identifier: Apache-2.0
#include "clients/cli/commands.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <memory>
#include <set>
#include <sstream>
#include <type_traits>
#include <utility>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_split.h"
#include "absl/strings/string_view.h"
#include "clients/coarsen_client.h"
#include "core/quality.h"
#include "core/region.h"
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

// --- coarsen: region options ---

// A region option parsed before the mesh is read; some checks need the cell type or count.
struct RegionArg {
  core::Region region;
  int numbers = 0;                                  // --box / --sphere: how many were given
  std::vector<std::pair<int64_t, int64_t>> ranges;  // --cells, inclusive
};

absl::StatusOr<std::vector<double>> ParseNumbers(const std::string& option, absl::string_view text) {
  std::vector<double> values;
  for (absl::string_view token : absl::StrSplit(text, ',')) {
    double x;
    if (!absl::SimpleAtod(token, &x)) {
      return absl::InvalidArgumentError(absl::StrCat("--", option, ": '", token, "' is not a number"));
    }
    values.push_back(x);
  }
  return values;
}

absl::StatusOr<int64_t> ParseCellId(absl::string_view token, absl::string_view whole) {
  int64_t id;
  if (!absl::SimpleAtoi(token, &id) || id < 0 || id > core::kMaxId) {
    return absl::InvalidArgumentError(absl::StrCat("--cells: '", whole, "' is not a cell id or range (e.g. 3,4,7-12)"));
  }
  return id;
}

// Cell ids and inclusive ranges "A-B", separated by commas or whitespace.
absl::StatusOr<std::vector<std::pair<int64_t, int64_t>>> ParseCellRanges(absl::string_view text) {
  std::vector<std::pair<int64_t, int64_t>> ranges;
  for (absl::string_view token : absl::StrSplit(text, absl::ByAnyChar(", \t\r\n"), absl::SkipEmpty())) {
    const size_t dash = token.find('-');
    if (dash == absl::string_view::npos) {
      absl::StatusOr<int64_t> id = ParseCellId(token, token);
      if (!id.ok()) return id.status();
      ranges.emplace_back(*id, *id);
      continue;
    }
    absl::StatusOr<int64_t> a = ParseCellId(token.substr(0, dash), token);
    if (!a.ok()) return a.status();
    absl::StatusOr<int64_t> b = ParseCellId(token.substr(dash + 1), token);
    if (!b.ok()) return b.status();
    if (*a > *b) return absl::InvalidArgumentError(absl::StrCat("--cells: range '", token, "' runs backwards"));
    ranges.emplace_back(*a, *b);
  }
  if (ranges.empty()) return absl::InvalidArgumentError("--cells: no cell ids given");
  return ranges;
}

// NOT_FOUND only for a --cells file that exists but cannot be read (an input error, not usage).
absl::StatusOr<RegionArg> ParseRegionArg(const std::string& option, const std::string& text) {
  RegionArg arg;
  core::Region& r = arg.region;
  if (option == "box") {
    absl::StatusOr<std::vector<double>> v = ParseNumbers(option, text);
    if (!v.ok()) return v.status();
    if (v->size() != 4 && v->size() != 6) {
      return absl::InvalidArgumentError(
          absl::StrCat("--box takes X0,Y0,X1,Y1 or X0,Y0,Z0,X1,Y1,Z1, not ", v->size(), " numbers"));
    }
    r.kind = core::Region::Kind::kBox;
    const size_t d = v->size() / 2;
    for (size_t k = 0; k < d; ++k) {
      r.lo[k] = (*v)[k];
      r.hi[k] = (*v)[d + k];
    }
    arg.numbers = static_cast<int>(v->size());
  } else if (option == "sphere") {
    absl::StatusOr<std::vector<double>> v = ParseNumbers(option, text);
    if (!v.ok()) return v.status();
    if (v->size() != 3 && v->size() != 4) {
      return absl::InvalidArgumentError(
          absl::StrCat("--sphere takes CX,CY,R or CX,CY,CZ,R, not ", v->size(), " numbers"));
    }
    r.kind = core::Region::Kind::kSphere;
    for (size_t k = 0; k + 1 < v->size(); ++k) r.centre[k] = (*v)[k];
    r.radius = v->back();
    arg.numbers = static_cast<int>(v->size());
  } else if (option == "cells") {
    r.kind = core::Region::Kind::kCells;
    std::string list = text;
    std::error_code ec;
    if (std::filesystem::is_regular_file(text, ec)) {
      std::ifstream in(text, std::ios::binary);
      std::ostringstream content;
      content << in.rdbuf();
      if (!in) return absl::NotFoundError(absl::StrCat(text, ": cannot read the cell list"));
      list = content.str();
    }
    absl::StatusOr<std::vector<std::pair<int64_t, int64_t>>> ranges = ParseCellRanges(list);
    if (!ranges.ok()) {
      if (list == text) {
        return absl::InvalidArgumentError(
            absl::StrCat(ranges.status().message(), "; '", text, "' is not an existing file either"));
      }
      return absl::InvalidArgumentError(absl::StrCat(text, ": ", ranges.status().message()));
    }
    arg.ranges = *std::move(ranges);
  } else if (option == "block") {
    r.kind = core::Region::Kind::kBlocks;
    for (absl::string_view token : absl::StrSplit(text, ',')) {
      int32_t block;
      if (!absl::SimpleAtoi(token, &block)) {
        return absl::InvalidArgumentError(absl::StrCat("--block: '", token, "' is not a block id"));
      }
      r.blocks.push_back(block);
    }
  } else {
    return absl::InvalidArgumentError("give exactly one of --box, --sphere, --cells, --block");
  }
  return arg;
}

// Expands --cells ranges against the mesh. A range past the end stops at the first id out of range, so the
// core names it without the list growing without bound.
void ExpandCells(const std::vector<std::pair<int64_t, int64_t>>& ranges, core::Id ncells, std::vector<core::Id>* out) {
  for (const auto& [a, b] : ranges) {
    for (int64_t id = a; id <= b; ++id) {
      out->push_back(static_cast<core::Id>(id));
      if (id >= ncells) break;
    }
  }
}

absl::string_view RegionKindName(core::Region::Kind kind) {
  switch (kind) {
    case core::Region::Kind::kBox:
      return "box";
    case core::Region::Kind::kSphere:
      return "sphere";
    case core::Region::Kind::kCells:
      return "cells";
    case core::Region::Kind::kBlocks:
      return "blocks";
  }
  return "unknown";
}

template <typename Key>
nlohmann::ordered_json CountsToJson(const std::map<Key, int64_t>& counts) {
  nlohmann::ordered_json j = nlohmann::ordered_json::object();
  for (const auto& [key, n] : counts) {
    if constexpr (std::is_same_v<Key, std::string>) {
      j[key] = n;
    } else {
      j[std::to_string(key)] = n;
    }
  }
  return j;
}

// The output format from the path's extension, with the encoding checked against it; prints the problem.
absl::StatusOr<io::FileFormat> OutputFormat(const std::string& path, const io::WriteOptions& write, std::ostream& err) {
  absl::StatusOr<io::FileFormat> format = io::FormatFromPath(path);
  if (!format.ok()) {
    err << "meshadapt: " << format.status().message() << "\n";
    return format;
  }
  if (write.encoding == io::Encoding::kBase64 && *format != io::FileFormat::kVtu) {
    err << "meshadapt: --base64 applies to .vtu output only\n";
    return absl::InvalidArgumentError("--base64 applies to .vtu output only");
  }
  return format;
}

// The same job on a meshadapt-server: the reply's mesh and diagnostics stand in for core::Coarsen's.
absl::StatusOr<core::CoarsenResult> CoarsenOnServer(const CoarsenCommandOptions& options, const core::Mesh& mesh,
                                                    const core::CoarsenOptions& coarsen) {
  client::ClientOptions client_options;
  client_options.target = options.server;
  client_options.tls_ca_file = options.tls_ca;
  client_options.tls_cert_file = options.tls_cert;
  client_options.tls_key_file = options.tls_key;
  client_options.timeout_s = options.timeout_s;
  absl::StatusOr<std::unique_ptr<client::CoarsenClient>> client = client::CoarsenClient::Create(client_options);
  if (!client.ok()) return client.status();
  absl::StatusOr<client::CoarsenReply> reply = (*client)->Coarsen(mesh, coarsen);
  if (!reply.ok()) {
    // Errors of the job itself read as they do in-process; transport errors name the server.
    if (!absl::IsUnavailable(reply.status()) && !absl::IsDeadlineExceeded(reply.status())) return reply.status();
    return absl::Status(reply.status().code(), absl::StrCat("server ", options.server, ": ", reply.status().message()));
  }
  core::CoarsenResult result;
  result.mesh = std::move(reply->mesh);
  result.diagnostics = std::move(reply->diagnostics);
  result.old_verts2new_verts = std::move(reply->old_verts2new_verts);
  result.new_cells2old_cells = std::move(reply->new_cells2old_cells);
  return result;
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
  absl::StatusOr<io::FileFormat> format = OutputFormat(options.out, options.write, err);
  if (!format.ok()) return kExitUsage;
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

nlohmann::ordered_json DiagnosticsToJson(const core::CoarsenDiagnostics& d) {
  nlohmann::ordered_json j;
  j["input"] = {{"cells", d.input_cells},
                {"nodes", d.input_nodes},
                {"min_scaled_jacobian", d.min_scaled_jacobian_before},
                {"mean_scaled_jacobian", d.mean_scaled_jacobian_before}};
  j["output"] = {{"cells", d.output_cells},
                 {"nodes", d.output_nodes},
                 {"min_scaled_jacobian", d.min_scaled_jacobian_after},
                 {"mean_scaled_jacobian", d.mean_scaled_jacobian_after},
                 {"inverted_cells", d.inverted_cells_after},
                 {"conforming", d.conforming_after}};
  j["region"] = {{"cells_before", d.region_cells_before}, {"cells_after", d.region_cells_after}};
  j["levels_run"] = d.levels_run;
  j["passes_run"] = d.passes_run;
  j["passes_skipped"] = d.passes_skipped;
  j["chords"] = {{"considered", d.chords_considered},
                 {"paired", d.chords_paired},
                 {"extracted", d.chords_extracted},
                 {"rejected", CountsToJson(d.chords_rejected)}};
  j["operations_backed_out"] = {{"total", d.operations_backed_out}, {"by_reason", CountsToJson(d.backed_out)}};
  j["doublets_removed"] = d.doublets_removed;
  j["transition_valence"] = CountsToJson(d.transition_valence);
  j["notes"] = d.notes;
  nlohmann::ordered_json stages = nlohmann::ordered_json::array();
  for (const core::StageTime& t : d.timing) stages.push_back({{"stage", t.stage}, {"ms", t.ms}});
  j["timing_ms"] = {{"total", d.total_ms}, {"stages", stages}};
  return j;
}

int RunCoarsen(const CoarsenCommandOptions& options, std::ostream& out, std::ostream& err) {
  absl::StatusOr<io::FileFormat> format = OutputFormat(options.out, options.write, err);
  if (!format.ok()) return kExitUsage;
  absl::StatusOr<RegionArg> arg = ParseRegionArg(options.region_option, options.region_value);
  if (!arg.ok()) {
    err << "meshadapt: " << arg.status().message() << "\n";
    return absl::IsInvalidArgument(arg.status()) ? kExitUsage : kExitInvalid;
  }
  const auto start = Clock::now();
  absl::StatusOr<io::MeshFile> file = io::ReadMeshFile(options.in);
  if (!file.ok()) {
    err << "meshadapt: " << file.status().message() << "\n";
    return kExitInvalid;
  }
  for (const std::string& w : file->warnings) err << "warning: " << w << "\n";
  core::ValidationReport validation;
  const absl::Status valid = core::Validate(&file->mesh, &validation);
  for (const std::string& w : validation.warnings) err << "warning: " << w << "\n";
  if (!valid.ok()) {
    err << options.in << ": invalid: " << valid.message() << "\n";
    return kExitInvalid;
  }
  const core::Mesh& input = file->mesh;
  if (input.cell_type == core::CellType::kHex8 && (arg->numbers == 4 || arg->numbers == 3)) {
    err << "meshadapt: " << options.in << " is a HEX8 mesh: give --" << options.region_option << " with z ("
        << (arg->numbers == 4 ? "X0,Y0,Z0,X1,Y1,Z1" : "CX,CY,CZ,R") << ")\n";
    return kExitUsage;
  }
  core::CoarsenOptions coarsen;
  coarsen.region = arg->region;
  coarsen.levels = options.levels;
  ExpandCells(arg->ranges, input.ncells(), &coarsen.region.cells);
  const auto coarsen_start = Clock::now();
  absl::StatusOr<core::CoarsenResult> result =
      options.server.empty() ? core::Coarsen(input, coarsen) : CoarsenOnServer(options, input, coarsen);
  const double coarsen_ms = 1000 * Seconds(coarsen_start);
  if (!result.ok()) {
    err << "meshadapt: " << result.status().message() << "\n";
    return kExitInvalid;
  }
  const core::CoarsenDiagnostics& d = result->diagnostics;
  const core::Mesh& output = result->mesh;

  io::MeshFile written;
  written.mesh = output;
  // Boundary sets (the file's lower-dimensional cells) follow the nodes; a set that loses every cell is
  // reported.
  core::Id dropped = 0;
  written.lower = core::RenumberLowerCells(file->lower, result->old_verts2new_verts, &dropped);
  if (dropped > 0) {
    std::set<int32_t> before(file->lower.tags.begin(), file->lower.tags.end());
    std::set<int32_t> after(written.lower.tags.begin(), written.lower.tags.end());
    err << "note: " << dropped << " lower-dimensional cells collapsed with their nodes and were dropped\n";
    for (int32_t tag : before) {
      if (!after.count(tag)) err << "warning: lower-dimensional set " << tag << " lost all its cells\n";
    }
  }
  const absl::Status status = io::WriteMeshFile(options.out, written, options.write);
  if (!status.ok()) {
    err << "meshadapt: " << status.message() << "\n";
    return kExitInvalid;
  }
  if (!options.report.empty()) {
    nlohmann::ordered_json j = DiagnosticsToJson(d);
    j["input"]["path"] = options.in;
    j["output"]["path"] = options.out;
    j["output"]["lower_dim_cells"] = written.lower.ncells();
    j["region"]["kind"] = std::string(RegionKindName(coarsen.region.kind));
    j["levels_requested"] = options.levels;
    std::ofstream report(options.report, std::ios::binary | std::ios::trunc);
    report << j.dump(2) << "\n";
    report.close();
    if (!report) {
      err << "meshadapt: " << options.report << ": cannot write the report\n";
      return kExitInvalid;
    }
  }
  for (const std::string& note : d.notes) out << "note: " << note << "\n";
  out << absl::StrFormat(
      "%s -> %s: cells %d -> %d, region cells %d -> %d, min scaled Jacobian %.4f, coarsening %.3f s (total %.3f s)\n",
      options.in, options.out, d.input_cells, d.output_cells, d.region_cells_before, d.region_cells_after,
      d.min_scaled_jacobian_after, coarsen_ms / 1000, Seconds(start));
  return kExitOk;
}

}  // namespace meshadapt::cli
