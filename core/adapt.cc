// SPDX-License-Identifier: Apache-2.0
// Adaptation: rounds of CoarsenToSize then Refine on one size field.
#include "core/adapt.h"

#include <chrono>
#include <utility>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "core/quality.h"
#include "core/refine.h"
#include "core/size_coarsen.h"

namespace meshadapt::core {
namespace {

// The field for a mesh derived from the input: analytic fields as they are; node and cell values as cell
// values on `mesh` (the value of the input cell each cell comes from), since those are defined on the input.
std::shared_ptr<const SizeField> FieldOn(const std::shared_ptr<const SizeField>& field, const Mesh& input,
                                         const Mesh& mesh, const std::vector<Id>& cell2in) {
  if (field->kind != SizeField::Kind::kNodeValues && field->kind != SizeField::Kind::kCellValues) return field;
  auto on = std::make_shared<SizeField>();
  on->kind = SizeField::Kind::kCellValues;
  on->values = TargetSizes(*field, input, mesh, cell2in);
  return on;
}

SizeFit Fit(const SizeField& field, const Mesh& input, const Mesh& mesh, const std::vector<Id>& cell2in) {
  SizeFit fit;
  FillSizeFit(CellSizes(mesh), TargetSizes(field, input, mesh, cell2in), std::vector<uint8_t>(mesh.ncells(), 0),
              &fit);
  return fit;
}

}  // namespace

absl::StatusOr<AdaptResult> Adapt(const Mesh& mesh, const AdaptOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  if (!options.size_field) return absl::InvalidArgumentError("adapt needs a size field");
  if (absl::Status s = CheckSizeField(mesh, *options.size_field); !s.ok()) return s;
  if (options.rounds < 1) return absl::InvalidArgumentError("rounds must be at least 1");
  AdaptResult best;
  best.mesh = mesh;
  best.sets = options.sets;
  best.new_cells2old_cells.resize(mesh.ncells());
  for (Id c = 0; c < mesh.ncells(); ++c) best.new_cells2old_cells[c] = c;
  best.old_verts2new_verts.resize(mesh.nverts());
  for (Id v = 0; v < mesh.nverts(); ++v) best.old_verts2new_verts[v] = v;
  AdaptDiagnostics& diag = best.diagnostics;
  diag.input_cells = mesh.ncells();
  diag.fit_before = Fit(*options.size_field, mesh, mesh, best.new_cells2old_cells);
  double best_fit = diag.fit_before.within_factor_2;
  for (int round = 0; round < options.rounds; ++round) {
    AdaptRound r;
    r.cells_before = best.mesh.ncells();
    // Coarsen where cells are much smaller than their target.
    CoarsenOptions coarsen;
    coarsen.size_field = FieldOn(options.size_field, mesh, best.mesh, best.new_cells2old_cells);
    coarsen.levels = options.coarsen_levels;
    coarsen.feature_angle_deg = options.feature_angle_deg;
    coarsen.hausd = options.hausd;
    coarsen.sets = best.sets;
    coarsen.threads = options.threads;
    coarsen.should_stop = options.should_stop;
    absl::StatusOr<CoarsenResult> c = Coarsen(best.mesh, coarsen);
    if (!c.ok()) return c.status();
    std::vector<Id> cell2in(c->mesh.ncells()), old2new(mesh.nverts());
    for (Id k = 0; k < c->mesh.ncells(); ++k) cell2in[k] = best.new_cells2old_cells[c->new_cells2old_cells[k]];
    for (Id v = 0; v < mesh.nverts(); ++v) {
      const Id mid = best.old_verts2new_verts[v];
      old2new[v] = mid == kNone ? kNone : c->old_verts2new_verts[mid];
    }
    r.cells_after_coarsen = c->mesh.ncells();
    // Refine where cells are much larger (refinement keeps node ids, so old2new stays).
    RefineOptions refine;
    refine.size_field = FieldOn(options.size_field, mesh, c->mesh, cell2in);
    refine.levels = options.refine_levels;
    refine.feature_angle_deg = options.feature_angle_deg;
    refine.hausd = options.hausd;
    refine.sets = c->sets;
    refine.input_validated = true;  // Coarsen's output is valid
    refine.threads = options.threads;
    refine.should_stop = options.should_stop;
    absl::StatusOr<RefineResult> f = Refine(c->mesh, refine);
    if (!f.ok()) return f.status();
    for (Id& p : f->new_cells2old_cells) p = cell2in[p];
    r.cells_after_refine = f->mesh.ncells();
    const SizeFit fit = Fit(*options.size_field, mesh, f->mesh, f->new_cells2old_cells);
    r.within_factor_2 = fit.within_factor_2;
    diag.rounds.push_back(r);
    if (fit.within_factor_2 <= best_fit) {
      diag.notes.push_back(absl::StrCat("round ", round + 1, " did not improve the size fit (",
                                        fit.within_factor_2, " <= ", best_fit, "): dropped"));
      break;
    }
    best_fit = fit.within_factor_2;
    best.mesh = std::move(f->mesh);
    best.new_cells2old_cells = std::move(f->new_cells2old_cells);
    best.old_verts2new_verts = std::move(old2new);
    best.sets = std::move(f->sets);
  }
  diag.output_cells = best.mesh.ncells();
  diag.fit_after = Fit(*options.size_field, mesh, best.mesh, best.new_cells2old_cells);
  diag.min_scaled_jacobian_after = Summarize(ScaledJacobians(best.mesh, options.threads)).min;
  diag.total_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  return best;
}

}  // namespace meshadapt::core
