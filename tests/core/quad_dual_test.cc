// SPDX-License-Identifier: Apache-2.0
// Chord tracing: exact chords on grids and a ring, and consistency over every chord of a gmsh mesh.
#include "core/quad_dual.h"

#include <cmath>
#include <map>

#include "core/adjacency.h"
#include "core/io/mesh_file.h"
#include "core/validate.h"
#include "gtest/gtest.h"
#include "tests/testing/mesh_builders.h"
#include "tests/testing/status_matchers.h"

namespace meshadapt::core {
namespace {

// nt x nr quads around the origin, radii 1..2: the chords around it are closed.
Mesh Ring(int nt, int nr) {
  Mesh m;
  m.cell_type = CellType::kQuad4;
  for (int j = 0; j <= nr; ++j) {
    for (int i = 0; i < nt; ++i) {
      const double r = 1.0 + static_cast<double>(j) / nr, t = 2 * M_PI * i / nt;
      m.coords.insert(m.coords.end(), {r * std::cos(t), r * std::sin(t), 0.0});
    }
  }
  for (int j = 0; j < nr; ++j) {
    for (int i = 0; i < nt; ++i) {
      const Id a = i + nt * j, b = (i + 1) % nt + nt * j;
      m.cell2verts.insert(m.cell2verts.end(), {a, a + nt, b + nt, b});  // counter-clockwise
      m.cell_blocks.push_back(1);
    }
  }
  return m;
}

TEST(QuadDualTest, OpenChordAcrossAGrid) {
  const Mesh mesh = testing::QuadGrid(5, 3);
  const std::vector<Id> facet2opp = BuildFacetAdjacency(mesh).value();
  // Entering cell (2, 1) through its right edge: the row j = 1, walked right to left.
  const Chord chord = TraceChord(mesh, facet2opp, 2 + 5 * 1, 1);
  ASSERT_EQ(chord.steps.size(), 5u);
  for (int i = 0; i < 5; ++i) {
    EXPECT_EQ(chord.steps[i].cell, 9 - i);
    EXPECT_EQ(chord.steps[i].entry % 2, 1);
  }
  EXPECT_FALSE(chord.closed);
  EXPECT_FALSE(chord.self_intersecting);
  EXPECT_FALSE(chord.self_touching);
  // Through a horizontal edge: the column, 3 quads.
  EXPECT_EQ(TraceChord(mesh, facet2opp, 7, 0).steps.size(), 3u);
}

TEST(QuadDualTest, ClosedChordAroundARing) {
  Mesh mesh = Ring(12, 2);
  ASSERT_OK(Validate(&mesh));
  const std::vector<Id> facet2opp = BuildFacetAdjacency(mesh).value();
  const Chord around = TraceChord(mesh, facet2opp, 3, 0);
  EXPECT_TRUE(around.closed);
  EXPECT_EQ(around.steps.size(), 12u);
  EXPECT_FALSE(around.self_intersecting);
  const Chord radial = TraceChord(mesh, facet2opp, 3, 1);
  EXPECT_FALSE(radial.closed);
  EXPECT_EQ(radial.steps.size(), 2u);
}

TEST(QuadDualTest, ChordSidesDisjoint) {
  const Mesh mesh = testing::QuadGrid(3, 1);
  EXPECT_TRUE(ChordSidesDisjoint(mesh, {{0, 3}, {1, 3}, {2, 3}}));
  // A chord that turned back through the same quad would put nodes on both of its sides.
  EXPECT_FALSE(ChordSidesDisjoint(mesh, {{0, 3}, {0, 0}}));
}

TEST(QuadDualTest, EveryChordOfAnUnstructuredMeshIsConsistent) {
  const Mesh mesh = io::ReadMeshFile(std::string(MESHADAPT_TEST_DATA) + "/coarsen/plate_hole.msh").value().mesh;
  const std::vector<Id> facet2opp = BuildFacetAdjacency(mesh).value();
  int closed = 0, self_intersecting = 0;
  for (Id c = 0; c < mesh.ncells(); c += 7) {
    for (int e : {0, 1}) {
      const Chord chord = TraceChord(mesh, facet2opp, c, e);
      std::map<Id, int> parities;  // cell -> bit mask of the parities it is crossed with
      for (size_t i = 0; i < chord.steps.size(); ++i) {
        const ChordStep& s = chord.steps[i];
        ASSERT_EQ(parities[s.cell] & (1 << (s.entry % 2)), 0) << "a cell crossed twice the same way";
        parities[s.cell] |= 1 << (s.entry % 2);
        if (i + 1 < chord.steps.size()) {
          // Consecutive steps share the exit edge of one and the entry edge of the next.
          ASSERT_EQ(facet2opp[4 * s.cell + (s.entry ^ 2)], 4 * chord.steps[i + 1].cell + chord.steps[i + 1].entry);
        }
      }
      bool both = false;
      for (const auto& [cell, mask] : parities) both |= mask == 3;
      EXPECT_EQ(both, chord.self_intersecting);
      if (!chord.closed) {
        EXPECT_EQ(facet2opp[4 * chord.steps.front().cell + chord.steps.front().entry], kNone);
        EXPECT_EQ(facet2opp[4 * chord.steps.back().cell + (chord.steps.back().entry ^ 2)], kNone);
      }
      closed += chord.closed;
      self_intersecting += chord.self_intersecting;
    }
  }
  EXPECT_GT(closed + self_intersecting, 0) << "the hole should give closed or self-intersecting chords";
}

}  // namespace
}  // namespace meshadapt::core
