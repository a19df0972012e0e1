// SPDX-License-Identifier: Apache-2.0
// Coincident duplicate nodes: distinct node ids at the same point, as a crack or two parts meshed
// separately leave them. Valid for the mesh model (each side is a boundary of its own), but a seam that
// coarsening must not open: validation reports it, the driver keeps its cells as they are.
#ifndef MESHADAPT_CORE_COINCIDENT_H_
#define MESHADAPT_CORE_COINCIDENT_H_

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "core/ids.h"
#include "core/mesh.h"

namespace meshadapt::core {

// Nodes closer than this share a point: this times the bounding box diagonal (far above the noise of a
// coordinate written with 15+ significant digits, far below any real cell size).
inline constexpr double kCoincidentTolerance = 1e-10;

struct CoincidentNodes {
  int64_t pairs = 0;                         // node pairs at the same point (k nodes at one point: k - 1 pairs)
  int64_t nodes = 0;                         // nodes that have a coincident partner
  std::array<Id, 2> first = {kNone, kNone};  // the pair with the lowest ids (first[0] < first[1])
  std::vector<uint8_t> vert_is_coincident;   // nverts(), 1 for a node with a partner; empty when pairs == 0
};

// Sort-based (O(n log n), no hashing): coordinates are rounded to a grid of kCoincidentTolerance times the
// bounding-box diagonal and sorted with their ids; nodes with the same rounded point are coincident. Two
// nodes within the tolerance that round to neighbouring grid points are not found (rare: it needs them to
// straddle a grid line at 1e-10 of the diagonal). Unused nodes count too. Deterministic, and the same for
// any number of threads (core/parallel.h).
CoincidentNodes FindCoincidentNodes(const Mesh& mesh, int threads = 1);

// The cells coarsening must not put in its region so that a seam stays matched: those with a node in a
// cell that has a coincident node. The driver changes region cells and the cells sharing a node with them,
// so keeping these out leaves every cell at the seam, and its nodes, exactly as they are. ncells() flags.
std::vector<uint8_t> CellsNearSeam(const Mesh& mesh, const CoincidentNodes& coincident);

// Coarsen's note on a seam: its pairs, the first pair, and the region cells kept out of the region there.
std::string SeamNote(const CoincidentNodes& coincident, int64_t left_out);

}  // namespace meshadapt::core

#endif  // MESHADAPT_CORE_COINCIDENT_H_
