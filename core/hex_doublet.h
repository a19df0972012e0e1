// SPDX-License-Identifier: Apache-2.0
// Hex doublets: two hexes sharing two or more faces. Around the edge (or corner) the shared faces meet at,
// the two hexes are the only cells, so each has a dihedral angle of about 180 degrees there and a scaled
// Jacobian near 0: a pass that leaves one makes the validity gate back its pairs out. Seen after hex
// passes: a pillow hex folded against a cell of the first outside layer, sharing the two faces around an
// edge (chains of them along a line of such edges) or the three faces around a corner.
#ifndef MESHADAPT_CORE_HEX_DOUBLET_H_
#define MESHADAPT_CORE_HEX_DOUBLET_H_

#include <cstdint>
#include <vector>

#include "core/mesh.h"
#include "core/pass_common.h"

namespace meshadapt::core {

class BoundaryModel;  // core/boundary_model.h

struct HexDoublet {
  Id a = 0, b = 0;  // a < b
  int shared = 0;   // faces they share (2 or 3)
};

// Every pair of hexes sharing at least two faces, by (a, b). facet2opp from BuildFacetAdjacency.
std::vector<HexDoublet> FindHexDoublets(const Mesh& mesh, const std::vector<Id>& facet2opp);

// Removes the doublets a pass left by pillowing them (Mitchell and Tautges, "Pillowing doublets", 1995): of
// each doublet the hex the pass changed (not a cell of the outside layer) joins a shrink set, shaped to one
// fan per node, and a layer of hexes goes around the set, so the shared faces no longer meet at one edge
// or corner between the same two hexes and smoothing can open the flat angle there. A merge of the two
// hexes is no local remedy: the shared edges run in chains whose ends have other cells around them, and
// the union of a corner doublet is not a hex. One transaction: kept only when the result is conforming and
// some doublet is gone. New cells are transition cells on the input cell of the hex they stand on, new
// nodes free. Returns the doublets removed. `boundary` as for PillowCells.
int64_t PillowHexDoublets(PassResult* r, const BoundaryModel* boundary);

}  // namespace meshadapt::core

#endif  // MESHADAPT_CORE_HEX_DOUBLET_H_
