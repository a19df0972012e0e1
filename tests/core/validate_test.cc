// SPDX-License-Identifier: Apache-2.0
// Every INVALID_ARGUMENT path of Validate, and the warnings (unused nodes, reorientation).
#include "core/validate.h"

#include <cmath>
#include <limits>

#include "core/orient.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "tests/testing/mesh_builders.h"
#include "tests/testing/status_matchers.h"

namespace meshadapt::core {
namespace {

using ::meshadapt::testing::HexGrid;
using ::meshadapt::testing::QuadGrid;
using ::meshadapt::testing::StatusIs;
using ::testing::HasSubstr;

constexpr auto kInvalid = absl::StatusCode::kInvalidArgument;

TEST(ValidateTest, GridsAreValid) {
  for (Mesh mesh : {QuadGrid(3, 2), HexGrid(2, 3, 4)}) {
    ValidationReport report;
    EXPECT_OK(Validate(&mesh, &report));
    EXPECT_TRUE(report.warnings.empty());
    EXPECT_FALSE(report.reoriented);
    EXPECT_OK(CheckValid(mesh));
  }
}

TEST(ValidateTest, EmptyMesh) {
  Mesh mesh;
  EXPECT_THAT(Validate(&mesh), StatusIs(kInvalid, "mesh is empty"));
  mesh.cell_type = CellType::kHex8;
  EXPECT_THAT(Validate(&mesh), StatusIs(kInvalid, "mesh is empty"));
}

TEST(ValidateTest, WrongArrayLengths) {
  Mesh mesh = QuadGrid(1, 1);
  mesh.coords.pop_back();
  EXPECT_THAT(Validate(&mesh), StatusIs(kInvalid, "coords has 11 values; expected 3 per node"));
  mesh = HexGrid(1, 1, 1);
  mesh.cell2verts.pop_back();
  EXPECT_THAT(Validate(&mesh), StatusIs(kInvalid, "cell2verts has 7 ids; expected 8 per HEX8 cell"));
  mesh = QuadGrid(2, 1);
  mesh.cell_blocks.pop_back();
  EXPECT_THAT(Validate(&mesh), StatusIs(kInvalid, "cell_blocks has 1 entries; expected one per cell (2)"));
  mesh.coords.clear();
  mesh.cell_blocks = {1, 1};
  EXPECT_THAT(Validate(&mesh), StatusIs(kInvalid, "mesh has cells but no nodes"));
}

TEST(ValidateTest, CountsBeyondInt32) {
  EXPECT_OK(CheckCounts(CellType::kHex8, 1000, 1000));
  EXPECT_THAT(CheckCounts(CellType::kQuad4, int64_t{1} << 31, 10), StatusIs(kInvalid, "2147483648 nodes"));
  // 12 edges per hex: 2^31 / 12 hexes already overflow the edge ids.
  EXPECT_THAT(CheckCounts(CellType::kHex8, 10, (int64_t{1} << 31) / 12 + 1), StatusIs(kInvalid, "HEX8 cells"));
  EXPECT_THAT(CheckCounts(CellType::kHex8, -1, 0), StatusIs(kInvalid, "-1 nodes"));
}

TEST(ValidateTest, NonFiniteCoordinates) {
  Mesh mesh = HexGrid(1, 1, 1);
  mesh.coords[3 * 5 + 1] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THAT(Validate(&mesh), StatusIs(kInvalid, "node 5 has a non-finite coordinate: y = nan"));
  mesh.coords[3 * 5 + 1] = 0;
  mesh.coords[3 * 2 + 2] = -std::numeric_limits<double>::infinity();
  EXPECT_THAT(Validate(&mesh), StatusIs(kInvalid, "node 2 has a non-finite coordinate: z = -inf"));
}

TEST(ValidateTest, QuadOffThePlane) {
  Mesh mesh = QuadGrid(2, 2);
  mesh.coords[3 * 4 + 2] = 0.5;
  EXPECT_THAT(Validate(&mesh), StatusIs(kInvalid, "node 4 has z = 0.5 but node 0 has z = 0"));
  for (Id v = 0; v < mesh.nverts(); ++v) mesh.coords[3 * v + 2] = 7.0;  // another plane is fine
  EXPECT_OK(Validate(&mesh));
}

TEST(ValidateTest, NodeIdOutOfRange) {
  Mesh mesh = QuadGrid(2, 1);
  mesh.cell2verts[6] = 6;
  EXPECT_THAT(Validate(&mesh), StatusIs(kInvalid, "cell 1 corner 2 references node 6 but the mesh has 6 nodes"));
  mesh.cell2verts[6] = -3;
  EXPECT_THAT(Validate(&mesh), StatusIs(kInvalid, "cell 1 corner 2 references node -3"));
}

TEST(ValidateTest, RepeatedNodeInCell) {
  Mesh mesh = HexGrid(2, 1, 1);
  mesh.cell2verts[8 + 6] = mesh.cell2verts[8 + 1];
  EXPECT_THAT(Validate(&mesh), StatusIs(kInvalid, "cell 1 uses node 2 twice (corners 1 and 6)"));
}

TEST(ValidateTest, NonManifold) {
  Mesh mesh = testing::ThreeHexesOnOneFace();
  EXPECT_THAT(Validate(&mesh),
              StatusIs(kInvalid, "non-manifold: facet (nodes 1 4 10 7) is shared by 3 cells (0, 1, 2)"));
}

TEST(ValidateTest, InconsistentOrientation) {
  Mesh mesh = HexGrid(3, 1, 1);
  FlipCell(&mesh, 1);
  EXPECT_THAT(Validate(&mesh), StatusIs(kInvalid, "inconsistent orientation: cells 0 and 1"));
}

TEST(ValidateTest, InvertedCell) {
  Mesh mesh = QuadGrid(3, 3);
  // Interior node 5 = (1,1) pushed past node 10 = (2,2): cells around it fold over.
  mesh.coords[3 * 5] = 2.5;
  mesh.coords[3 * 5 + 1] = 2.5;
  EXPECT_THAT(Validate(&mesh), StatusIs(kInvalid, "is inverted: scaled Jacobian"));
}

TEST(ValidateTest, DegenerateCell) {
  Mesh mesh = QuadGrid(1, 1);
  // Node 3 = (1,1) onto the segment from node 1 (1,0) to node 2 (0,1): a flat corner.
  mesh.coords[3 * 3] = 0.5;
  mesh.coords[3 * 3 + 1] = 0.5;
  EXPECT_THAT(Validate(&mesh), StatusIs(kInvalid, "cell 0 is degenerate: scaled Jacobian 0 at corner 2 (node 3)"));
}

TEST(ValidateTest, UnusedNodesAreAWarning) {
  Mesh mesh = QuadGrid(1, 1);
  mesh.coords.insert(mesh.coords.end(), {5, 5, 0, 6, 6, 0});
  ValidationReport report;
  EXPECT_OK(Validate(&mesh, &report));
  EXPECT_EQ(report.unused_verts, 2);
  ASSERT_EQ(report.warnings.size(), 1u);
  EXPECT_THAT(report.warnings[0], HasSubstr("2 node(s) are used by no cell (first: node 4)"));
}

TEST(ValidateTest, FullyReversedMeshIsReorientedWithAWarning) {
  for (Mesh mesh : {QuadGrid(3, 2), HexGrid(2, 2, 2)}) {
    FlipAllCells(&mesh);
    EXPECT_THAT(CheckValid(mesh), StatusIs(kInvalid, "is inverted"));
    const Mesh reversed = mesh;
    ValidationReport report;
    ASSERT_OK(Validate(&mesh, &report));
    EXPECT_TRUE(report.reoriented);
    ASSERT_EQ(report.warnings.size(), 1u);
    EXPECT_THAT(report.warnings[0], HasSubstr(mesh.cell_type == CellType::kHex8 ? "left-handed" : "clockwise"));
    EXPECT_NE(mesh.cell2verts, reversed.cell2verts);
    EXPECT_EQ(mesh.coords, reversed.coords);
    EXPECT_OK(CheckValid(mesh));
  }
}

TEST(ValidateTest, PartlyReversedMeshIsRejected) {
  // Two separate quads, one clockwise: nothing to match across, so the Jacobian check must catch it.
  Mesh mesh;
  mesh.cell_type = CellType::kQuad4;
  mesh.coords = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0, 5, 0, 0, 6, 0, 0, 6, 1, 0, 5, 1, 0};
  mesh.cell2verts = {0, 1, 2, 3, 4, 7, 6, 5};
  mesh.cell_blocks = {1, 1};
  EXPECT_THAT(Validate(&mesh), StatusIs(kInvalid, "cell 1 is inverted"));
}

}  // namespace
}  // namespace meshadapt::core
