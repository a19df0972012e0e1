// SPDX-License-Identifier: Apache-2.0
// Local conforming refinement: the public entry point shared by quads and hexes (`meshadapt refine`).
// Each level refines once by templates (core/refine_templates.h: 3-refinement, transition templates, no
// hanging nodes); the driver selects the region, chains the levels, puts new boundary nodes on the input
// boundary model, carries blocks, side sets and node sets, composes the provenance and transfers fields.
#ifndef MESHADAPT_CORE_REFINE_H_
#define MESHADAPT_CORE_REFINE_H_

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "core/coarsen.h"
#include "core/field_transfer.h"
#include "core/ids.h"
#include "core/mesh.h"
#include "core/mesh_sets.h"

namespace meshadapt::core {

struct RefineOptions {
  Region region;   // the cells to refine (core/region.h selects them); ignored with size_field
  int levels = 1;  // level k refines the cells made from level k-1's region cells (1..8)
  // When set, `region` is ignored: each level refines the cells of the current mesh larger than
  // size_ratio x their target, and `levels` is the most levels run (it stops when none is).
  std::shared_ptr<const SizeField> size_field;
  double size_ratio = 1.4142135623730951;
  // The boundary model (core/boundary_model.h), as coarsening builds it: new boundary nodes are put back
  // onto the input boundary, corners stay.
  double feature_angle_deg = 45;
  double hausd = 0;
  // Smooth the nodes the transition templates make inside their cells (core/smooth.h: Laplacian, then the
  // max-min scaled-Jacobian optimiser); the fully refined cells and every input node stay as they are.
  bool smooth_templates = true;
  MeshSets sets;              // carried to the result (ValidateSets must pass)
  std::vector<Field> fields;  // transferred to the result (core/field_transfer.h) when not empty
  bool input_validated = false;  // the caller ran core::Validate on this mesh
  // Polled before each level and before the smoothing; returning true stops the run with CANCELLED.
  std::function<bool()> should_stop;
  int threads = 1;               // for the selection and the quality sweeps; the output never depends on it
};

struct RefineDiagnostics {
  Id input_cells = 0, input_nodes = 0;
  Id output_cells = 0, output_nodes = 0;
  Id region_cells_before = 0;  // input cells of the first level's region
  Id region_cells_after = 0;   // output cells made from them
  int levels_run = 0;
  std::vector<int64_t> level_region_cells;  // cells each level was asked to refine
  int64_t cells_refined = 0;    // summed over levels: cells split into 3^dim
  int64_t cells_templated = 0;  // summed over levels: cells replaced by a transition template
  double min_scaled_jacobian_before = 0, mean_scaled_jacobian_before = 0;
  double min_scaled_jacobian_after = 0, mean_scaled_jacobian_after = 0;
  Id inverted_cells_after = 0;
  bool conforming_after = false;
  double max_boundary_deviation = 0;  // of new boundary nodes from the input boundary, after projection
  int64_t boundary_nodes_projected = 0;
  std::vector<CoarsenDiagnostics::Count> blocks, side_sets, node_sets;
  std::vector<FieldTransferReport> field_reports;  // one per options.fields entry
  std::vector<std::string> notes;
  std::vector<StageTime> timing;
  double total_ms = 0;
};

struct RefineResult {
  Mesh mesh;
  // Provenance: output cell -> the input cell it lies in; output node -> the input node it is, or kNone for
  // a node the templates made. Input nodes are all kept and keep their ids (old_verts2new_verts is the
  // identity, as FieldTransfer takes it).
  std::vector<Id> new_cells2old_cells;
  std::vector<Id> new_verts2old_verts;
  std::vector<Id> old_verts2new_verts;
  MeshSets sets;
  std::vector<Field> fields;
  RefineDiagnostics diagnostics;
};

// Refines `mesh` (valid, QUAD4 or HEX8) inside the region, conformingly: the result is all-quad / all-hex,
// conforming, every cell sharing no node with a refined cell is its input cell bit for bit, and the input
// nodes keep their ids and places. An empty region is not an error (the mesh comes back with a note).
// Errors: INVALID_ARGUMENT for a bad region, levels outside 1..8, an invalid mesh, sets or fields;
// UNIMPLEMENTED from the cell templates (HEX8 until they land); INTERNAL when a post-condition fails.
absl::StatusOr<RefineResult> Refine(const Mesh& mesh, const RefineOptions& options);

}  // namespace meshadapt::core

#endif  // MESHADAPT_CORE_REFINE_H_
