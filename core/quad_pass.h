// SPDX-License-Identifier: Apache-2.0
// One coarsening pass on a QUAD4 mesh: pillow the region, pick one nested family of chords crossing it,
// pair them, turn each pair into one closed (or boundary-ended) chord with face collapses on the pillow,
// extract it, and clean doublets. Smoothing and the validity gate are the driver's (coarsen.cc).
#ifndef MESHADAPT_CORE_QUAD_PASS_H_
#define MESHADAPT_CORE_QUAD_PASS_H_

#include <cstdint>
#include <functional>
#include <set>
#include <utility>
#include <vector>

#include "core/coarsen.h"
#include "core/ids.h"
#include "core/mesh.h"
#include "core/pass_common.h"

namespace meshadapt::core {

class BoundaryModel;  // core/boundary_model.h

// Runs one pass. `cell_roles` marks the region (kRegion), the earlier transition and the outside;
// `vert_locked` the nodes that belong to no cell of the user's region (they keep their position and
// the result says which nodes are still locked). `banned` pairs are not formed. Counters go to `diag` (chords
// considered / rejected with reasons / paired / extracted, operations backed out, doublets). The mesh must be valid and
// conforming.
// `boundary` (may be null: exact straight runs only) is the model of the input boundary: chords may end on
// or run along its smooth parts (core/boundary_model.h).
PassResult RunQuadPass(const Mesh& mesh, const std::vector<CellRole>& cell_roles,
                       const std::vector<uint8_t>& vert_locked, const std::set<PairKey>& banned,
                       CoarsenDiagnostics* diag, const BoundaryModel* boundary = nullptr);

}  // namespace meshadapt::core

#endif  // MESHADAPT_CORE_QUAD_PASS_H_
