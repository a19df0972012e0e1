// SPDX-License-Identifier: Apache-2.0
// Local coarsening of a QUAD4 mesh without a pillow, in the spirit of Tarini et al., "Practical quad mesh
// simplification" (2010): diagonal collapses from a priority queue (shortest diagonal first), doublet
// removal and smoothing that never lowers the worst cell of a node's star. Every operation is a checked
// transaction: it is undone if a cell around it degenerates, the mesh stops being conforming there, or the
// worst scaled Jacobian around it falls below the floor (or below what it was, when that is lower).
#ifndef MESHADAPT_CORE_QUAD_SIMPLIFY_H_
#define MESHADAPT_CORE_QUAD_SIMPLIFY_H_

#include <cstdint>
#include <functional>
#include <vector>

#include "core/coarsen.h"
#include "core/mesh.h"
#include "core/quad_pass.h"

namespace meshadapt::core {

struct QuadSimplifyOptions {
  // Stop once this share of the non-outside cells is gone (0.75: edges about twice as long, as a dual
  // level gives), or earlier when no valid operation remains.
  double remove_fraction = 0.75;
  double quality_floor = 0.3;         // scaled Jacobian an operation must keep (or what its cells had, if lower)
  std::function<bool()> should_stop;  // polled between rounds
};

// One local level on `mesh` (valid, conforming). Only movable nodes change: interior nodes that are not
// locked, not on a block interface, and all of whose cells are non-outside; so every cell with no movable
// node keeps its nodes and coordinates. Boundary nodes stay fixed. The result follows PassResult's contract
// (quad_pass.h): maps to the input nodes and cells, roles carried, one pair_nodes entry per operation.
// Counters (collapses, doublets, operations undone by reason) go to `diag`.
PassResult RunQuadSimplify(const Mesh& mesh, const std::vector<CellRole>& cell_roles,
                           const std::vector<uint8_t>& vert_locked, const QuadSimplifyOptions& options,
                           CoarsenDiagnostics* diag);

}  // namespace meshadapt::core

#endif  // MESHADAPT_CORE_QUAD_SIMPLIFY_H_
