// SPDX-License-Identifier: Apache-2.0
// Adaptation to one target size field in both directions (`meshadapt adapt`): cells much smaller than their
// target are coarsened (core/size_coarsen.h), cells much larger are refined (core/refine.h), round after
// round while the size fit improves.
#ifndef MESHADAPT_CORE_ADAPT_H_
#define MESHADAPT_CORE_ADAPT_H_

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "core/coarsen.h"
#include "core/ids.h"
#include "core/mesh.h"
#include "core/mesh_sets.h"
#include "core/size_field.h"

namespace meshadapt::core {

struct AdaptOptions {
  std::shared_ptr<const SizeField> size_field;  // required; node / cell values are on the input mesh
  int rounds = 3;        // at most this many rounds of (coarsen, then refine)
  int coarsen_levels = 8;  // per round, CoarsenToSize's most levels
  int refine_levels = 3;   // per round, Refine's most levels
  double feature_angle_deg = 45;
  double hausd = 0;
  MeshSets sets;  // carried to the result through every step
  int threads = 1;
  // Polled by every coarsening and refinement step; returning true stops the run with CANCELLED.
  std::function<bool()> should_stop;
};

struct AdaptRound {
  Id cells_before = 0, cells_after_coarsen = 0, cells_after_refine = 0;
  double within_factor_2 = 0;  // after the round: the share of cells within a factor of 2 of their target
};

struct AdaptDiagnostics {
  Id input_cells = 0, output_cells = 0;
  SizeFit fit_before, fit_after;  // achieved / target over every cell (coarsened_*: unused)
  std::vector<AdaptRound> rounds;
  double min_scaled_jacobian_after = 0;
  std::vector<std::string> notes;
  double total_ms = 0;
};

struct AdaptResult {
  Mesh mesh;
  // Provenance composed over the steps: an input cell per output cell; the output node each input node became
  // (kNone: removed by a coarsening).
  std::vector<Id> new_cells2old_cells;
  std::vector<Id> old_verts2new_verts;
  MeshSets sets;
  AdaptDiagnostics diagnostics;
};

// Coarsening goes first in a round: it needs the untouched structure (chords, sheets) that refinement
// templates break, while the templates refine any valid cell, coarsened transitions included. A round whose
// fit (within_factor_2) is not better than the one before is dropped and ends the run.
// Errors: INVALID_ARGUMENT without a size field or for a field that does not fit the mesh; those of
// Coarsen and Refine.
absl::StatusOr<AdaptResult> Adapt(const Mesh& mesh, const AdaptOptions& options);

}  // namespace meshadapt::core

#endif  // MESHADAPT_CORE_ADAPT_H_
