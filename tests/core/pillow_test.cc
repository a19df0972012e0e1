// SPDX-License-Identifier: Apache-2.0
// Pillowing quads and hexes: counts, validity, copies on their features, the new layer as one chord.
#include "core/pillow.h"

#include "core/adjacency.h"
#include "core/quad_dual.h"
#include "core/validate.h"
#include "gtest/gtest.h"
#include "tests/testing/mesh_builders.h"
#include "tests/testing/status_matchers.h"

namespace meshadapt::core {
namespace {

std::vector<uint8_t> Cells(const Mesh& mesh, bool (*in)(double x, double y, double z)) {
  std::vector<uint8_t> set(mesh.ncells(), 0);
  const int k = mesh.verts_per_cell();
  for (Id c = 0; c < mesh.ncells(); ++c) {
    double p[3] = {0, 0, 0};
    for (int i = 0; i < k; ++i) {
      for (int d = 0; d < 3; ++d) p[d] += mesh.coords[3 * static_cast<int64_t>(mesh.cell(c)[i]) + d] / k;
    }
    set[c] = in(p[0], p[1], p[2]);
  }
  return set;
}

Pillowed Pillow(const Mesh& mesh, const std::vector<uint8_t>& set) {
  return PillowCells(mesh, BuildFacetAdjacency(mesh).value(), set);
}

TEST(PillowTest, QuadBlockGetsOneClosedRing) {
  const Mesh mesh = testing::QuadGrid(6, 6);
  const Pillowed p =
      Pillow(mesh, Cells(mesh, [](double x, double y, double) { return x > 2 && x < 4 && y > 2 && y < 4; }));
  EXPECT_EQ(p.pillow2facet.size(), 8u);
  EXPECT_EQ(p.copy2vert.size(), 8u);
  EXPECT_EQ(p.mesh.ncells(), mesh.ncells() + 8);
  Mesh out = p.mesh;
  ASSERT_OK(CheckValid(out));
  EXPECT_NEAR(testing::Measure(out), 36.0, 1e-12);
  const Chord ring = TraceChord(out, BuildFacetAdjacency(out).value(), mesh.ncells(), 1);
  EXPECT_TRUE(ring.closed);
  EXPECT_EQ(ring.steps.size(), 8u);
}

TEST(PillowTest, HexBlockGetsOneClosedSheet) {
  const Mesh mesh = testing::HexGrid(5, 5, 5);
  const Pillowed p = Pillow(mesh, Cells(mesh, [](double x, double y, double z) {
                              return x > 1 && x < 4 && y > 1 && y < 4 && z > 1 && z < 4;
                            }));
  EXPECT_EQ(p.pillow2facet.size(), 54u);
  EXPECT_EQ(p.copy2vert.size(), 56u);  // 4^3 - 2^3 nodes on the block's surface
  ASSERT_OK(CheckValid(p.mesh));
  EXPECT_NEAR(testing::Measure(p.mesh), 125.0, 1e-9);
}

TEST(PillowTest, ThroughTheBoundaryCopiesStayOnIt) {
  const Mesh quads = testing::QuadGrid(6, 6);
  const Pillowed q = Pillow(quads, Cells(quads, [](double x, double, double) { return x > 3; }));
  EXPECT_EQ(q.pillow2facet.size(), 6u);
  EXPECT_EQ(q.copy2vert.size(), 7u);
  ASSERT_OK(CheckValid(q.mesh));
  for (size_t i = 0; i < q.copy2vert.size(); ++i) {
    const double* orig = &quads.coords[3 * q.copy2vert[i]];
    const double* copy = &q.mesh.coords[3 * (quads.nverts() + i)];
    if (orig[1] == 0 || orig[1] == 6) {
      EXPECT_EQ(copy[1], orig[1]) << "copy left the boundary";
    }
    EXPECT_GT(copy[0], orig[0]);
  }
  const Mesh hexes = testing::HexGrid(4, 4, 4);
  const Pillowed h = Pillow(hexes, Cells(hexes, [](double, double, double z) { return z > 2; }));
  EXPECT_EQ(h.pillow2facet.size(), 16u);
  EXPECT_EQ(h.copy2vert.size(), 25u);
  ASSERT_OK(CheckValid(h.mesh));
  EXPECT_NEAR(testing::Measure(h.mesh), 64.0, 1e-9);
  for (size_t i = 0; i < h.copy2vert.size(); ++i) {
    const double* orig = &hexes.coords[3 * h.copy2vert[i]];
    const double* copy = &h.mesh.coords[3 * (hexes.nverts() + i)];
    for (int d = 0; d < 2; ++d) {
      if (orig[d] == 0 || orig[d] == 4) {
        EXPECT_EQ(copy[d], orig[d]) << "copy left the boundary plane";
      }
    }
  }
}

TEST(PillowTest, CopiesOfInterfaceNodesStayOnTheInterface) {
  Mesh mesh = testing::QuadGrid(6, 6);
  testing::SplitBlocks(&mesh, 3.0, 1, 2);
  const Pillowed p =
      Pillow(mesh, Cells(mesh, [](double x, double y, double) { return x > 1 && x < 5 && y > 1 && y < 5; }));
  ASSERT_OK(CheckValid(p.mesh));
  int on_interface = 0;
  for (size_t i = 0; i < p.copy2vert.size(); ++i) {
    if (mesh.coords[3 * p.copy2vert[i]] != 3.0) continue;
    EXPECT_EQ(p.mesh.coords[3 * (mesh.nverts() + i)], 3.0);
    ++on_interface;
  }
  EXPECT_EQ(on_interface, 2);
}

TEST(PillowTest, NothingToPillow) {
  const Mesh mesh = testing::QuadGrid(3, 3);
  const Pillowed all = Pillow(mesh, std::vector<uint8_t>(mesh.ncells(), 1));
  EXPECT_TRUE(all.pillow2facet.empty());
  EXPECT_EQ(all.mesh, mesh);
}

}  // namespace
}  // namespace meshadapt::core
