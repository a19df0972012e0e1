// SPDX-License-Identifier: Apache-2.0
// Sheets and columns: exact ones on grids and a ring, and closure properties on a gmsh hex mesh.
#include "core/hex_dual.h"

#include <algorithm>
#include <cmath>
#include <set>

#include "core/io/mesh_file.h"
#include "core/validate.h"
#include "gtest/gtest.h"
#include "tests/testing/mesh_builders.h"
#include "tests/testing/status_matchers.h"

namespace meshadapt::core {
namespace {

// A ring of nt x nr x 1 hexes around the z axis: columns around it close.
Mesh HexRing(int nt, int nr) {
  Mesh m;
  m.cell_type = CellType::kHex8;
  const int nlayer = nt * (nr + 1);
  for (int k = 0; k <= 1; ++k) {
    for (int j = 0; j <= nr; ++j) {
      for (int i = 0; i < nt; ++i) {
        const double r = 1.0 + static_cast<double>(j) / nr, t = 2 * M_PI * i / nt;
        m.coords.insert(m.coords.end(), {r * std::cos(t), r * std::sin(t), static_cast<double>(k)});
      }
    }
  }
  for (int j = 0; j < nr; ++j) {
    for (int i = 0; i < nt; ++i) {
      const Id a = i + nt * j, b = (i + 1) % nt + nt * j, c = b + nt, d = a + nt;
      // a b c d is clockwise seen from +z, so the z = 1 layer is the hex's bottom (right-handed cells).
      m.cell2verts.insert(m.cell2verts.end(), {a + nlayer, b + nlayer, c + nlayer, d + nlayer, a, b, c, d});
      m.cell_blocks.push_back(1);
    }
  }
  return m;
}

struct Dual {
  std::vector<Id> facet2opp;
  EdgeTable edges;
  Csr edge2cell_edges;
  explicit Dual(const Mesh& mesh)
      : facet2opp(BuildFacetAdjacency(mesh).value()),
        edges(BuildEdgeTable(mesh)),
        edge2cell_edges(BuildEdgeToCellEdges(mesh, edges)) {}
};

TEST(HexDualTest, SheetsOfAGridArePlanes) {
  const Mesh mesh = testing::HexGrid(4, 3, 2);
  const Dual d(mesh);
  // Edge 0 of cell 0 runs along x: its sheet is the layer of hexes with i = 0.
  const Sheet x = TraceSheet(mesh, d.facet2opp, d.edges, d.edge2cell_edges, 0, 0);
  EXPECT_EQ(x.cells.size(), 3u * 2u);
  EXPECT_EQ(x.dual_edges.size(), 4u * 3u);
  for (const SheetCell& sc : x.cells) {
    EXPECT_EQ(sc.cell % 4, 0);
    EXPECT_EQ(sc.edge_class, 0);
  }
  EXPECT_FALSE(x.closed);
  EXPECT_FALSE(x.self_intersecting);
  EXPECT_FALSE(x.self_touching);
  // Edge 8 (0-4) runs along z: the layer k = 0, 4 x 3 hexes.
  const Sheet z = TraceSheet(mesh, d.facet2opp, d.edges, d.edge2cell_edges, 5, 8);
  EXPECT_EQ(z.cells.size(), 12u);
  EXPECT_EQ(z.dual_edges.size(), 5u * 4u);
}

TEST(HexDualTest, ColumnsOfAGridAreLines) {
  const Mesh mesh = testing::HexGrid(4, 3, 2);
  const Dual d(mesh);
  // Entering cell (1, 0, 0) through its right face: the row j = k = 0, walked right to left.
  const Column c = TraceColumn(mesh, d.facet2opp, 1, 3);
  ASSERT_EQ(c.steps.size(), 4u);
  for (int i = 0; i < 4; ++i) EXPECT_EQ(c.steps[i].cell, 3 - i);
  EXPECT_FALSE(c.closed);
  EXPECT_FALSE(c.self_intersecting);
  EXPECT_EQ(TraceColumn(mesh, d.facet2opp, 0, 1).steps.size(), 2u);  // vertical
}

TEST(HexDualTest, RingColumnsAndSheetsClose) {
  Mesh mesh = HexRing(12, 2);
  ValidationReport report;
  ASSERT_OK(Validate(&mesh, &report));
  ASSERT_FALSE(report.reoriented);
  const Dual d(mesh);
  const Column around = TraceColumn(mesh, d.facet2opp, 5, 3);
  EXPECT_TRUE(around.closed);
  EXPECT_EQ(around.steps.size(), 12u);
  // Radial edges (class Y, edge 3 = 0-3) cross the band of one radius: 12 hexes around the axis.
  const Sheet band = TraceSheet(mesh, d.facet2opp, d.edges, d.edge2cell_edges, 0, 3);
  EXPECT_EQ(band.cells.size(), 12u);
  EXPECT_FALSE(band.self_touching);
  // Tangential edges (class X): the sheet is one radial slab, two hexes.
  const Sheet slab = TraceSheet(mesh, d.facet2opp, d.edges, d.edge2cell_edges, 0, 0);
  EXPECT_EQ(slab.cells.size(), 2u);
}

TEST(HexDualTest, SheetsAndColumnsOfAGmshMeshAreClosedUnderAdjacency) {
  const Mesh mesh =
      io::ReadMeshFile(std::string(MESHADAPT_TEST_DATA) + "/gmsh/extruded_hex_41_binary.msh").value().mesh;
  const Dual d(mesh);
  for (Id c = 0; c < mesh.ncells(); ++c) {
    for (int le : {0, 3, 8}) {
      const Sheet s = TraceSheet(mesh, d.facet2opp, d.edges, d.edge2cell_edges, c, le);
      std::set<Id> dual(s.dual_edges.begin(), s.dual_edges.end());
      std::set<Id> cells;
      for (const SheetCell& sc : s.cells) {
        cells.insert(sc.cell);
        for (int8_t e : kHexClassEdges[sc.edge_class]) {
          ASSERT_TRUE(dual.count(d.edges.cell_edge2edge[12 * sc.cell + e]));
        }
      }
      for (Id e : s.dual_edges) {
        for (Id ce : d.edge2cell_edges.row(e)) ASSERT_TRUE(cells.count(ce / 12));
      }
    }
    for (int f : {0, 2, 3}) {
      const Column col = TraceColumn(mesh, d.facet2opp, c, f);
      for (size_t i = 0; i + 1 < col.steps.size(); ++i) {
        const ColumnStep& s = col.steps[i];
        ASSERT_EQ(d.facet2opp[6 * s.cell + kHexOppositeFace[s.entry]],
                  6 * col.steps[i + 1].cell + col.steps[i + 1].entry);
      }
      if (!col.closed) {
        EXPECT_EQ(d.facet2opp[6 * col.steps.front().cell + col.steps.front().entry], kNone);
        EXPECT_EQ(d.facet2opp[6 * col.steps.back().cell + kHexOppositeFace[col.steps.back().entry]], kNone);
      }
    }
  }
}

}  // namespace
}  // namespace meshadapt::core
