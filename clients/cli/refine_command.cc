// SPDX-License-Identifier: Apache-2.0
// `meshadapt refine IN OUT (--box | --sphere | --cells | --block | --size-*) [--levels N] ...`.
#include "clients/cli/refine_command.h"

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
#include "core/io/mesh_file.h"
#include "core/provenance.h"
#include "core/quality.h"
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

}  // namespace

int RunRefine(const CoarsenCommandOptions& options, std::ostream& out, std::ostream& err) {
  const auto start = Clock::now();
  absl::StatusOr<io::FileFormat> format = CheckOutputFormat(options.out, options.write, err);
  if (!format.ok()) return kExitUsage;
  io::ReadOptions read;
  if (options.transfer) {
    read.all_data_arrays = std::all_of(options.transfer_names.begin(), options.transfer_names.end(),
                                       [](const std::string& name) { return name.empty(); });
    read.data_arrays.insert(read.data_arrays.end(), options.transfer_names.begin(), options.transfer_names.end());
    read.time_step = options.transfer_time_step;
    read.all_time_steps = options.transfer_time_step < 0;
  }
  absl::StatusOr<io::MeshFile> file = io::ReadMeshFile(options.in, read);
  if (!file.ok()) {
    err << "meshadapt: " << file.status().message() << "\n";
    return kExitInvalid;
  }
  for (const std::string& w : file->warnings) err << "warning: " << w << "\n";
  core::ValidationReport validation;
  validation.threads = options.threads;
  const absl::Status valid = core::Validate(&file->mesh, &validation);
  for (const std::string& w : validation.warnings) err << "warning: " << w << "\n";
  if (!valid.ok()) {
    err << options.in << ": invalid: " << valid.message() << "\n";
    return kExitInvalid;
  }
  const core::Mesh& input = file->mesh;
  core::RefineOptions refine;
  core::LowerDimCells rest;
  refine.sets = io::CollectSets(*file, &rest);
  if (validation.reoriented && !file->sets.side_sets.empty()) {
    err << "meshadapt: " << options.in << ": the cells were reoriented, so the file's side sets no longer name "
        << "their facets; write the mesh with the other orientation\n";
    return kExitInvalid;
  }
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
  std::vector<FieldOrigin> field_origin;
  std::vector<std::string> not_carried;
  absl::StatusOr<std::vector<core::Field>> fields = TransferredFields(options, *file, &field_origin, &not_carried);
  for (const std::string& name : not_carried) {
    err << "warning: --transfer: array " << name
        << " is not carried (arrays of several components are not read from files yet)\n";
  }
  if (!fields.ok()) {
    err << "meshadapt: " << fields.status().message() << "\n";
    return kExitInvalid;
  }
  refine.fields = *std::move(fields);
  const auto refine_start = Clock::now();
  absl::StatusOr<core::RefineResult> result = core::Refine(input, refine);
  const double refine_s = std::chrono::duration<double>(Clock::now() - refine_start).count();
  if (!result.ok()) {
    err << "meshadapt: " << result.status().message() << "\n";
    if (absl::IsUnimplemented(result.status())) {
      err << "meshadapt: refine supports QUAD4 meshes today; " << core::CellTypeName(input.cell_type)
          << " templates are not built into this version yet\n";
    }
    return kExitInvalid;
  }
  const core::RefineDiagnostics& d = result->diagnostics;
  io::MeshFile written;
  written.mesh = std::move(result->mesh);
  written.sets = result->sets;
  written.physical_names = file->physical_names;
  // Input nodes keep their ids, so the other lower-dimensional cells keep theirs (a boundary line refined
  // with its cells stays the input's line: it still covers the same segment).
  written.lower = rest;
  if (options.provenance) {
    written.input_cell = result->new_cells2old_cells;
    written.input_node = result->new_verts2old_verts;
  }
  PutTransferredFields(*file, field_origin, &result->fields, &written);
  if (options.quality_field) written.cell_data["scaled_jacobian"] = core::ScaledJacobians(written.mesh);
  if (written.time_steps.size() > 1 && *format != io::FileFormat::kExodus) {
    err << "warning: " << options.out << ": only the last of " << written.time_steps.size()
        << " time steps written (this format holds one; write .exo for all)\n";
    written.time_steps.clear();
  }
  std::vector<std::string> write_warnings;
  const absl::Status status = io::WriteMeshFile(options.out, written, options.write, &write_warnings);
  for (const std::string& w : write_warnings) err << "warning: " << options.out << ": " << w << "\n";
  if (!status.ok()) {
    err << "meshadapt: " << status.message() << "\n";
    return kExitInvalid;
  }
  if (!options.report.empty()) {
    std::ofstream report(options.report, std::ios::binary | std::ios::trunc);
    report << RefineReport(options, d, refine.fields).dump(2) << "\n";
    report.close();
    if (!report) {
      err << "meshadapt: " << options.report << ": cannot write the report\n";
      return kExitInvalid;
    }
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
      d.levels_run, d.min_scaled_jacobian_after, refine_s,
      std::chrono::duration<double>(Clock::now() - start).count());
  return kExitOk;
}

struct RefineCommand::Flags {
  std::string box, sphere, cells, blocks, size_box, size_ball, size_threshold, size_field;
  std::vector<std::tuple<const char*, CLI::Option*, std::string*>> region;
  CLI::Option* levels = nullptr;
  CLI::Option* transfer = nullptr;
  bool ascii = false;
};

RefineCommand::RefineCommand(CLI::App* app) : flags_(std::make_shared<Flags>()) {
  Flags& f = *flags_;
  cmd_ = app->add_subcommand("refine", "Refine a mesh inside a region, conformingly (3-refinement with transition templates)");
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
    f.region.emplace_back(name, region->add_option(std::string("--") + name, *value, help), value);
  }
  region->require_option(1);
  f.levels = cmd_->add_option("--levels", options_.levels,
                              "Levels of 3-refinement, each on the cells made from the previous level's region "
                              "(default 1; size fields: at most, default 3)")
                 ->check(CLI::Range(1, 8));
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
  if (absl::StartsWith(options_.region_option, "size-") && f.levels->count() == 0) options_.levels = 3;
  if (f.ascii) options_.write.encoding = io::Encoding::kAscii;
  options_.transfer = f.transfer->count() > 0;
  options_.transfer_time_step = options_.time_step;
  return RunRefine(options_, out, err);
}

}  // namespace meshadapt::cli
