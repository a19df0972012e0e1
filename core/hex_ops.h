// SPDX-License-Identifier: Apache-2.0
// Primitive hex operations on whole sheets and columns (core/hex_dual.h): sheet extraction and column
// collapse. Each returns a new mesh or an error and leaves the input untouched, so a failed operation is
// backed out by construction.
#ifndef MESHADAPT_CORE_HEX_OPS_H_
#define MESHADAPT_CORE_HEX_OPS_H_

#include <vector>

#include "absl/status/statusor.h"
#include "core/hex_dual.h"
#include "core/ids.h"
#include "core/mesh.h"

namespace meshadapt::core {

struct HexEdit {
  Mesh mesh;
  std::vector<Id> old_verts2new_verts;  // input nverts() entries
  std::vector<Id> new_cells2old_cells;  // output ncells() entries
};

// Removes the sheet's hexes and merges the two ends of every dual edge; a merged node goes to the midpoint
// (projected nowhere: callers keep boundary nodes on planar boundaries, where the midpoint stays on them).
// FAILED_PRECONDITION (the input is unchanged) when the sheet self-intersects or self-touches, or when the
// result would not be a valid conforming all-hex mesh.
absl::StatusOr<HexEdit> ExtractSheet(const Mesh& mesh, const Sheet& sheet, const EdgeTable& edges);

// Collapses every hex of the column: in each cross-section face (the faces the column passes through) the
// diagonal from local face corner `diagonal` (0 or 1) is merged, carried from face to face through the shared
// faces so the whole column agrees; the merged node goes to the diagonal's midpoint. The column's hexes
// disappear and their side neighbours are glued pairwise. FAILED_PRECONDITION when the column self-intersects
// or the result is not conforming (the geometry is left to smoothing: the result may have flat cells).
absl::StatusOr<HexEdit> CollapseColumn(const Mesh& mesh, const Column& column, int diagonal);

}  // namespace meshadapt::core

#endif  // MESHADAPT_CORE_HEX_OPS_H_
