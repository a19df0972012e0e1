// SPDX-License-Identifier: Apache-2.0
// The dual of a hex mesh: sheets (layers of hexes through a class of parallel edges) and columns (hexes
// joined through opposite faces, the intersection of two sheets).
#ifndef MESHADAPT_CORE_HEX_DUAL_H_
#define MESHADAPT_CORE_HEX_DUAL_H_

#include <array>
#include <cstdint>
#include <vector>

#include "core/adjacency.h"
#include "core/csr.h"
#include "core/ids.h"
#include "core/mesh.h"

namespace meshadapt::core {

// The three classes of parallel edges of a hex (reference_cell.h numbering): X = edges 0 2 4 6
// (0-1 3-2 4-5 7-6), Y = edges 3 1 7 5 (0-3 1-2 4-7 5-6), Z = edges 8 9 10 11 (0-4 1-5 2-6 3-7).
inline constexpr std::array<int8_t, 12> kHexEdgeClass = {0, 1, 0, 1, 0, 1, 0, 1, 2, 2, 2, 2};
inline constexpr std::array<std::array<int8_t, 4>, 3> kHexClassEdges = {{{0, 2, 4, 6}, {3, 1, 7, 5}, {8, 9, 10, 11}}};
// The two faces a class's edges run between: X between left (5) and right (3), Y front (2) and back (4),
// Z bottom (0) and top (1).
inline constexpr std::array<std::array<int8_t, 2>, 3> kHexClassFaces = {{{5, 3}, {2, 4}, {0, 1}}};
// The face opposite each face.
inline constexpr std::array<int8_t, 6> kHexOppositeFace = {1, 0, 4, 5, 2, 3};

struct SheetCell {
  Id cell;
  int8_t edge_class;  // the class of this hex's edges that are dual edges of the sheet
};

struct Sheet {
  std::vector<SheetCell> cells;    // breadth-first from the seed, deterministic
  std::vector<Id> dual_edges;      // edge ids (EdgeTable) crossed by the sheet, sorted
  bool self_intersecting = false;  // some hex is in the sheet through two edge classes
  bool self_touching = false;      // the rung endpoints cannot be split into two consistent sides
  bool closed = false;             // it never reaches the mesh boundary (no side face of a sheet hex on it)
};

// Edge -> cell-edge incidence for sheet tracing: row e lists c * 12 + le for every hex c whose local edge le
// is edge e, in increasing order.
Csr BuildEdgeToCellEdges(const Mesh& mesh, const EdgeTable& edges);

// The sheet through local edge `edge` of hex `cell`. `edges` and `edge2cell_edges` from BuildEdgeTable and
// BuildEdgeToCellEdges; facet2opp from BuildFacetAdjacency (for `closed`).
Sheet TraceSheet(const Mesh& mesh, const std::vector<Id>& facet2opp, const EdgeTable& edges, const Csr& edge2cell_edges,
                 Id cell, int edge);

// One hex of a column and the local face it enters through (it leaves through the opposite face).
struct ColumnStep {
  Id cell;
  int8_t entry;
};

struct Column {
  std::vector<ColumnStep> steps;
  bool closed = false;
  bool self_intersecting = false;  // some hex is crossed through two of its face pairs
};

// The column through local face `face` of hex `cell`, both ways.
Column TraceColumn(const Mesh& mesh, const std::vector<Id>& facet2opp, Id cell, int face);

}  // namespace meshadapt::core

#endif  // MESHADAPT_CORE_HEX_DUAL_H_
