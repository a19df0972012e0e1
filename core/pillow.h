// SPDX-License-Identifier: Apache-2.0
// Pillowing (shrink-set): a new layer of cells around a set of cells, QUAD4 or HEX8.
#ifndef MESHADAPT_CORE_PILLOW_H_
#define MESHADAPT_CORE_PILLOW_H_

#include <cstdint>
#include <vector>

#include "core/ids.h"
#include "core/mesh.h"

namespace meshadapt::core {

class BoundaryModel;  // core/boundary_model.h

struct Pillowed {
  // Input nodes first, then one copy per node of the set's inner boundary; input cells first (the set's
  // cells now use the copies), then one pillow cell per facet of that boundary, in facet order.
  Mesh mesh;
  std::vector<Id> pillow2facet;  // the input facet (cell * FacetsPerCell + lf) each pillow cell stands on
  std::vector<Id> copy2vert;     // the input node each copy duplicates
};

// Pillows the cells with cell_in_set: every facet of a set cell whose neighbour is outside the set gets a
// pillow cell between it and the shrunk set. Facets on the mesh boundary get none, so the pillow goes
// through the boundary there. Pillow cells, in their local numbering:
//   QUAD4 (u, v, v', u') on set edge u -> v: edge 0 outside, edge 2 inside, edges 1 and 3 its rungs;
//   HEX8 (a', b', c', d', a, b, c, d) on set face a b c d (outward order): the bottom face (0) inside,
//   the top (1) outside, the vertical edges its rungs.
// A copy sits 30% of the way from its node to the mean centroid of the set cells at it; a node on the mesh
// boundary, or on a block interface inside the set, moves along that feature instead (toward the mean of
// the set's feature facets at it), so copies stay on their boundary or interface. Pillow cells take the
// block of the set cell they stand on. facet2opp from BuildFacetAdjacency(mesh). The result is conforming
// if the set's cells form one fan around every node (ShapeRegion). With `boundary` (the model of the input
// boundary, core/boundary_model.h), a copy of a node of a smooth part or feature curve moves toward its
// neighbours on the same part / curve and is then projected onto the input boundary (curved and noisy
// boundaries); block interfaces keep the exact rule.
Pillowed PillowCells(const Mesh& mesh, const std::vector<Id>& facet2opp, const std::vector<uint8_t>& cell_in_set,
                     const BoundaryModel* boundary = nullptr);

}  // namespace meshadapt::core

#endif  // MESHADAPT_CORE_PILLOW_H_
