// SPDX-License-Identifier: Apache-2.0
// Local numbering of the reference cells: the Gmsh / VTK linear order, so files and the wire need no
// reordering. Every table below is pinned by tests/core/reference_cell_test.cc.
#ifndef MESHADAPT_CORE_REFERENCE_CELL_H_
#define MESHADAPT_CORE_REFERENCE_CELL_H_

#include <array>
#include <cstdint>

namespace meshadapt::core {

// QUAD4, in the x-y plane, counter-clockwise seen from +z:
//
//        e2
//    3-------2        facet (edge) lf runs from vertex lf to vertex (lf+1)%4, so walking a facet the
//    |       |        cell lies on the left; the outward normal points to the right. Two neighbours
// e3 |       | e1     traverse their shared edge in opposite directions.
//    |       |
//    0-------1
//        e0
struct Quad4 {
  static constexpr int kVerts = 4;
  static constexpr int kFacets = 4;
  static constexpr int kFacetVerts = 2;
  static constexpr int kEdges = 4;
  static constexpr std::array<std::array<int8_t, 2>, 4> kFacet2Verts = {{{0, 1}, {1, 2}, {2, 3}, {3, 0}}};
  static constexpr std::array<std::array<int8_t, 2>, 4> kEdge2Verts = kFacet2Verts;
  // Corner lc and its two neighbours (next, previous): det[next-lc, prev-lc] > 0 for a valid cell.
  static constexpr std::array<std::array<int8_t, 2>, 4> kCorner2Verts = {{{1, 3}, {2, 0}, {3, 1}, {0, 2}}};
};

// HEX8 (right-handed: bottom 0-1-2-3 counter-clockwise seen from +z, top 4-7 above them):
//
//           7----------6          facets, vertices counter-clockwise seen from outside
//          /|         /|          (outward normal by the right-hand rule):
//         / |        / |            f0 bottom z=0 : 0 3 2 1     f3 right  x=1 : 1 2 6 5
//        4----------5  |            f1 top    z=1 : 4 5 6 7     f4 back   y=1 : 2 3 7 6
//        |  |       |  |            f2 front  y=0 : 0 1 5 4     f5 left   x=0 : 3 0 4 7
//        |  3-------|--2
//        | /        | /     z  y    edges: 0-1 1-2 2-3 3-0 (bottom), 4-5 5-6 6-7 7-4 (top),
//        |/         |/      | /            0-4 1-5 2-6 3-7 (vertical)
//        0----------1       |/__ x
//
// Two neighbours list their shared face in opposite cyclic orders.
struct Hex8 {
  static constexpr int kVerts = 8;
  static constexpr int kFacets = 6;
  static constexpr int kFacetVerts = 4;
  static constexpr int kEdges = 12;
  static constexpr std::array<std::array<int8_t, 4>, 6> kFacet2Verts = {
      {{0, 3, 2, 1}, {4, 5, 6, 7}, {0, 1, 5, 4}, {1, 2, 6, 5}, {2, 3, 7, 6}, {3, 0, 4, 7}}};
  static constexpr std::array<std::array<int8_t, 2>, 12> kEdge2Verts = {
      {{0, 1}, {1, 2}, {2, 3}, {3, 0}, {4, 5}, {5, 6}, {6, 7}, {7, 4}, {0, 4}, {1, 5}, {2, 6}, {3, 7}}};
  // Corner lc and its three edge neighbours, ordered so that det[a-lc, b-lc, c-lc] > 0 for a valid cell
  // (the corner frames of Sandia's Verdict library).
  static constexpr std::array<std::array<int8_t, 3>, 8> kCorner2Verts = {
      {{1, 3, 4}, {2, 0, 5}, {3, 1, 6}, {0, 2, 7}, {7, 5, 0}, {4, 6, 1}, {5, 7, 2}, {6, 4, 3}}};
};

}  // namespace meshadapt::core

#endif  // MESHADAPT_CORE_REFERENCE_CELL_H_
