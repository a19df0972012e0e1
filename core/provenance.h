// SPDX-License-Identifier: Apache-2.0
// Provenance arrays for moving fields from the input mesh to a coarsened one.
#ifndef MESHADAPT_CORE_PROVENANCE_H_
#define MESHADAPT_CORE_PROVENANCE_H_

#include <cstdint>
#include <vector>

#include "core/ids.h"
#include "core/mesh.h"

namespace meshadapt::core {

// One input node per output node: the smallest input node mapped onto it (old2new, input nverts() entries,
// kNone for removed nodes); a node no input node maps onto (a pillow node that stayed) takes the node of
// the input cell it lies in (new_cells2old_cells of its first cell) nearest to it.
std::vector<Id> OutputNodeSources(const Mesh& input, const Mesh& output, const std::vector<Id>& old2new,
                                  const std::vector<Id>& new_cells2old_cells);

// One flag per output cell: 1 unless it is its input cell (new_cells2old_cells) bit for bit: the same
// nodes in the same order (through old2new) at the same coordinates. A cell a pass merged, split, moved a
// node of or rebuilt is 1; the cells a coarsening leaves alone are 0 (`meshadapt coarsen --quality-field`
// writes this as cell data `coarsened`). Works from the provenance alone, so the same on the service path.
std::vector<uint8_t> ChangedCells(const Mesh& input, const Mesh& output, const std::vector<Id>& old2new,
                                  const std::vector<Id>& new_cells2old_cells);

}  // namespace meshadapt::core

#endif  // MESHADAPT_CORE_PROVENANCE_H_
