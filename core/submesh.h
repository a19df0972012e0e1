// SPDX-License-Identifier: Apache-2.0
// Cutting a neighbourhood out of a mesh for local work, and putting the result back, so the cost of an
// edit follows the size of the edited region and not the mesh.
#ifndef MESHADAPT_CORE_SUBMESH_H_
#define MESHADAPT_CORE_SUBMESH_H_

#include <cstdint>
#include <vector>

#include "core/ids.h"
#include "core/mesh.h"

namespace meshadapt::core {

struct Submesh {
  Mesh mesh;                         // the cut-out cells, nodes renumbered (full-mesh order kept)
  std::vector<Id> sub2full_cell;     // mesh.ncells() full cell ids
  std::vector<Id> sub2full_vert;     // mesh.nverts() full node ids
  std::vector<uint8_t> vert_is_cut;  // node also used by a cell outside the submesh: it must not change
};

// The cells with cell_is_seed set plus every cell sharing a node with one of them. The sweeps over every
// cell run on up to `threads` threads (the same submesh for any count).
Submesh ExtractNeighbourhood(const Mesh& mesh, const std::vector<uint8_t>& cell_is_seed, int threads = 1);

// Replaces the submesh's cells of `full` with `result`. result_vert2sub maps each result node to the
// submesh node it continues (kNone for a new node); cut nodes must map to themselves and keep their
// coordinates. Cells outside the submesh keep their relative order and come first; nodes that survive keep
// their relative order, new nodes come last. Per-cell values (C) and per-node values (V) of the full mesh
// and the result are carried along the same way. full2out_verts / result2out_verts receive the node maps
// (kNone for full nodes that only submesh cells used).
template <typename C, typename V>
Mesh Stitch(const Mesh& full, const Submesh& sub, const Mesh& result, const std::vector<Id>& result_vert2sub,
            const std::vector<C>& full_cell_data, const std::vector<C>& result_cell_data, std::vector<C>* out_cell_data,
            const std::vector<V>& full_vert_data, const std::vector<V>& result_vert_data, std::vector<V>* out_vert_data,
            std::vector<Id>* full2out_verts, std::vector<Id>* result2out_verts);

}  // namespace meshadapt::core

#include "core/submesh_inl.h"

#endif  // MESHADAPT_CORE_SUBMESH_H_
