// SPDX-License-Identifier: Apache-2.0
// Region selection: a Region spec to a cell mask, and shaping the mask so it can be pillowed.
#ifndef MESHADAPT_CORE_REGION_H_
#define MESHADAPT_CORE_REGION_H_

#include <cstdint>
#include <vector>

#include "absl/status/statusor.h"
#include "core/coarsen.h"
#include "core/ids.h"
#include "core/mesh.h"

namespace meshadapt::core {

// ncells() flags: 1 when the cell's centroid is in the box / sphere, the cell is listed, or its block is
// listed. INVALID_ARGUMENT naming the field for a bad spec: box with lo > hi on an axis, radius <= 0 or
// non-finite values, cell id out of range (naming it), an empty cell or block list. An empty selection is
// not an error (all zeros).
// Boxes and spheres test the centroids on up to `threads` threads (the same mask for any count).
absl::StatusOr<std::vector<uint8_t>> SelectRegion(const Mesh& mesh, const Region& region, int threads = 1);

// Makes a selection pillowable, in place, growing it by at most `max_growth` (a fraction of its size):
//  1. closing: adds outside cells that share two or more edges with the selection (repeated), since
//     those make doublets at concave corners;
//  2. manifold: at every node, the selected cells around it must form one contiguous fan; where they form
//     several, the outside cells between them are added (or, past the growth cap, the smaller fans dropped).
//  3. HEX8: around every node and edge the selected cells must be connected through faces holding it (the
//     region must not touch itself along an edge or at a node); smaller pieces are dropped.
// facet2opp from BuildFacetAdjacency. Returns the number of cells added minus removed.
int64_t ShapeRegion(const Mesh& mesh, const std::vector<Id>& facet2opp, double max_growth,
                    std::vector<uint8_t>* cell_in_region);

}  // namespace meshadapt::core

#endif  // MESHADAPT_CORE_REGION_H_
