// SPDX-License-Identifier: Apache-2.0
// Scaled Jacobian against hand-computed values (derivations in the comments).
#include "core/quality.h"

#include <cmath>

#include "gtest/gtest.h"
#include "tests/testing/mesh_builders.h"

namespace meshadapt::core {
namespace {

Mesh OneQuad(std::initializer_list<double> xy) {
  Mesh m;
  m.cell_type = CellType::kQuad4;
  auto it = xy.begin();
  for (int v = 0; v < 4; ++v, it += 2) m.coords.insert(m.coords.end(), {it[0], it[1], 0.0});
  m.cell2verts = {0, 1, 2, 3};
  m.cell_blocks = {1};
  return m;
}

Mesh OneHex(std::initializer_list<double> xyz) {
  Mesh m;
  m.cell_type = CellType::kHex8;
  m.coords.assign(xyz.begin(), xyz.end());
  m.cell2verts = {0, 1, 2, 3, 4, 5, 6, 7};
  m.cell_blocks = {1};
  return m;
}

TEST(QualityTest, SquareAndCubeAreOne) {
  EXPECT_DOUBLE_EQ(ScaledJacobian(OneQuad({0, 0, 1, 0, 1, 1, 0, 1}), 0), 1.0);
  EXPECT_DOUBLE_EQ(ScaledJacobian(testing::HexGrid(1, 1, 1, 2.5), 0), 1.0);
}

TEST(QualityTest, SkewedQuad) {
  // Parallelogram sheared by 1: every corner has edges (1,0) and (1,1): cross 1 / (1 * sqrt 2).
  EXPECT_NEAR(ScaledJacobian(OneQuad({0, 0, 1, 0, 2, 1, 1, 1}), 0), 1 / std::sqrt(2.0), 1e-15);
}

TEST(QualityTest, TaperedQuad) {
  // Trapezoid (0,0) (2,0) (1.5,1) (0.5,1): corner 0 has (2,0) x (0.5,1) = 2 over 2 * sqrt(1.25);
  // corner 2 has (-1,0) x (0.5,-1) = 1 over 1 * sqrt(1.25): all corners 2 / sqrt 5.
  Mesh m = OneQuad({0, 0, 2, 0, 1.5, 1, 0.5, 1});
  double corners[4];
  CornerScaledJacobians(m, 0, corners);
  for (double c : corners) EXPECT_NEAR(c, 2 / std::sqrt(5.0), 1e-15);
  EXPECT_NEAR(ScaledJacobian(m, 0), 2 / std::sqrt(5.0), 1e-15);
}

TEST(QualityTest, KiteQuadTakesTheWorstCorner) {
  // (0,0) (1,0) (2,2) (0,1): corner 2 has (-2,-1) x (-1,-2) = 3 over 5: 0.6; the others are larger.
  Mesh m = OneQuad({0, 0, 1, 0, 2, 2, 0, 1});
  double corners[4];
  CornerScaledJacobians(m, 0, corners);
  EXPECT_NEAR(corners[2], 0.6, 1e-15);
  EXPECT_NEAR(corners[0], 1.0, 1e-15);
  EXPECT_NEAR(ScaledJacobian(m, 0), 0.6, 1e-15);
}

TEST(QualityTest, ClockwiseQuadIsMinusOne) {
  EXPECT_DOUBLE_EQ(ScaledJacobian(OneQuad({0, 0, 0, 1, 1, 1, 1, 0}), 0), -1.0);
}

TEST(QualityTest, SkewedHex) {
  // Top face shifted by (1,0,0): the vertical edges are (1,0,1); corner 0 has det 1 over 1*1*sqrt 2,
  // and the centre axes (4,0,0) (0,4,0) (4,0,4) give 64 / (4*4*4 sqrt 2): 1/sqrt 2 everywhere.
  Mesh m = OneHex({0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0, 1, 0, 1, 2, 0, 1, 2, 1, 1, 1, 1, 1});
  EXPECT_NEAR(ScaledJacobian(m, 0), 1 / std::sqrt(2.0), 1e-15);
}

TEST(QualityTest, TaperedHex) {
  // Unit square at z=0 under [0.25,0.75]^2 at z=1. Corner 0: (1,0,0) (0,1,0) (0.25,0.25,1): det 1 over
  // sqrt(1.125). Corner 4: (0,0.5,0) (0.5,0,0) (-0.25,-0.25,-1): det 0.25 over 0.25 sqrt(1.125). The
  // centre axes (3,0,0) (0,3,0) (0,0,4) are orthogonal (1). So 1/sqrt(1.125) = 2 sqrt 2 / 3.
  Mesh m = OneHex({0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0, 0.25, 0.25, 1, 0.75, 0.25, 1, 0.75, 0.75, 1, 0.25, 0.75, 1});
  double corners[8];
  CornerScaledJacobians(m, 0, corners);
  for (double c : corners) EXPECT_NEAR(c, 2 * std::sqrt(2.0) / 3, 1e-15);
  EXPECT_NEAR(ScaledJacobian(m, 0), 2 * std::sqrt(2.0) / 3, 1e-15);
}

TEST(QualityTest, DegenerateCellsScoreZero) {
  // Node 3 on the segment 1-2 makes a flat corner; a repeated position makes a zero-length edge.
  EXPECT_EQ(ScaledJacobian(OneQuad({0, 0, 1, 0, 0.5, 0.5, 0, 1}), 0), 0.0);
  EXPECT_EQ(ScaledJacobian(OneQuad({0, 0, 0, 0, 1, 1, 0, 1}), 0), 0.0);
  Mesh hex = testing::HexGrid(1, 1, 1);
  for (int k = 0; k < 3; ++k) hex.coords[3 * 7 + k] = hex.coords[3 * 6 + k];
  EXPECT_EQ(ScaledJacobian(hex, 0), 0.0);
}

TEST(QualityTest, InvertedHexIsNegative) {
  Mesh hex = testing::HexGrid(1, 1, 1);
  hex.coords[3 * 7 + 2] = -1;  // the top corner (1,1,1) pushed below the bottom face
  EXPECT_LT(ScaledJacobian(hex, 0), 0.0);
}

TEST(QualityTest, SummaryAndHistogram) {
  const std::vector<double> q = {1.0, 0.5, -1.0, 0.95, 0.0};
  const QualitySummary s = Summarize(q);
  EXPECT_EQ(s.min, -1.0);
  EXPECT_EQ(s.max, 1.0);
  EXPECT_EQ(s.min_cell, 2);
  EXPECT_NEAR(s.mean, 0.29, 1e-15);
  EXPECT_EQ(s.histogram[0], 1);   // -1
  EXPECT_EQ(s.histogram[10], 1);  // [0, 0.1)
  EXPECT_EQ(s.histogram[15], 1);  // [0.5, 0.6)
  EXPECT_EQ(s.histogram[19], 2);  // 0.95 and 1
  int64_t total = 0;
  for (int64_t n : s.histogram) total += n;
  EXPECT_EQ(total, 5);
  EXPECT_EQ(Summarize({}).min_cell, kNone);
}

}  // namespace
}  // namespace meshadapt::core
