// SPDX-License-Identifier: Apache-2.0
// `meshadapt refine IN OUT (--box | --sphere | --cells | --block | --size-*) [--levels N] ...`.
#include "clients/cli/refine_command.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_format.h"
#include "clients/cli/refine_remote.h"
#include "core/io/mesh_file.h"
#include "core/provenance.h"
#include "core/quality.h"
#include "core/adapt.h"
#include "core/refine.h"
#include "core/validate.h"
#include "nlohmann/json.hpp"

namespace meshadapt::cli {
namespace {

using Clock = std::chrono::steady_clock;

nlohmann::ordered_json CountsJson(const std::vector<core::CoarsenDiagnostics::Count>& counts) {
  nlohmann::ordered_json j = nlohmann::ordered_json::array();
  for (const auto& c : counts) j.push_back({{"id", c.id}, {"name", c.name}, {"before", c.before}, {"after", c.after}});
  return j;
}

nlohmann::ordered_json RefineReport(const CoarsenCommandOptions& options, const core::RefineDiagnostics& d,
                                    const std::vector<core::Field>& fields) {
  nlohmann::ordered_json j;
  j["operation"] = "refine";
  j["input"] = {{"path", options.in}, {"cells", d.input_cells}, {"nodes", d.input_nodes},
                {"min_scaled_jacobian", d.min_scaled_jacobian_before},
                {"mean_scaled_jacobian", d.mean_scaled_jacobian_before}};
  j["output"] = {{"path", options.out},
                 {"cells", d.output_cells},
                 {"nodes", d.output_nodes},
                 {"min_scaled_jacobian", d.min_scaled_jacobian_after},
                 {"mean_scaled_jacobian", d.mean_scaled_jacobian_after},
                 {"inverted_cells", d.inverted_cells_after},
                 {"conforming", d.conforming_after}};
  j["region"] = {{"kind", options.region_option},
                 {"cells_before", d.region_cells_before},
                 {"cells_after", d.region_cells_after},
                 {"ratio", d.region_cells_before > 0 ? static_cast<double>(d.region_cells_after) / d.region_cells_before : 0.0}};
  j["levels_requested"] = options.levels;
  j["levels_run"] = d.levels_run;
  j["level_region_cells"] = d.level_region_cells;
  j["cells_refined"] = d.cells_refined;
  j["cells_templated"] = d.cells_templated;
  j["boundary"] = {{"max_deviation", d.max_boundary_deviation}, {"nodes_projected", d.boundary_nodes_projected}};
  j["blocks"] = CountsJson(d.blocks);
  j["side_sets"] = CountsJson(d.side_sets);
  j["node_sets"] = CountsJson(d.node_sets);
  if (!fields.empty()) {
    nlohmann::ordered_json moved = nlohmann::ordered_json::array();
    for (size_t i = 0; i < fields.size() && i < d.field_reports.size(); ++i) {
      const core::FieldTransferReport& r = d.field_reports[i];
      moved.push_back({{"name", fields[i].name},
                       {"association", fields[i].association == core::FieldAssociation::kPoint ? "point" : "cell"},
                       {"integral_before", r.integral_before},
                       {"integral_after", r.integral_after},
                       {"max_change_unmoved", r.max_change_unmoved}});
    }
    j["field_transfers"] = std::move(moved);
  }
  j["notes"] = d.notes;
  nlohmann::ordered_json timing = nlohmann::ordered_json::object();
  for (const core::StageTime& t : d.timing) timing[t.stage] = t.ms;
  timing["total"] = d.total_ms;
  j["timing_ms"] = std::move(timing);
  return j;
}

// The input as coarsen reads it: the arrays --transfer wants, validated (reoriented if reversed), its sets.
// Returns an exit code, or -1 to go on.
int ReadInput(const CoarsenCommandOptions& options, io::MeshFile* file, core::MeshSets* sets,
              core::LowerDimCells* rest, std::ostream& err) {
  absl::StatusOr<io::MeshFile> read_file = io::ReadMeshFile(options.in, TransferReadOptions(options));
  if (!read_file.ok()) {
    err << "meshadapt: " << read_file.status().message() << "\n";
    return kExitInvalid;
  }
  *file = *std::move(read_file);
  for (const std::string& w : file->warnings) err << "warning: " << w << "\n";
  core::ValidationReport validation;
  validation.threads = options.threads;
  const absl::Status valid = core::Validate(&file->mesh, &validation);
  for (const std::string& w : validation.warnings) err << "warning: " << w << "\n";
  if (!valid.ok()) {
    err << options.in << ": invalid: " << valid.message() << "\n";
    return kExitInvalid;
  }
  *sets = io::CollectSets(*file, rest);
  if (validation.reoriented && !file->sets.side_sets.empty()) {
    err << "meshadapt: " << options.in << ": the cells were reoriented, so the file's side sets no longer name "
        << "their facets; write the mesh with the other orientation\n";
    return kExitInvalid;
  }
  return -1;
}

// What the refine and adapt commands write.
struct Output {
  core::Mesh mesh;
  core::MeshSets sets;
  std::vector<core::Id> cell2in, node2in;  // provenance (node2in: -1 for a new node)
  std::vector<core::Field> fields;
};

// Writes the output file (sets, the input's other lower cells when `rest` still fits it, provenance, fields,
// quality) and the report. Returns an exit code.
int WriteOutput(const CoarsenCommandOptions& options, io::FileFormat format, const io::MeshFile& in,
                const core::LowerDimCells* rest, const std::vector<FieldOrigin>& origin, Output result,
                const nlohmann::ordered_json& report, std::ostream& err) {
  io::MeshFile written;
  written.mesh = std::move(result.mesh);
  written.sets = std::move(result.sets);
  written.physical_names = in.physical_names;
  if (rest != nullptr) written.lower = *rest;
  if (options.provenance) {
    written.input_cell = std::move(result.cell2in);
    written.input_node = std::move(result.node2in);
  }
  PutTransferredFields(in, origin, &result.fields, &written);
  if (options.quality_field) written.cell_data["scaled_jacobian"] = core::ScaledJacobians(written.mesh);
  KeepTheStepsTheFormatHolds(format, options.out, &written, err);
  std::vector<std::string> write_warnings;
  const absl::Status status = io::WriteMeshFile(options.out, written, options.write, &write_warnings);
  for (const std::string& w : write_warnings) err << "warning: " << options.out << ": " << w << "\n";
  if (!status.ok()) {
    err << "meshadapt: " << status.message() << "\n";
    return kExitInvalid;
  }
  if (!options.report.empty()) {
    std::ofstream out(options.report, std::ios::binary | std::ios::trunc);
    out << report.dump(2) << "\n";
    out.close();
    if (!out) {
      err << "meshadapt: " << options.report << ": cannot write the report\n";
      return kExitInvalid;
    }
  }
  return kExitOk;
}

double SecondsSince(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

}  // namespace

int RunRefine(const CoarsenCommandOptions& options, std::ostream& out, std::ostream& err) {
  const auto start = Clock::now();
  absl::StatusOr<io::FileFormat> format = CheckOutputFormat(options.out, options.write, err);
  if (!format.ok()) return kExitUsage;
  io::MeshFile file;
  core::RefineOptions refine;
  core::LowerDimCells rest;
  if (const int code = ReadInput(options, &file, &refine.sets, &rest, err); code >= 0) return code;
  const core::Mesh& input = file.mesh;
  std::shared_ptr<core::SizeField> size;
  if (const int code = ResolveRegionOption(options.region_option, options.region_value, options.time_step, options.in,
                                           input, refine.sets, &refine.region, &size, err);
      code >= 0) {
    return code;
  }
  refine.size_field = size;
  refine.levels = options.levels;
  refine.feature_angle_deg = options.feature_angle_deg;
  refine.hausd = options.hausd;
  refine.input_validated = true;
  refine.threads = options.threads;
  std::vector<FieldOrigin> origin;
  if (const int code = TransferredFields(options, file, &refine.fields, &origin, err); code >= 0) return code;
  const auto refine_start = Clock::now();
  absl::StatusOr<core::RefineResult> result =
      options.server.empty() ? core::Refine(input, refine) : RefineOnServer(options, input, refine);
  const double refine_s = SecondsSince(refine_start);
  if (!result.ok()) {
    err << "meshadapt: " << result.status().message() << "\n";
    return kExitInvalid;
  }
  const core::RefineDiagnostics& d = result->diagnostics;
  const nlohmann::ordered_json report = RefineReport(options, d, refine.fields);
  // Input nodes keep their ids, so the other lower-dimensional cells keep theirs (a boundary line refined
  // with its cells stays the input's line: it still covers the same segment).
  Output o{std::move(result->mesh), std::move(result->sets), std::move(result->new_cells2old_cells),
           std::move(result->new_verts2old_verts), std::move(result->fields)};
  if (const int code = WriteOutput(options, *format, file, &rest, origin, std::move(o), report, err); code != kExitOk) {
    return code;
  }
  for (const std::string& note : d.notes) out << "note: " << note << "\n";
  if (!refine.fields.empty()) {
    out << "fields:";
    for (size_t i = 0; i < refine.fields.size(); ++i) out << (i ? ", " : " ") << refine.fields[i].name;
    out << " transferred\n";
  }
  out << absl::StrFormat(
      "%s -> %s: cells %d -> %d, region cells %d -> %d, levels %d, min scaled Jacobian %.4f, refinement %.3f s "
      "(total %.3f s)\n",
      options.in, options.out, d.input_cells, d.output_cells, d.region_cells_before, d.region_cells_after,
      d.levels_run, d.min_scaled_jacobian_after, refine_s, SecondsSince(start));
  return kExitOk;
}

int RunAdapt(const CoarsenCommandOptions& options, int rounds, std::ostream& out, std::ostream& err) {
  const auto start = Clock::now();
  absl::StatusOr<io::FileFormat> format = CheckOutputFormat(options.out, options.write, err);
  if (!format.ok()) return kExitUsage;
  if (!absl::StartsWith(options.region_option, "size-")) {
    err << "meshadapt: adapt takes a size field: one of --size-box, --size-ball, --size-threshold, --size-field\n";
    return kExitUsage;
  }
  io::MeshFile file;
  core::AdaptOptions adapt;
  core::LowerDimCells rest;
  if (const int code = ReadInput(options, &file, &adapt.sets, &rest, err); code >= 0) return code;
  const core::Mesh& input = file.mesh;
  core::Region unused;
  std::shared_ptr<core::SizeField> size;
  if (const int code = ResolveRegionOption(options.region_option, options.region_value, options.time_step, options.in,
                                           input, adapt.sets, &unused, &size, err);
      code >= 0) {
    return code;
  }
  adapt.size_field = size;
  adapt.rounds = rounds;
  adapt.feature_angle_deg = options.feature_angle_deg;
  adapt.hausd = options.hausd;
  adapt.threads = options.threads;
  std::vector<core::Field> fields;
  std::vector<FieldOrigin> origin;
  if (const int code = TransferredFields(options, file, &fields, &origin, err); code >= 0) return code;
  absl::StatusOr<core::AdaptResult> result =
      options.server.empty() ? core::Adapt(input, adapt) : AdaptOnServer(options, input, adapt);
  if (!result.ok()) {
    err << "meshadapt: " << result.status().message() << "\n";
    return kExitInvalid;
  }
  const core::AdaptDiagnostics& d = result->diagnostics;
  if (!fields.empty()) {
    absl::StatusOr<core::FieldTransfer> transfer = core::FieldTransfer::Build(
        input, result->mesh, result->old_verts2new_verts, result->new_cells2old_cells);
    absl::StatusOr<std::vector<core::Field>> moved =
        transfer.ok() ? core::TransferFields(*transfer, fields) : transfer.status();
    if (!moved.ok()) {
      err << "meshadapt: " << moved.status().message() << "\n";
      return kExitInvalid;
    }
    fields = *std::move(moved);
  }
  auto fit_json = [](const core::SizeFit& f) {
    return nlohmann::ordered_json{{"histogram", f.histogram}, {"cells", f.cells}, {"within_factor_2", f.within_factor_2}};
  };
  nlohmann::ordered_json report;
  report["operation"] = "adapt";
  report["input"] = {{"path", options.in}, {"cells", d.input_cells}};
  report["output"] = {{"path", options.out}, {"cells", d.output_cells}, {"min_scaled_jacobian", d.min_scaled_jacobian_after}};
  report["size_fit_before"] = fit_json(d.fit_before);
  report["size_fit_after"] = fit_json(d.fit_after);
  nlohmann::ordered_json rounds_json = nlohmann::ordered_json::array();
  for (const core::AdaptRound& r : d.rounds) {
    rounds_json.push_back({{"cells_before", r.cells_before}, {"cells_after_coarsen", r.cells_after_coarsen},
                           {"cells_after_refine", r.cells_after_refine}, {"within_factor_2", r.within_factor_2}});
  }
  report["rounds"] = std::move(rounds_json);
  report["notes"] = d.notes;
  report["total_ms"] = d.total_ms;
  std::vector<core::Id> node2in(result->mesh.nverts(), core::kNone);
  for (core::Id v = 0; v < input.nverts(); ++v) {
    if (result->old_verts2new_verts[v] != core::kNone && node2in[result->old_verts2new_verts[v]] == core::kNone) {
      node2in[result->old_verts2new_verts[v]] = v;
    }
  }
  // Coarsening renumbers nodes: the input's other lower cells are not carried (its sets are).
  Output o{std::move(result->mesh), std::move(result->sets), std::move(result->new_cells2old_cells), std::move(node2in),
           std::move(fields)};
  if (const int code = WriteOutput(options, *format, file, nullptr, origin, std::move(o), report, err); code != kExitOk) {
    return code;
  }
  for (const std::string& note : d.notes) out << "note: " << note << "\n";
  const auto& h = d.fit_after.histogram;
  out << absl::StrFormat(
      "size fit: %.1f%% -> %.1f%% of the cells within a factor of 2 of their target (achieved / target <0.25: %d, "
      "0.25-0.5: %d, 0.5-1: %d, 1-2: %d, 2-4: %d, >4: %d)\n",
      100 * d.fit_before.within_factor_2, 100 * d.fit_after.within_factor_2, h[0], h[1], h[2], h[3], h[4], h[5]);
  out << absl::StrFormat("%s -> %s: cells %d -> %d, rounds %d, min scaled Jacobian %.4f (total %.3f s)\n", options.in,
                         options.out, d.input_cells, d.output_cells, d.rounds.size(), d.min_scaled_jacobian_after,
                         SecondsSince(start));
  return kExitOk;
}

struct RefineCommand::Flags {
  std::string box, sphere, cells, blocks, size_box, size_ball, size_threshold, size_field;
  std::vector<std::tuple<const char*, CLI::Option*, std::string*>> region;
  CLI::Option* levels = nullptr;
  CLI::Option* transfer = nullptr;
  bool ascii = false;
};

RefineCommand::RefineCommand(CLI::App* app, bool adapt) : adapt_(adapt), flags_(std::make_shared<Flags>()) {
  Flags& f = *flags_;
  cmd_ = adapt ? app->add_subcommand("adapt", "Adapt a mesh to a size field: coarsen where cells are much smaller "
                                              "than their target, refine where much larger, while the fit improves")
               : app->add_subcommand("refine", "Refine a mesh inside a region, conformingly (3-refinement with "
                                               "transition templates)");
  cmd_->add_option("IN", options_.in, "Input mesh file")->required();
  cmd_->add_option("OUT", options_.out, "Output mesh file (.msh, .vtk, .vtu, .exo, .mesh, .inp)")->required();
  CLI::Option_group* region = cmd_->add_option_group("region", "Where to refine: exactly one of");
  const std::tuple<const char*, std::string*, const char*> kRegion[] = {
      {"box", &f.box, "X0,Y0,X1,Y1 or X0,Y0,Z0,X1,Y1,Z1: the cells whose centroid is in the box (inclusive)"},
      {"sphere", &f.sphere, "CX,CY,R or CX,CY,CZ,R: the cells whose centroid is within R"},
      {"cells", &f.cells, "FILE_OR_LIST: cell ids and ranges (3,4,7-12), or a file of ids"},
      {"block", &f.blocks, "ID[,ID...]: the cells of these blocks"},
      {"size-box", &f.size_box, "X0,Y0[,Z0],X1,Y1[,Z1],VIN,VOUT,THICKNESS: refine cells larger than sqrt(2) x Gmsh's Box field"},
      {"size-ball", &f.size_ball, "CX,CY[,CZ],R,VIN,VOUT,THICKNESS: the same with Gmsh's Ball field"},
      {"size-threshold", &f.size_threshold, "DMIN,DMAX,SMIN,SMAX;points=...|;box=...|;sideset=NAME [;sigmoid]: Gmsh's Threshold field"},
      {"size-field", &f.size_field, "FILE[:NAME]: target sizes in FILE's point (or cell) array NAME (default target_size)"}};
  for (const auto& [name, value, help] : kRegion) {
    if (adapt && !absl::StartsWith(name, "size-")) continue;
    f.region.emplace_back(name, region->add_option(std::string("--") + name, *value, help), value);
  }
  region->require_option(1);
  if (adapt) {
    f.levels = cmd_->add_option("--rounds", rounds_, "Rounds of (coarsen, refine), at most (default 3)")
                   ->check(CLI::Range(1, 16));
  } else {
    f.levels = cmd_->add_option("--levels", options_.levels,
                                "Levels of 3-refinement, each on the cells made from the previous level's region "
                                "(default 1; size fields: at most, default 3)")
                   ->check(CLI::Range(1, 8));
  }
  cmd_->add_option("--time-step", options_.time_step, "N: the --size-field file's time step (default the last)")
      ->check(CLI::Range(0, 1 << 30));
  cmd_->add_option("--feature-angle", options_.feature_angle_deg, "DEG: the boundary model's feature angle (default 45)")
      ->check(CLI::Range(0.0, 180.0));
  cmd_->add_option("--hausd", options_.hausd, "H: the boundary model's distance tolerance (default 0: 0.1 x the "
                                              "local boundary edge length)")
      ->check(CLI::NonNegativeNumber);
  cmd_->add_option("--report", options_.report, "Write the diagnostics to this JSON file");
  cmd_->add_flag("--provenance", options_.provenance,
                 "Write cell data input_cell and point data input_node (-1 for a node the templates made)");
  cmd_->add_flag("--quality-field", options_.quality_field, "Write cell data scaled_jacobian");
  f.transfer = cmd_->add_option("--transfer", options_.transfer_names,
                                "[NAME,...]: carry the input's point / cell arrays onto the output (default: all)")
                   ->expected(0, 1)
                   ->delimiter(',');
  cmd_->add_option("--categorical", options_.categorical, "NAME,...: cell arrays of integer labels, moved by majority")
      ->delimiter(',');
  cmd_->add_flag("--ascii", f.ascii, "Write ASCII (default binary)");
  cmd_->add_option("--server", options_.server, "HOST:PORT of a meshadapt-server: run there (same output and report)");
  cmd_->add_option("--threads", options_.threads, "N: threads for the whole-mesh sweeps (default 1; 0: one per CPU)")
      ->check(CLI::Range(0, 1024));
}

int RefineCommand::Run(std::ostream& out, std::ostream& err) {
  Flags& f = *flags_;
  for (const auto& [name, option, value] : f.region) {
    if (option->count() > 0) {
      options_.region_option = name;
      options_.region_value = *value;
    }
  }
  for (double x : {options_.feature_angle_deg, options_.hausd}) {
    if (!std::isfinite(x)) {
      err << "meshadapt: --feature-angle and --hausd take finite numbers\n";
      return kExitUsage;
    }
  }
  if (!adapt_ && absl::StartsWith(options_.region_option, "size-") && f.levels->count() == 0) options_.levels = 3;
  if (f.ascii) options_.write.encoding = io::Encoding::kAscii;
  options_.transfer = f.transfer->count() > 0;
  options_.transfer_time_step = options_.time_step;
  return adapt_ ? RunAdapt(options_, rounds_, out, err) : RunRefine(options_, out, err);
}

}  // namespace meshadapt::cli
