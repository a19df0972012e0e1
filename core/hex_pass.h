// SPDX-License-Identifier: Apache-2.0
// One coarsening pass on a HEX8 mesh (the 3D counterpart of quad_pass.h, with sheets for chords and
// column collapses of pillow rings for face collapses). Smoothing and the validity gate are the driver's.
#ifndef MESHADAPT_CORE_HEX_PASS_H_
#define MESHADAPT_CORE_HEX_PASS_H_

#include <set>
#include <vector>

#include "core/coarsen.h"
#include "core/mesh.h"
#include "core/pass_common.h"

namespace meshadapt::core {

// Same contract as RunQuadPass, for HEX8 meshes. The pass picks one sheet family (direction) from a
// ranking (families that pay for their pillow first, then more sheets, then more cells removed);
// family_rank > 0 takes a lower one, for a retry after the first choice changed nothing. `boundary` (may be
// null: exact planes only) is the model of the input boundary (core/boundary_model.h): sheets may end on or
// run along its smooth parts, feature nodes merge only along their curve, corners never. With
// report_steps, a family whose bands hold staircase steps changes nothing and lists the region cells under
// them in step_cells.
PassResult RunHexPass(const Mesh& mesh, const std::vector<CellRole>& cell_roles,
                      const std::vector<uint8_t>& vert_locked, const std::set<PairKey>& banned,
                      CoarsenDiagnostics* diag, int family_rank = 0, const BoundaryModel* boundary = nullptr,
                      bool report_steps = false);

}  // namespace meshadapt::core

#endif  // MESHADAPT_CORE_HEX_PASS_H_
