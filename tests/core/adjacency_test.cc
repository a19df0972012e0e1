// SPDX-License-Identifier: Apache-2.0
// Exact adjacency of tiny meshes, written out by hand, plus the two adjacency errors.
#include "core/adjacency.h"

#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "tests/testing/mesh_builders.h"
#include "tests/testing/status_matchers.h"

namespace meshadapt::core {
namespace {

using ::meshadapt::testing::HexGrid;
using ::meshadapt::testing::QuadGrid;
using ::meshadapt::testing::StatusIs;
using ::testing::Each;
using ::testing::ElementsAre;

constexpr Id N = kNone;

TEST(AdjacencyTest, EmptyMesh) {
  Mesh mesh;
  ASSERT_OK_AND_ASSIGN(std::vector<Id> facet2opp, BuildFacetAdjacency(mesh));
  EXPECT_TRUE(facet2opp.empty());
  EXPECT_EQ(BuildEdgeTable(mesh).nedges(), 0);
  EXPECT_EQ(BuildVertexToCells(mesh).nrows(), 0);
}

TEST(AdjacencyTest, OneQuad) {
  const Mesh mesh = QuadGrid(1, 1);
  ASSERT_OK_AND_ASSIGN(std::vector<Id> facet2opp, BuildFacetAdjacency(mesh));
  EXPECT_THAT(facet2opp, ElementsAre(N, N, N, N));
  const EdgeTable edges = BuildEdgeTable(mesh);
  EXPECT_THAT(edges.edge2verts, ElementsAre(0, 1, 0, 2, 1, 3, 2, 3));
  EXPECT_THAT(edges.cell_edge2edge, ElementsAre(0, 2, 3, 1));
}

TEST(AdjacencyTest, TwoByOneQuads) {
  // 3---4---5
  // | 0 | 1 |
  // 0---1---2      c0 = 0 1 4 3, c1 = 1 2 5 4; c0's edge 1 (1-4) meets c1's edge 3 (4-1).
  const Mesh mesh = QuadGrid(2, 1);
  ASSERT_OK_AND_ASSIGN(std::vector<Id> facet2opp, BuildFacetAdjacency(mesh));
  EXPECT_THAT(facet2opp, ElementsAre(N, 7, N, N, N, N, N, 1));
  const EdgeTable edges = BuildEdgeTable(mesh);
  EXPECT_THAT(edges.edge2verts, ElementsAre(0, 1, 0, 3, 1, 2, 1, 4, 2, 5, 3, 4, 4, 5));
  EXPECT_THAT(edges.cell_edge2edge, ElementsAre(0, 3, 5, 1, 2, 4, 6, 3));
  const Csr vert2cells = BuildVertexToCells(mesh);
  EXPECT_THAT(vert2cells.offsets, ElementsAre(0, 1, 3, 4, 5, 7, 8));
  EXPECT_THAT(vert2cells.values, ElementsAre(0, 0, 1, 1, 0, 0, 1, 1));
}

TEST(AdjacencyTest, OneHex) {
  const Mesh mesh = HexGrid(1, 1, 1);
  ASSERT_OK_AND_ASSIGN(std::vector<Id> facet2opp, BuildFacetAdjacency(mesh));
  EXPECT_THAT(facet2opp, Each(N));
  EXPECT_EQ(facet2opp.size(), 6u);
  const EdgeTable edges = BuildEdgeTable(mesh);
  // Vertices 0 1 3 2 / 4 5 7 6 in grid order: the 12 cube edges sorted by (lo, hi).
  EXPECT_THAT(edges.edge2verts, ElementsAre(0, 1, 0, 2, 0, 4, 1, 3, 1, 5, 2, 3, 2, 6, 3, 7, 4, 5, 4, 6, 5, 7, 6, 7));
  // Local edges 0-1 1-2 2-3 3-0 4-5 5-6 6-7 7-4 0-4 1-5 2-6 3-7 with cell = 0 1 3 2 4 5 7 6.
  EXPECT_THAT(edges.cell_edge2edge, ElementsAre(0, 3, 5, 1, 8, 10, 11, 9, 2, 4, 7, 6));
  const Csr vert2cells = BuildVertexToCells(mesh);
  EXPECT_THAT(vert2cells.offsets, ElementsAre(0, 1, 2, 3, 4, 5, 6, 7, 8));
  EXPECT_THAT(vert2cells.values, Each(0));
}

TEST(AdjacencyTest, TwoByOneByOneHexes) {
  // Grid vertex (i, j, k) = i + 3 (j + 2 k). c0 = 0 1 4 3 6 7 10 9, c1 = 1 2 5 4 7 8 11 10.
  // c0's right face (facet 3: 1 4 10 7) meets c1's left face (facet 6 + 5: 4 1 7 10).
  const Mesh mesh = HexGrid(2, 1, 1);
  ASSERT_THAT(mesh.cell2verts, ElementsAre(0, 1, 4, 3, 6, 7, 10, 9, 1, 2, 5, 4, 7, 8, 11, 10));
  ASSERT_OK_AND_ASSIGN(std::vector<Id> facet2opp, BuildFacetAdjacency(mesh));
  EXPECT_THAT(facet2opp, ElementsAre(N, N, N, 11, N, N, N, N, N, N, N, 3));
  const EdgeTable edges = BuildEdgeTable(mesh);
  EXPECT_EQ(edges.nedges(), 20);
  // The four edges of the shared face are shared: c0 local 1 (1-4), 5 (7-10), 9 (1-7), 10 (4-10) equal
  // c1 local 3 (4-1), 7 (10-7), 8 (1-7), 11 (4-10).
  const auto& ce = edges.cell_edge2edge;
  EXPECT_EQ(ce[1], ce[12 + 3]);
  EXPECT_EQ(ce[5], ce[12 + 7]);
  EXPECT_EQ(ce[9], ce[12 + 8]);
  EXPECT_EQ(ce[10], ce[12 + 11]);
  const Csr vert2cells = BuildVertexToCells(mesh);
  EXPECT_THAT(vert2cells.offsets, ElementsAre(0, 1, 3, 4, 5, 7, 8, 9, 11, 12, 13, 15, 16));
}

TEST(AdjacencyTest, NonManifoldEdgeNamesTheCells) {
  Mesh mesh;
  mesh.cell_type = CellType::kQuad4;
  mesh.coords.assign(3 * 8, 0.0);
  mesh.cell2verts = {0, 1, 2, 3, 1, 0, 4, 5, 1, 0, 6, 7};
  mesh.cell_blocks = {0, 0, 0};
  EXPECT_THAT(BuildFacetAdjacency(mesh),
              StatusIs(absl::StatusCode::kInvalidArgument, "facet (nodes 0 1) is shared by 3 cells (0, 1, 2)"));
}

TEST(AdjacencyTest, NonManifoldFaceInHexes) {
  Mesh mesh = testing::ThreeHexesOnOneFace();
  EXPECT_THAT(BuildFacetAdjacency(mesh), StatusIs(absl::StatusCode::kInvalidArgument, "shared by 3 cells"));
}

TEST(AdjacencyTest, InconsistentOrientationNamesBothCells) {
  Mesh mesh = QuadGrid(2, 1);
  mesh.cell2verts = {0, 1, 4, 3, 1, 4, 5, 2};  // c1 clockwise
  EXPECT_THAT(BuildFacetAdjacency(mesh),
              StatusIs(absl::StatusCode::kInvalidArgument, "inconsistent orientation: cells 0 and 1"));
}

TEST(AdjacencyTest, FacetVertsFollowTheReferenceCell) {
  const Mesh mesh = HexGrid(2, 1, 1);
  Id v[4];
  FacetVerts(mesh, 3, v);
  EXPECT_THAT(v, ElementsAre(1, 4, 10, 7));
  FacetVerts(mesh, 11, v);
  EXPECT_THAT(v, ElementsAre(4, 1, 7, 10));
}

}  // namespace
}  // namespace meshadapt::core
