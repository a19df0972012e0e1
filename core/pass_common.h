// SPDX-License-Identifier: Apache-2.0
// What every coarsening pass (quad_pass, hex_pass, quad_simplify) hands the driver (coarsen.cc): cell roles,
// pair keys, the pass result with its node and cell maps, and the compaction of a merged working mesh into
// one.
#ifndef MESHADAPT_CORE_PASS_COMMON_H_
#define MESHADAPT_CORE_PASS_COMMON_H_

#include <cstdint>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "core/ids.h"
#include "core/mesh.h"

namespace meshadapt::core {

// What a cell is to the pipeline. Region cells are coarsened; transition cells are pillow remnants and
// outside cells changed by a cleanup (their nodes are smoothed); outside cells are never touched.
enum class CellRole : uint8_t { kOutside = 0, kRegion = 1, kTransition = 2 };

// A pair is named by the pillow piece and position of its first chord's first crossing; stable across
// reruns of the same pass, so the driver can ban pairs that left inverted cells.
using PairKey = std::pair<int32_t, int32_t>;

struct PassResult {
  Mesh mesh;
  std::vector<CellRole> cell_roles;
  std::vector<uint8_t> vert_locked;  // nodes that must not move (they belong to no region cell)
  std::vector<Id> vert2input;        // an input node merged into each output node (a locked one if any), or
                                     // kNone for a new pillow node
  std::vector<Id> input2output;      // input nverts(): the output node each input node became (kNone: removed)
  std::vector<Id> cell2input;        // an input cell each output cell comes from (a pillow cell: the cell it
                                     // stands on)
  bool changed = false;
  // Unchanged, but another sheet family could be tried on the same mesh (HEX8: this one's pairs were all
  // backed out or banned).
  bool try_next_family = false;
  // HEX8, changed: the cells the chosen family's pairs were planned to remove net of the pillow, and
  // whether a lower-ranked family exists (the driver tries it when far fewer cells went).
  int64_t planned_net = 0;
  bool other_families = false;
  // HEX8, unchanged because no family pays for the pillow: the best family's planned removal and the pillow.
  int64_t skipped_gain = 0, skipped_pillow = 0;
  int pairs = 0;
  int64_t doublets_removed = 0;  // HEX8: doublets the pass pillowed (counted when the driver keeps the pass)
  std::vector<Id> doublet_nodes;  // HEX8: their nodes (for the gate's reason)
  // HEX8, unchanged: region cells under the steps of a staircase pillow inside the chosen family's bands
  // (core/region_shape.h); the driver may drop them from the region and rerun the pass.
  std::vector<Id> step_cells;
  // For each accepted pair, its key and the output node ids its merges produced (for the validity gate).
  std::vector<std::pair<PairKey, std::vector<Id>>> pair_nodes;
  std::vector<std::string> notes;
};

class UndoableUnionFind;

// What a pass hands to CompactMerged: its working mesh (input nodes and cells first, then pillow ones),
// the merges, the deleted cells and the bookkeeping to carry.
struct MergedMesh {
  const Mesh* mesh;
  const UndoableUnionFind* uf;
  const std::vector<uint8_t>* dead;
  const std::vector<CellRole>* roles;
  const std::vector<uint8_t>* locked;
  Id input_nverts;
  Id first_pillow;                                                  // cells from here are pillow cells
  const std::vector<Id>* pillow2facet;                              // their facets in the input
  const std::vector<std::pair<PairKey, std::vector<Id>>>* touched;  // nodes each accepted operation merged
};

// Applies the merges and deletions: one node per class, at the position of the node pick(members)
// returns, or at the members' mean when it returns kNone; live cells in order; all maps of PassResult
// filled. Shared by the quad and hex passes.
PassResult CompactMerged(const MergedMesh& merged, const std::function<Id(const std::vector<Id>&)>& pick);

// A PassResult that changes nothing (identity maps), for passes that find nothing to do.
PassResult UnchangedPass(const Mesh& mesh, const std::vector<CellRole>& cell_roles,
                         const std::vector<uint8_t>& vert_locked);

}  // namespace meshadapt::core

#endif  // MESHADAPT_CORE_PASS_COMMON_H_
