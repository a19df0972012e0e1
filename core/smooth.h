// SPDX-License-Identifier: Apache-2.0
// Local smoothing of a QUAD4 mesh: Laplacian start, then a max-min scaled-Jacobian optimiser. Only the
// nodes marked free move; free nodes on the mesh boundary slide along straight boundary runs.
#ifndef MESHADAPT_CORE_SMOOTH_H_
#define MESHADAPT_CORE_SMOOTH_H_

#include <cstdint>
#include <vector>

#include "absl/types/span.h"
#include "core/ids.h"
#include "core/mesh.h"

namespace meshadapt::core {

struct SmoothOptions {
  int laplacian_sweeps = 10;  // Jacobi sweeps over the free nodes
  int optimize_sweeps = 20;   // max-min passes (stop early when nothing improves)
  // The optimiser visits only free nodes of cells whose scaled Jacobian is below this (cheap on big
  // regions where Laplacian already does well).
  double optimize_below = 0.5;
};

struct SmoothStats {
  double min_before = 0, min_after = 0;  // min scaled Jacobian over the cells touching free nodes
  int laplacian_sweeps = 0, optimize_sweeps = 0;
  int64_t moves = 0;  // accepted optimiser moves
};

// vert_is_free: nverts() flags. Free interior nodes move in the plane; free boundary nodes move only along
// the straight line through their two boundary neighbours, if those three are collinear (else they stay),
// and stay strictly between those neighbours, so the boundary polyline as a point set and the area are
// unchanged. Laplacian steps that would lower the minimum scaled Jacobian of a node's cells are not taken,
// so an already valid neighbourhood never becomes invalid. Deterministic. Precondition: a conforming
// QUAD4 mesh (it may have inverted cells: the optimiser tries to untangle them).
SmoothStats Smooth(Mesh* mesh, absl::Span<const uint8_t> vert_is_free, const SmoothOptions& options = {});

}  // namespace meshadapt::core

#endif  // MESHADAPT_CORE_SMOOTH_H_
