// SPDX-License-Identifier: Apache-2.0
#include "proto/wire/refine_wire.h"

#include "proto/wire/mesh_wire.h"

namespace meshadapt::wire {

core::CoarsenDiagnostics CommonDiagnostics(const core::RefineDiagnostics& d) {
  core::CoarsenDiagnostics c;
  c.input_cells = d.input_cells;
  c.input_nodes = d.input_nodes;
  c.output_cells = d.output_cells;
  c.output_nodes = d.output_nodes;
  c.region_cells_before = d.region_cells_before;
  c.region_cells_after = d.region_cells_after;
  c.levels_run = d.levels_run;
  c.min_scaled_jacobian_before = d.min_scaled_jacobian_before;
  c.mean_scaled_jacobian_before = d.mean_scaled_jacobian_before;
  c.min_scaled_jacobian_after = d.min_scaled_jacobian_after;
  c.mean_scaled_jacobian_after = d.mean_scaled_jacobian_after;
  c.inverted_cells_after = d.inverted_cells_after;
  c.conforming_after = d.conforming_after;
  c.blocks = d.blocks;
  c.side_sets = d.side_sets;
  c.node_sets = d.node_sets;
  c.notes = d.notes;
  c.timing = d.timing;
  c.total_ms = d.total_ms;
  c.boundary.max_deviation = d.max_boundary_deviation;
  return c;
}

core::CoarsenDiagnostics CommonDiagnostics(const core::AdaptDiagnostics& d) {
  core::CoarsenDiagnostics c;
  c.input_cells = d.input_cells;
  c.output_cells = d.output_cells;
  c.levels_run = static_cast<int>(d.rounds.size());
  c.min_scaled_jacobian_after = d.min_scaled_jacobian_after;
  c.conforming_after = true;  // core::Adapt returns only conforming meshes
  c.notes = d.notes;
  c.total_ms = d.total_ms;
  c.size_fit = d.fit_after;
  return c;
}

void RefineDiagnosticsToProto(const core::RefineDiagnostics& d, v1::RefineDiagnostics* out) {
  out->Clear();
  out->mutable_level_region_cells()->Add(d.level_region_cells.begin(), d.level_region_cells.end());
  out->set_cells_refined(d.cells_refined);
  out->set_cells_templated(d.cells_templated);
  out->set_max_boundary_deviation(d.max_boundary_deviation);
  out->set_boundary_nodes_projected(d.boundary_nodes_projected);
}

void AdaptDiagnosticsToProto(const core::AdaptDiagnostics& d, v1::AdaptDiagnostics* out) {
  out->Clear();
  SizeFitToProto(d.fit_before, out->mutable_fit_before());
  SizeFitToProto(d.fit_after, out->mutable_fit_after());
  for (const core::AdaptRound& r : d.rounds) {
    v1::AdaptRound* p = out->add_rounds();
    p->set_cells_before(r.cells_before);
    p->set_cells_after_coarsen(r.cells_after_coarsen);
    p->set_cells_after_refine(r.cells_after_refine);
    p->set_within_factor_2(r.within_factor_2);
  }
}

core::RefineDiagnostics RefineDiagnosticsFromProto(const v1::CoarsenDiagnostics& p) {
  const core::CoarsenDiagnostics c = DiagnosticsFromProto(p);
  core::RefineDiagnostics d;
  d.input_cells = c.input_cells;
  d.input_nodes = c.input_nodes;
  d.output_cells = c.output_cells;
  d.output_nodes = c.output_nodes;
  d.region_cells_before = c.region_cells_before;
  d.region_cells_after = c.region_cells_after;
  d.levels_run = c.levels_run;
  d.min_scaled_jacobian_before = c.min_scaled_jacobian_before;
  d.mean_scaled_jacobian_before = c.mean_scaled_jacobian_before;
  d.min_scaled_jacobian_after = c.min_scaled_jacobian_after;
  d.mean_scaled_jacobian_after = c.mean_scaled_jacobian_after;
  d.inverted_cells_after = c.inverted_cells_after;
  d.conforming_after = c.conforming_after;
  d.blocks = c.blocks;
  d.side_sets = c.side_sets;
  d.node_sets = c.node_sets;
  d.notes = c.notes;
  d.timing = c.timing;
  d.total_ms = c.total_ms;
  const v1::RefineDiagnostics& r = p.refine();
  d.level_region_cells.assign(r.level_region_cells().begin(), r.level_region_cells().end());
  d.cells_refined = r.cells_refined();
  d.cells_templated = r.cells_templated();
  d.max_boundary_deviation = r.max_boundary_deviation();
  d.boundary_nodes_projected = r.boundary_nodes_projected();
  return d;
}

core::AdaptDiagnostics AdaptDiagnosticsFromProto(const v1::CoarsenDiagnostics& p) {
  core::AdaptDiagnostics d;
  d.input_cells = static_cast<core::Id>(p.input_cells());
  d.output_cells = static_cast<core::Id>(p.output_cells());
  d.min_scaled_jacobian_after = p.min_scaled_jacobian_after();
  d.notes.assign(p.notes().begin(), p.notes().end());
  d.total_ms = p.total_ms();
  d.fit_before = SizeFitFromProto(p.adapt().fit_before());
  d.fit_after = SizeFitFromProto(p.adapt().fit_after());
  for (const v1::AdaptRound& r : p.adapt().rounds()) {
    d.rounds.push_back({static_cast<core::Id>(r.cells_before()), static_cast<core::Id>(r.cells_after_coarsen()),
                        static_cast<core::Id>(r.cells_after_refine()), r.within_factor_2()});
  }
  return d;
}

}  // namespace meshadapt::wire
