// SPDX-License-Identifier: Apache-2.0
#include "core/boundary_model.h"

#include <cmath>

#include "core/adjacency.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "tests/testing/mesh_builders.h"

namespace meshadapt::core {
namespace {

using testing::HexGrid;
using testing::HexRing;
using testing::PerturbBoundaryNormal;
using testing::QuadGrid;
using testing::QuadRing;

int64_t Count(const BoundaryModel& m, Id n, BoundaryKind k) {
  int64_t c = 0;
  for (Id v = 0; v < n; ++v) c += m.InputClass(v).kind == k;
  return c;
}

TEST(BoundaryModelTest, QuadGridHasFourCornersAndFourSides) {
  const Mesh mesh = QuadGrid(4, 3);
  const BoundaryModel m = BoundaryModel::Build(mesh).value();
  EXPECT_EQ(m.nparts(), 4);
  EXPECT_EQ(Count(m, mesh.nverts(), BoundaryKind::kCorner), 4);
  EXPECT_EQ(Count(m, mesh.nverts(), BoundaryKind::kSmooth), 2 * (3 + 2));
  EXPECT_EQ(Count(m, mesh.nverts(), BoundaryKind::kInterior), 3 * 2);
  // Node 1 (bottom side) and node 2 share a part; node 5 (left side, (0, 1)) does not.
  EXPECT_EQ(m.InputClass(1), m.InputClass(2));
  EXPECT_NE(m.InputClass(1).id, m.InputClass(5).id);
}

TEST(BoundaryModelTest, QuadRingIsTwoSmoothLoops) {
  const Mesh mesh = QuadRing(3, 48, 1.0, 2.0);
  const BoundaryModel m = BoundaryModel::Build(mesh).value();
  EXPECT_EQ(m.nparts(), 2);
  EXPECT_EQ(Count(m, mesh.nverts(), BoundaryKind::kCorner), 0);
  // A point off the inner circle goes back onto its chord polygon.
  const double p[3] = {0.0, 0.9, 0.0};
  const BoundaryClass inner = m.InputClass(0);
  const std::array<double, 3> q = m.Project(inner, p);
  EXPECT_NEAR(std::hypot(q[0], q[1]), 1.0, 1e-2);
  EXPECT_NEAR(m.Distance(q.data()), 0.0, 1e-12);
  EXPECT_NEAR(m.Distance(p), 0.1, 1e-2);
  // Smaller than the feature angle per node: a ring of 6 segments (60 degrees) has corners.
  const BoundaryModel hex = BoundaryModel::Build(QuadRing(2, 6, 1.0, 2.0)).value();
  EXPECT_EQ(Count(hex, 3 * 6, BoundaryKind::kCorner), 12);
}

TEST(BoundaryModelTest, FeatureAngleIsValidated) {
  EXPECT_FALSE(BoundaryModel::Build(QuadGrid(2, 2), {.feature_angle_deg = 200}).ok());
  EXPECT_FALSE(BoundaryModel::Build(QuadGrid(2, 2), {.feature_angle_deg = 45, .hausd = -1}).ok());
}

TEST(BoundaryModelTest, NoisyGridKeepsItsFourSides) {
  const Mesh mesh = PerturbBoundaryNormal(QuadGrid(16, 16), 1e-6, 7);
  const BoundaryModel m = BoundaryModel::Build(mesh).value();
  EXPECT_EQ(m.nparts(), 4);
  EXPECT_EQ(Count(m, mesh.nverts(), BoundaryKind::kCorner), 4);
}

TEST(BoundaryModelTest, HexGridHasSixFacesTwelveEdgesEightCorners) {
  const Mesh mesh = HexGrid(3, 3, 3);
  const BoundaryModel m = BoundaryModel::Build(mesh).value();
  EXPECT_EQ(m.nparts(), 6);
  EXPECT_EQ(m.ncurves(), 12);
  EXPECT_EQ(m.ncorner_nodes(), 8);
  EXPECT_EQ(m.nfeature_nodes(), 12 * 2);
  EXPECT_EQ(Count(m, mesh.nverts(), BoundaryKind::kSmooth), 6 * 4);
}

TEST(BoundaryModelTest, HexRingHasFourSurfacesAndFourCircles) {
  const Mesh mesh = HexRing(2, 48, 2, 1.0, 2.0, 0.2);
  const BoundaryModel m = BoundaryModel::Build(mesh).value();
  EXPECT_EQ(m.nparts(), 4);   // inner and outer cylinder, bottom and top annulus
  EXPECT_EQ(m.ncurves(), 4);  // four circles, closed, no corner
  EXPECT_EQ(m.ncorner_nodes(), 0);
  EXPECT_EQ(m.nfeature_nodes(), 4 * 48);
  // A point near the outer top circle projects onto it when it is a feature node.
  const Id outer_top = 2 + 3 * 48 * 2;  // i = 2, j = 0, k = 2
  ASSERT_EQ(m.InputClass(outer_top).kind, BoundaryKind::kFeature);
  const double p[3] = {2.1, 0.05, 0.45};
  const std::array<double, 3> q = m.Project(m.InputClass(outer_top), p);
  EXPECT_NEAR(q[2], 0.4, 1e-12);
  EXPECT_NEAR(std::hypot(q[0], q[1]), 2.0, 5e-3);
}

TEST(BoundaryModelTest, ClassifiesDerivedMeshByPosition) {
  const Mesh mesh = QuadGrid(6, 6);
  const BoundaryModel m = BoundaryModel::Build(mesh).value();
  Mesh moved = mesh;
  moved.coords[3 * 1] = 1.5;  // a bottom-side node slid along its side
  const std::vector<Id> facet2opp = BuildFacetAdjacency(moved).value();
  std::vector<int32_t> facet_part;
  const std::vector<BoundaryClass> cls = m.Classify(moved, facet2opp, &facet_part);
  for (Id v = 0; v < mesh.nverts(); ++v) EXPECT_EQ(cls[v], m.InputClass(v)) << v;
  int64_t on = 0;
  for (int32_t p : facet_part) on += p >= 0;
  EXPECT_EQ(on, 24);
}

}  // namespace
}  // namespace meshadapt::core
