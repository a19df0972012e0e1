// SPDX-License-Identifier: Apache-2.0
// Local coarsening of a QUAD4 mesh without a pillow, in the spirit of Tarini et al., "Practical quad mesh
// simplification" (2010): diagonal collapses from a priority queue (shortest diagonal relative to the cell's
// target size first), doublet removal, edge rotations and smoothing that never lowers the worst cell of a
// node's star. Every operation is a checked transaction: it is undone if a cell around it degenerates, the
// mesh stops being conforming there, a cell grows past its target size, or the worst scaled Jacobian around
// it falls below the floor (or below what it was, when that is lower).
#ifndef MESHADAPT_CORE_QUAD_SIMPLIFY_H_
#define MESHADAPT_CORE_QUAD_SIMPLIFY_H_

#include <cstdint>
#include <functional>
#include <vector>

#include "core/boundary_model.h"
#include "core/coarsen.h"
#include "core/mesh.h"
#include "core/pass_common.h"

namespace meshadapt::core {

struct QuadSimplifyOptions {
  // Stop once this share of the non-outside cells is gone (0.75: edges about twice as long, as a dual
  // level gives), or earlier when no valid operation remains.
  double remove_fraction = 0.75;
  double quality_floor = 0.3;         // scaled Jacobian an operation must keep (or what its cells had, if lower)
  std::function<bool()> should_stop;  // polled between rounds
  // The input's boundary (nullptr: every boundary node stays). With it, boundary nodes of smooth parts
  // move and merge too (see RunQuadSimplify).
  const BoundaryModel* boundary = nullptr;
  // A target size per cell of the mesh (size as core/size_field.h measures it: sqrt(area)); empty: every
  // cell aims at twice its size at the start. With targets the engine ranks the cells by area / target
  // area (smallest first), collapses only cells below candidate_below times their target area, and no cell
  // may grow past max_growth times it; remove_fraction still caps the level.
  std::vector<double> target_sizes;
  double candidate_below = 0.5;  // area / target area: a cell at size / target >= 0.71 is left as it is
  double max_growth = 1.6;       // area / target area: 1.26 in size
};

// One local level on `mesh` (valid, conforming). Only movable nodes move or go: interior nodes that are not
// locked, not on a block interface, and all of whose cells are non-outside. A node that must stay (on the
// boundary, the region's border, an interface) can absorb a movable one across a diagonal, at its own
// place; so every cell with no movable node keeps its nodes and coordinates, and the boundary and the
// interfaces are unchanged. Each level's cell targets are options.target_sizes squared, or four times the
// cells' areas at its start. The
// result follows PassResult's contract (pass_common.h): maps to the input nodes and cells, roles carried, one
// pair_nodes entry per collapse; a note gives the counts (collapses, doublets, rotations, undone by reason)
// and doublets go to diag->doublets_removed.
// With options.boundary, a boundary node of a smooth part (BoundaryModel::Classify: kSmooth) that is not
// locked and all of whose cells are non-outside cells of one block is movable too: it may absorb an
// interior node (and then slide), and a cell left with two boundary edges on one smooth part (its middle
// node in no other cell) is collapsed along the boundary: the middle node goes, its two neighbours merge
// (at the projected midpoint, or at the one that must stay). Boundary nodes that move are projected back
// onto the input boundary (their part), and an operation is undone if a boundary edge it changed ends
// further than hausd from the input boundary (FacetDeviation > 1). Corners never move.
PassResult RunQuadSimplify(const Mesh& mesh, const std::vector<CellRole>& cell_roles,
                           const std::vector<uint8_t>& vert_locked, const QuadSimplifyOptions& options,
                           CoarsenDiagnostics* diag);

}  // namespace meshadapt::core

#endif  // MESHADAPT_CORE_QUAD_SIMPLIFY_H_
