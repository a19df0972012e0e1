// SPDX-License-Identifier: Apache-2.0
// Mesh validation: every check a mesh must pass before any algorithm touches it.
#ifndef MESHADAPT_CORE_VALIDATE_H_
#define MESHADAPT_CORE_VALIDATE_H_

#include <string>
#include <vector>

#include "absl/status/status.h"
#include "core/coincident.h"
#include "core/ids.h"
#include "core/mesh.h"

namespace meshadapt::core {

struct ValidationReport {
  std::vector<std::string> warnings;
  Id unused_verts = 0;      // vertices used by no cell (a warning, not an error)
  bool reoriented = false;  // every cell was numbered with the opposite orientation and has been flipped
  // In: keep the facet adjacency the checks build (the caller needs it next, e.g. for a BoundaryModel).
  bool keep_facet2opp = false;
  // In: keep each cell's ScaledJacobian (the Jacobian check computes most of it), for core::Coarsen.
  bool keep_quality = false;
  // In: threads for the checks (core/parallel.h: the same report and status for any count).
  int threads = 1;
  // Out, with keep_quality, for a valid mesh: ScaledJacobians(mesh) (after a reorientation); else empty.
  std::vector<double> cell_quality;
  // Out, with keep_facet2opp, for a valid mesh not reoriented: BuildFacetAdjacency(mesh); else empty.
  std::vector<Id> facet2opp;
  // Coincident duplicate nodes (core/coincident.h; a warning): pairs, and the lowest pair's ids.
  int64_t coincident_pairs = 0;
  Id first_coincident[2] = {kNone, kNone};
  // The search itself (FindCoincidentNodes), for a valid mesh: core::Coarsen reuses it.
  CoincidentNodes coincident;
};

// Whether a mesh of this many nodes and cells fits 32-bit ids (cells * facets and cells * edges too).
// For readers and the wire, to refuse before allocating. INVALID_ARGUMENT naming the count otherwise.
absl::Status CheckCounts(CellType type, int64_t nverts, int64_t ncells);

// Checks, in this order, and returns INVALID_ARGUMENT naming the first offending entity:
//   an empty mesh; array lengths (coords a multiple of 3, cell2verts of VertsPerCell, one block per cell);
//   sizes beyond int32 ids; NaN / Inf coordinates; QUAD4 vertices off one z plane; vertex ids out of range;
//   a vertex repeated in a cell; a facet shared by more than two cells; neighbours with inconsistent
//   orientation; inverted or degenerate cells (a corner with non-positive scaled Jacobian).
// A mesh whose cells are all inverted (clockwise quads, left-handed hexes) is flipped in place and reported
// as a warning with report->reoriented set. Unused vertices and coincident duplicate nodes (a seam,
// which coarsening leaves unchanged) are warnings. `report` may be null.
absl::Status Validate(Mesh* mesh, ValidationReport* report = nullptr);

// The same checks on a mesh that must already be right: a fully inverted mesh is an error here.
absl::Status CheckValid(const Mesh& mesh, ValidationReport* report = nullptr);

}  // namespace meshadapt::core

#endif  // MESHADAPT_CORE_VALIDATE_H_
