// SPDX-License-Identifier: Apache-2.0
// Pins the local numbering conventions of core/reference_cell.h on the unit square and cube.
#include "core/reference_cell.h"

#include <map>
#include <set>
#include <utility>

#include "gtest/gtest.h"

namespace meshadapt::core {
namespace {

constexpr double kCube[8][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};

TEST(ReferenceCellTest, HexFacetNormalsPointOutward) {
  for (int lf = 0; lf < Hex8::kFacets; ++lf) {
    const auto& f = Hex8::kFacet2Verts[lf];
    double centre[3] = {0, 0, 0};
    for (int i = 0; i < 4; ++i) {
      for (int k = 0; k < 3; ++k) centre[k] += kCube[f[i]][k] / 4;
    }
    // Newell normal of the facet polygon.
    double n[3] = {0, 0, 0};
    for (int i = 0; i < 4; ++i) {
      const double* a = kCube[f[i]];
      const double* b = kCube[f[(i + 1) % 4]];
      n[0] += (a[1] - b[1]) * (a[2] + b[2]);
      n[1] += (a[2] - b[2]) * (a[0] + b[0]);
      n[2] += (a[0] - b[0]) * (a[1] + b[1]);
    }
    double outward = 0;
    for (int k = 0; k < 3; ++k) outward += n[k] * (centre[k] - 0.5);
    EXPECT_GT(outward, 0) << "facet " << lf;
  }
}

TEST(ReferenceCellTest, EveryHexEdgeIsInExactlyTwoFacetsTraversedOppositely) {
  std::map<std::pair<int, int>, int> directed;
  for (const auto& f : Hex8::kFacet2Verts) {
    for (int i = 0; i < 4; ++i) ++directed[{f[i], f[(i + 1) % 4]}];
  }
  EXPECT_EQ(directed.size(), 24u);
  for (const auto& e : Hex8::kEdge2Verts) {
    EXPECT_EQ((directed[{e[0], e[1]}]), 1);
    EXPECT_EQ((directed[{e[1], e[0]}]), 1);
  }
}

TEST(ReferenceCellTest, EdgeTablesAreUniqueAndCoverFacets) {
  std::set<std::pair<int, int>> edges;
  for (const auto& e : Hex8::kEdge2Verts) edges.insert({std::min(e[0], e[1]), std::max(e[0], e[1])});
  EXPECT_EQ(edges.size(), 12u);
  std::set<std::pair<int, int>> quad_edges;
  for (const auto& e : Quad4::kEdge2Verts) quad_edges.insert({std::min(e[0], e[1]), std::max(e[0], e[1])});
  EXPECT_EQ(quad_edges.size(), 4u);
}

TEST(ReferenceCellTest, HexCornerFramesAreRightHandedEdges) {
  for (int lc = 0; lc < 8; ++lc) {
    const auto& n = Hex8::kCorner2Verts[lc];
    double e[3][3];
    for (int r = 0; r < 3; ++r) {
      for (int k = 0; k < 3; ++k) e[r][k] = kCube[n[r]][k] - kCube[lc][k];
      double len = 0;
      for (int k = 0; k < 3; ++k) len += e[r][k] * e[r][k];
      EXPECT_EQ(len, 1.0) << "corner " << lc << " neighbour " << r << " is not an edge";
    }
    const double det = e[0][0] * (e[1][1] * e[2][2] - e[1][2] * e[2][1]) -
                       e[0][1] * (e[1][0] * e[2][2] - e[1][2] * e[2][0]) +
                       e[0][2] * (e[1][0] * e[2][1] - e[1][1] * e[2][0]);
    EXPECT_EQ(det, 1.0) << "corner " << lc;
  }
}

TEST(ReferenceCellTest, QuadCornersAndFacetsAreCounterClockwise) {
  constexpr double kSquare[4][2] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  for (int lc = 0; lc < 4; ++lc) {
    const auto& n = Quad4::kCorner2Verts[lc];
    const double ax = kSquare[n[0]][0] - kSquare[lc][0], ay = kSquare[n[0]][1] - kSquare[lc][1];
    const double bx = kSquare[n[1]][0] - kSquare[lc][0], by = kSquare[n[1]][1] - kSquare[lc][1];
    EXPECT_EQ(ax * by - ay * bx, 1.0) << "corner " << lc;
  }
  for (int lf = 0; lf < 4; ++lf) {
    EXPECT_EQ(Quad4::kFacet2Verts[lf][0], lf);
    EXPECT_EQ(Quad4::kFacet2Verts[lf][1], (lf + 1) % 4);
  }
}

}  // namespace
}  // namespace meshadapt::core
