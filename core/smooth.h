// SPDX-License-Identifier: Apache-2.0
// Local smoothing of a QUAD4 or HEX8 mesh: Laplacian start, then a max-min scaled-Jacobian optimiser. Only
// the nodes marked free move; free nodes on the mesh boundary slide along straight boundary runs (and, HEX8,
// within flat boundary faces).
#ifndef MESHADAPT_CORE_SMOOTH_H_
#define MESHADAPT_CORE_SMOOTH_H_

#include <cstdint>
#include <functional>
#include <vector>

#include "absl/types/span.h"
#include "core/ids.h"
#include "core/mesh.h"

namespace meshadapt::core {

class BoundaryModel;  // core/boundary_model.h

struct SmoothOptions {
  int laplacian_sweeps = 10;  // Jacobi sweeps over the free nodes
  int optimize_sweeps = 20;   // max-min passes (stop early when nothing improves)
  // The optimiser visits only free nodes of cells whose scaled Jacobian is below this (cheap on big
  // regions where Laplacian already does well).
  double optimize_below = 0.5;
  // Polled before every optimiser sweep; true stops smoothing early (the caller then abandons the result).
  std::function<bool()> should_stop;
  // When set (the model of the mesh's original boundary): the rules below for boundary nodes are replaced by
  // the model's classes. QUAD4: a free node of a smooth part slides between its boundary neighbours; HEX8: a
  // node of a smooth part moves in the plane of its faces' mean normal, a feature node between its two
  // neighbours along the feature; every such move is then projected onto the input boundary (its part or
  // curve). Corners, and nodes next to facets off the input boundary, stay.
  const BoundaryModel* boundary = nullptr;
  // Threads for the Laplacian (Jacobi) sweeps and the quality updates (core/parallel.h: the same result for
  // any count); the optimiser's Gauss-Seidel sweeps depend on the node order and stay serial.
  int threads = 1;
};

struct SmoothStats {
  double min_before = 0, min_after = 0;  // min scaled Jacobian over the cells touching free nodes
  int laplacian_sweeps = 0, optimize_sweeps = 0;
  int64_t moves = 0;  // accepted optimiser moves
};

// vert_is_free: nverts() flags. QUAD4: free interior nodes move in the plane; free boundary nodes move only
// along the straight line through their two boundary neighbours, if those three are collinear (else they
// stay), and stay strictly between those neighbours, so the boundary polyline as a point set and the area
// are unchanged.
// HEX8: free interior nodes move in space. A free node on boundary faces (facets without a neighbour):
//   - whose boundary faces all lie in one plane (each vertex within 1e-12 |p - x| of it) with one outward
//     normal, are convex, and fan once around it, slides in that plane; a move is kept only if those faces
//     stay convex with the same normal, so the node stays inside the polygon of its boundary neighbours;
//   - whose boundary faces lie in exactly two such planes, with the two neighbours along the planes' shared
//     edges collinear with it, slides along that line strictly between those neighbours (this includes the
//     straight vertical edges of a faceted cylinder wall);
//   - else stays (corners, curved or folded surfaces, points where parts of the boundary touch).
// So the boundary surface as a point set and the volume are unchanged (to rounding; bit-identical across an
// axis-aligned plane or line).
// Laplacian steps that would lower the minimum scaled Jacobian of a node's cells are not taken, so an
// already valid neighbourhood never becomes invalid. Deterministic. Precondition: a conforming mesh (it may
// have inverted cells: the optimiser tries to untangle them).
SmoothStats Smooth(Mesh* mesh, absl::Span<const uint8_t> vert_is_free, const SmoothOptions& options = {});

}  // namespace meshadapt::core

#endif  // MESHADAPT_CORE_SMOOTH_H_
