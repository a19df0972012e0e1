// SPDX-License-Identifier: Apache-2.0
#include "server/coarsen_job.h"

#include <algorithm>
#include <exception>
#include <memory>
#include <utility>

#include <cmath>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "core/adapt.h"
#include "core/refine.h"
#include "core/quality.h"
#include "core/region.h"
#include "core/size_field.h"
#include "core/validate.h"
#include "proto/wire/mesh_wire.h"
#include "proto/wire/refine_wire.h"

namespace meshadapt::server {
namespace {

using Clock = std::chrono::steady_clock;

double MsSince(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

core::Id Count(const std::vector<uint8_t>& mask) {
  return static_cast<core::Id>(std::count(mask.begin(), mask.end(), 1));
}

// A dry run's diagnostics: what the core would report for a mesh it left unchanged.
void DryRunDiagnostics(const core::Mesh& mesh, const std::vector<uint8_t>& selected, core::CoarsenDiagnostics* d) {
  d->input_cells = d->output_cells = mesh.ncells();
  d->input_nodes = d->output_nodes = mesh.nverts();
  d->region_cells_before = d->region_cells_after = Count(selected);
  const core::QualitySummary q = core::Summarize(core::ScaledJacobians(mesh));
  d->min_scaled_jacobian_before = d->min_scaled_jacobian_after = q.min;
  d->mean_scaled_jacobian_before = d->mean_scaled_jacobian_after = q.mean;
  d->inverted_cells_after = 0;
  d->conforming_after = true;  // it passed core::Validate
  d->notes.push_back("dry run: the mesh was validated and returned unchanged");
}

// Fills the outcome's fields: the request's (unchanged mesh) or transferred onto the output through the
// provenance maps (core/field_transfer.h), as coarsening and `meshadapt adapt` do.
absl::Status TransferFields(const CoarsenSpec& spec, const core::Mesh& input, const std::vector<core::Id>& old2new,
                            const std::vector<core::Id>& new2old, JobOutcome* out) {
  if (out->unchanged || spec.fields.empty()) {
    out->fields = spec.fields;
    out->field_reports.assign(spec.fields.size(), core::FieldTransferReport{});
    return absl::OkStatus();
  }
  absl::StatusOr<core::FieldTransfer> transfer = core::FieldTransfer::Build(input, out->output, old2new, new2old);
  absl::StatusOr<std::vector<core::Field>> fields =
      transfer.ok() ? core::TransferFields(*transfer, spec.fields, &out->field_reports) : transfer.status();
  if (!fields.ok()) return fields.status();
  out->fields = *std::move(fields);
  return absl::OkStatus();
}

// OPERATION_REFINE / OPERATION_ADAPT on the validated mesh; both poll the call's control between levels (and
// Adapt inside its coarsening steps), so a cancel or deadline stops them. A refinement whose least output (every region cell split
// into 3^dim per level) exceeds max_output_cells is refused before it runs, any output over it after.
void RunRefineOrAdapt(const CoarsenSpec& spec, const core::Mesh& mesh,
                      const std::shared_ptr<const core::SizeField>& size_field, const std::vector<uint8_t>& selected,
                      const core::ValidationReport& report, int threads, int64_t max_output_cells,
                      CallControl* control, JobOutcome* out) {
  const auto stopped = [control](const absl::Status& s) {
    return absl::IsCancelled(s) && control->reason() != CallControl::Reason::kNone ? control->StopStatus() : s;
  };
  const char* what = spec.operation == v1::OPERATION_REFINE ? "refined" : "adapted";
  std::vector<core::Id> old2new, new2old;
  if (spec.operation == v1::OPERATION_REFINE) {
    if (!selected.empty()) {
      const double split = mesh.cell_type == core::CellType::kQuad4 ? 9.0 : 27.0;
      const double least = static_cast<double>(Count(selected)) * std::pow(split, spec.refine_levels);
      if (least > static_cast<double>(max_output_cells)) {
        out->status = absl::ResourceExhaustedError(absl::StrFormat(
            "refining %d region cells %d levels makes at least %.0f cells; this server returns at most %d "
            "(--max-cells)",
            Count(selected), spec.refine_levels, least, max_output_cells));
        return;
      }
    }
    core::RefineOptions options;
    if (spec.region.has_value()) options.region = *spec.region;
    options.size_field = size_field;
    options.levels = spec.refine_levels;
    options.size_ratio = spec.size_ratio;
    options.smooth_templates = spec.smooth_templates;
    options.feature_angle_deg = spec.feature_angle_deg;
    options.hausd = spec.hausd;
    options.sets = spec.sets;
    options.fields = spec.fields;
    options.input_validated = true;
    options.threads = threads;
    options.should_stop = [control] { return control->ShouldStop(); };
    absl::StatusOr<core::RefineResult> result = core::Refine(mesh, options);
    if (!result.ok()) {
      out->status = stopped(result.status());
      return;
    }
    out->output = std::move(result->mesh);
    out->diagnostics = wire::CommonDiagnostics(result->diagnostics);
    out->refine = std::move(result->diagnostics);
    out->sets = std::move(result->sets);
    out->unchanged = out->output == mesh;
    if (!out->unchanged) {
      out->fields = std::move(result->fields);
      out->field_reports = out->refine->field_reports;
    }
    old2new = std::move(result->old_verts2new_verts);
    new2old = std::move(result->new_cells2old_cells);
  } else {
    core::AdaptOptions options;
    options.size_field = size_field;
    options.rounds = spec.rounds;
    options.coarsen_levels = spec.levels;
    options.refine_levels = spec.refine_levels;
    options.feature_angle_deg = spec.feature_angle_deg;
    options.hausd = spec.hausd;
    options.sets = spec.sets;
    options.threads = threads;
    options.should_stop = [control] { return control->ShouldStop(); };
    absl::StatusOr<core::AdaptResult> result = core::Adapt(mesh, options);
    if (!result.ok()) {
      out->status = stopped(result.status());
      return;
    }
    out->output = std::move(result->mesh);
    out->diagnostics = wire::CommonDiagnostics(result->diagnostics);
    // What core::Adapt does not report, measured as coarsening reports it.
    const core::QualitySummary before = core::Summarize(report.cell_quality);
    const core::QualitySummary after = core::Summarize(core::ScaledJacobians(out->output, threads));
    out->diagnostics.input_nodes = mesh.nverts();
    out->diagnostics.output_nodes = out->output.nverts();
    out->diagnostics.min_scaled_jacobian_before = before.min;
    out->diagnostics.mean_scaled_jacobian_before = before.mean;
    out->diagnostics.mean_scaled_jacobian_after = after.mean;
    out->adapt = std::move(result->diagnostics);
    out->sets = std::move(result->sets);
    out->unchanged = out->output == mesh;
    old2new = std::move(result->old_verts2new_verts);
    new2old = std::move(result->new_cells2old_cells);
    if (absl::Status s = TransferFields(spec, mesh, old2new, new2old, out); !s.ok()) {
      out->status = s;
      return;
    }
  }
  if (out->unchanged) {
    out->fields = spec.fields;
    out->field_reports.assign(spec.fields.size(), core::FieldTransferReport{});
    return;
  }
  if (out->output.ncells() > max_output_cells) {
    out->status = absl::ResourceExhaustedError(absl::StrCat("the ", what, " mesh has ", out->output.ncells(),
                                                            " cells; this server returns at most ", max_output_cells,
                                                            " (--max-cells)"));
    return;
  }
  out->provenance.old_verts2new_verts = std::move(old2new);
  out->provenance.new_cells2old_cells = std::move(new2old);
}

void Run(const CoarsenSpec& spec, core::Mesh mesh, CallControl* control, const ProgressFn& progress, int threads,
         int64_t max_output_cells, JobOutcome* out) {
  auto stopped = [&] {
    if (!control->ShouldStop()) return false;
    out->status = control->StopStatus();
    return true;
  };
  if (stopped()) return;
  progress(v1::STAGE_VALIDATING, 0);
  auto start = Clock::now();
  // A threshold to a side set measures to that set's facets: taken before validation, which may reorient
  // cells (their facets keep their nodes).
  std::shared_ptr<const core::SizeField> size_field = spec.size_field;
  if (size_field && size_field->threshold.side_set_id.has_value()) {
    const int32_t id = *size_field->threshold.side_set_id;
    const auto& sides = spec.sets.side_sets;
    const auto set = std::find_if(sides.begin(), sides.end(), [&](const core::SideSet& s) { return s.id == id; });
    if (set == sides.end()) {
      out->status = absl::InvalidArgumentError(absl::StrCat("header.size_field.threshold.side_set_id ", id,
                                                            " names no side set of header.mesh.sets"));
      return;
    }
    absl::StatusOr<std::vector<core::Id>> facets = core::SideSetFacetNodes(mesh, *set);
    if (!facets.ok()) {
      out->status = absl::InvalidArgumentError(absl::StrCat("header.mesh.sets: ", facets.status().message()));
      return;
    }
    auto resolved = std::make_shared<core::SizeField>(*size_field);
    resolved->threshold.facet_nodes = *std::move(facets);
    size_field = std::move(resolved);
  }
  // Shared with core::Coarsen, which takes the input's quality and coincident nodes from it.
  auto report_ptr = std::make_shared<core::ValidationReport>();
  core::ValidationReport& report = *report_ptr;
  report.threads = threads;
  report.keep_quality = !spec.dry_run;
  const absl::Status valid = core::Validate(&mesh, &report);
  if (!valid.ok()) {
    out->status = absl::InvalidArgumentError(absl::StrCat("invalid mesh: ", valid.message()));
    return;
  }
  out->warnings = report.warnings;
  std::vector<uint8_t> selected;
  if (spec.region.has_value()) {
    absl::StatusOr<std::vector<uint8_t>> mask = core::SelectRegion(mesh, *spec.region, threads);
    if (!mask.ok()) {
      out->status = mask.status();  // INVALID_ARGUMENT naming the region field
      return;
    }
    if (Count(*mask) == 0) {
      out->status = absl::InvalidArgumentError("the region selects no cells of the mesh");
      return;
    }
    selected = *std::move(mask);
  }
  if (size_field) {
    // The core checks it too; here it is refused before any work, naming the request's field.
    if (absl::Status s = core::CheckSizeField(mesh, *size_field); !s.ok()) {
      out->status = absl::InvalidArgumentError(absl::StrCat("header.", s.message()));
      return;
    }
  }
  out->validate_ms = MsSince(start);
  progress(v1::STAGE_VALIDATING, 1);
  if (stopped()) return;

  start = Clock::now();
  if (!spec.dry_run && spec.operation != v1::OPERATION_COARSEN) {
    progress(v1::STAGE_COARSENING, 0);
    RunRefineOrAdapt(spec, mesh, size_field, selected, *report_ptr, threads, max_output_cells, control, out);
    if (!out->status.ok()) return;
    progress(v1::STAGE_COARSENING, 1);
  } else if (spec.dry_run) {
    out->output = std::move(mesh);
    out->sets = spec.sets;
    out->fields = spec.fields;
    out->field_reports.assign(spec.fields.size(), core::FieldTransferReport{});
    out->unchanged = true;
    DryRunDiagnostics(out->output, selected, &out->diagnostics);
  } else {
    progress(v1::STAGE_COARSENING, 0);
    core::CoarsenOptions options;
    if (spec.region.has_value()) options.region = *spec.region;
    options.size_field = size_field;
    options.levels = spec.levels;
    options.feature_angle_deg = spec.feature_angle_deg;
    options.hausd = spec.hausd;
    options.sets = spec.sets;
    // By work done (core/level_progress.h): below 1 until core::Coarsen has returned.
    options.on_progress = [&progress](double share) { progress(v1::STAGE_COARSENING, share); };
    options.should_stop = [control] { return control->ShouldStop(); };
    options.threads = threads;
    options.input_validated = true;  // core::Validate above, on this very mesh
    options.validation = std::move(report_ptr);
    if (spec.piece) {
      auto piece = std::make_shared<core::PieceContext>();
      piece->input_min_quality = spec.piece->input_min_quality;
      piece->frozen_nodes.assign(mesh.nverts(), 0);
      piece->frozen_cells.assign(mesh.ncells(), 0);
      for (uint32_t v : spec.piece->frozen_nodes) piece->frozen_nodes[v] = 1;
      for (uint32_t c : spec.piece->frozen_cells) piece->frozen_cells[c] = 1;
      // The rim must be outside the region's cells, or the stitch could not hold.
      for (core::Id c = 0; c < mesh.ncells(); ++c) {
        for (int i = 0; i < mesh.verts_per_cell() && selected[c]; ++i) {
          if (!piece->frozen_nodes[mesh.cell(c)[i]]) continue;
          out->status = absl::InvalidArgumentError(absl::StrCat("header.piece.frozen_nodes: node ", mesh.cell(c)[i],
                                                                " is a node of region cell ", c));
          return;
        }
      }
      options.piece = std::move(piece);
    }
    absl::StatusOr<core::CoarsenResult> result = core::Coarsen(mesh, options);
    if (!result.ok()) {
      out->status = absl::IsCancelled(result.status()) && control->reason() != CallControl::Reason::kNone
                        ? control->StopStatus()
                        : result.status();
      return;
    }
    out->output = std::move(result->mesh);
    out->diagnostics = std::move(result->diagnostics);
    out->sets = std::move(result->sets);
    out->kept_cells = result->kept_cells;
    out->kept_nodes = result->kept_nodes;
    out->unchanged = out->output == mesh;
    if (absl::Status s = TransferFields(spec, mesh, result->old_verts2new_verts, result->new_cells2old_cells, out);
        !s.ok()) {
      out->status = s;
      return;
    }
    if (!out->unchanged) {
      out->provenance.old_verts2new_verts = std::move(result->old_verts2new_verts);
      out->provenance.new_cells2old_cells = std::move(result->new_cells2old_cells);
    }
    progress(v1::STAGE_COARSENING, 1);
  }
  out->coarsen_ms = MsSince(start);
  if (stopped()) return;

  start = Clock::now();
  out->sha256 = wire::MeshSha256(out->output);
  out->checksum_ms = MsSince(start);
}

}  // namespace

absl::Status CallControl::StopStatus() const {
  switch (reason()) {
    case Reason::kNone:
      return absl::OkStatus();
    case Reason::kClient:
      return absl::CancelledError("the call was cancelled");
    case Reason::kDeadline:
      return absl::DeadlineExceededError("the call's deadline passed before the job finished");
    case Reason::kShutdown:
      return absl::UnavailableError("server shutting down: the job did not finish within the grace period");
    case Reason::kIdle:
      return absl::UnavailableError(
          "no request message arrived within the server's --idle-timeout; the upload was abandoned and its slot "
          "freed");
  }
  return absl::CancelledError("stopped");
}

JobOutcome RunCoarsenJob(const CoarsenSpec& spec, core::Mesh mesh, CallControl* control, const ProgressFn& progress,
                         int threads, int64_t max_output_cells) {
  JobOutcome out;
  try {
    Run(spec, std::move(mesh), control, progress, std::max(threads, 1), max_output_cells, &out);
  } catch (const std::exception& e) {
    out = JobOutcome{};
    out.status = absl::InternalError(absl::StrCat("the job failed: ", e.what()));
  }
  return out;
}

}  // namespace meshadapt::server
