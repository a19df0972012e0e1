// SPDX-License-Identifier: Apache-2.0
// Size fields: Gmsh's Box / Ball / Threshold values, node and cell values, cell sizes, the marked sets of a
// level, and coarsening a quad and a hex grid to a Box and a Threshold field end to end.
#include "core/size_field.h"

#include <array>
#include <cmath>
#include <iostream>
#include <memory>
#include <random>
#include <utility>

#include "core/adjacency.h"
#include "core/size_coarsen.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "tests/testing/coarsen_checks.h"
#include "tests/testing/mesh_builders.h"
#include "tests/testing/status_matchers.h"

namespace meshadapt::core {
namespace {

using ::meshadapt::testing::MeetsCoarsenGuarantees;
using ::meshadapt::testing::StatusIs;

SizeField BoxField(std::array<double, 3> lo, std::array<double, 3> hi, double v_in, double v_out, double thickness) {
  SizeField f;
  f.kind = SizeField::Kind::kBox;
  f.lo = lo;
  f.hi = hi;
  f.v_in = v_in;
  f.v_out = v_out;
  f.thickness = thickness;
  return f;
}

SizeField BallField(std::array<double, 3> centre, double radius, double v_in, double v_out, double thickness) {
  SizeField f;
  f.kind = SizeField::Kind::kBall;
  f.centre = centre;
  f.radius = radius;
  f.v_in = v_in;
  f.v_out = v_out;
  f.thickness = thickness;
  return f;
}

SizeField PointThreshold(std::vector<double> points, double dist_min, double dist_max, double size_min,
                         double size_max) {
  SizeField f;
  f.kind = SizeField::Kind::kThreshold;
  f.threshold.source = ThresholdField::Source::kPoints;
  f.threshold.points = std::move(points);
  f.threshold.dist_min = dist_min;
  f.threshold.dist_max = dist_max;
  f.threshold.size_min = size_min;
  f.threshold.size_max = size_max;
  return f;
}

std::vector<Id> Identity(Id n) {
  std::vector<Id> v(n);
  for (Id i = 0; i < n; ++i) v[i] = i;
  return v;
}

TEST(SizeFieldTest, BoxValuesAsGmsh) {
  const SizeField f = BoxField({0, 0, 0}, {1, 1, 1}, 0.5, 2.0, 1.0);
  EXPECT_DOUBLE_EQ(EvaluateSizeField(f, {0.5, 0.5, 0.5}, 3), 0.5);
  EXPECT_DOUBLE_EQ(EvaluateSizeField(f, {1.0, 1.0, 1.0}, 3), 0.5);    // bounds inclusive
  EXPECT_DOUBLE_EQ(EvaluateSizeField(f, {1.5, 0.5, 0.5}, 3), 1.25);   // d = 0.5: 0.5 + 0.5 * 1.5
  EXPECT_DOUBLE_EQ(EvaluateSizeField(f, {1.3, 1.4, 0.5}, 3), 1.25);   // d = hypot(0.3, 0.4) = 0.5
  EXPECT_DOUBLE_EQ(EvaluateSizeField(f, {2.0, 0.5, 0.5}, 3), 2.0);    // d = thickness
  EXPECT_DOUBLE_EQ(EvaluateSizeField(f, {3.0, 0.5, 0.5}, 3), 2.0);
  EXPECT_DOUBLE_EQ(EvaluateSizeField(f, {0.5, 0.5, 10.0}, 2), 0.5);   // QUAD4: z ignored
  EXPECT_DOUBLE_EQ(EvaluateSizeField(f, {0.5, 0.5, 10.0}, 3), 2.0);
  const SizeField step = BoxField({0, 0, 0}, {1, 1, 1}, 0.5, 2.0, 0.0);
  EXPECT_DOUBLE_EQ(EvaluateSizeField(step, {1.01, 0.5, 0.5}, 3), 2.0);
}

TEST(SizeFieldTest, BallValuesAsGmsh) {
  const SizeField f = BallField({1, 1, 1}, 1, 1, 3, 2);
  EXPECT_DOUBLE_EQ(EvaluateSizeField(f, {1.5, 1, 1}, 3), 1);
  EXPECT_DOUBLE_EQ(EvaluateSizeField(f, {2, 1, 1}, 3), 1);  // on the sphere: d = 0 into the layer
  EXPECT_DOUBLE_EQ(EvaluateSizeField(f, {3, 1, 1}, 3), 2);  // d = 1: 1 + (1 / 2) * 2
  EXPECT_DOUBLE_EQ(EvaluateSizeField(f, {1, 1 + 4, 1}, 3), 3);
  EXPECT_DOUBLE_EQ(EvaluateSizeField(f, {1, 1, 3}, 2), 1);  // a disc for QUAD4
}

TEST(SizeFieldTest, ThresholdValuesAsGmsh) {
  SizeField f = PointThreshold({0, 0, 0}, 1, 3, 0.5, 2.5);
  EXPECT_DOUBLE_EQ(EvaluateSizeField(f, {0.5, 0, 0}, 3), 0.5);
  EXPECT_DOUBLE_EQ(EvaluateSizeField(f, {0, 2, 0}, 3), 1.5);  // r = 0.5
  EXPECT_DOUBLE_EQ(EvaluateSizeField(f, {0, 0, 4}, 3), 2.5);
  f.threshold.sigmoid = true;
  EXPECT_NEAR(EvaluateSizeField(f, {2, 0, 0}, 3), 1.5, 1e-12);  // s(0.5) = 0.5
  const double s = std::exp(-3.0) / (1 + std::exp(-3.0));       // r = 0.25
  EXPECT_NEAR(EvaluateSizeField(f, {1.5, 0, 0}, 3), 0.5 + 2.0 * s, 1e-12);
  SizeField box = f;
  box.threshold.sigmoid = false;
  box.threshold.source = ThresholdField::Source::kBox;
  box.threshold.lo = {0, 0, 0};
  box.threshold.hi = {1, 1, 1};
  EXPECT_DOUBLE_EQ(EvaluateSizeField(box, {0.5, 0.5, 0.5}, 3), 0.5);
  EXPECT_DOUBLE_EQ(EvaluateSizeField(box, {3, 0.5, 0.5}, 3), 1.5);  // d = 2
}

TEST(SizeFieldTest, ThresholdToASideSetOfFacets) {
  // Distance to the bottom edge y = 0 of a grid: the cell centroids of row j are j + 0.5 away.
  const Mesh mesh = testing::QuadGrid(8, 8);
  SizeField f = PointThreshold({}, 0, 8, 1, 9);
  f.threshold.source = ThresholdField::Source::kFacets;
  for (Id i = 0; i < 8; ++i) f.threshold.facet_nodes.insert(f.threshold.facet_nodes.end(), {i, i + 1});
  ASSERT_OK(CheckSizeField(mesh, f));
  const std::vector<double> t = TargetSizes(f, mesh, mesh, Identity(mesh.ncells()));
  for (Id c = 0; c < mesh.ncells(); ++c) EXPECT_NEAR(t[c], 1 + (c / 8 + 0.5), 1e-12) << c;

  // Hex faces: the bottom face z = 0 of a cube grid.
  const Mesh hex = testing::HexGrid(4, 4, 4);
  SizeField g = PointThreshold({}, 0, 4, 1, 5);
  g.threshold.source = ThresholdField::Source::kFacets;
  const std::vector<Id> facet2opp = BuildFacetAdjacency(hex).value();
  for (Id fi = 0; fi < static_cast<Id>(facet2opp.size()); ++fi) {
    if (facet2opp[fi] != kNone) continue;
    Id fv[4];
    FacetVerts(hex, fi, fv);
    bool bottom = true;
    for (Id v : fv) bottom = bottom && hex.coords[3 * v + 2] == 0;
    if (bottom) g.threshold.facet_nodes.insert(g.threshold.facet_nodes.end(), fv, fv + 4);
  }
  ASSERT_EQ(g.threshold.facet_nodes.size(), 16u * 4);
  const std::vector<double> th = TargetSizes(g, hex, hex, Identity(hex.ncells()));
  for (Id c = 0; c < hex.ncells(); ++c) EXPECT_NEAR(th[c], 1 + (c / 16 + 0.5), 1e-12) << c;
}

TEST(SizeFieldTest, BucketedDistanceMatchesBruteForce) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(0, 40);
  std::vector<double> points;
  for (int i = 0; i < 300; ++i) points.insert(points.end(), {u(rng), u(rng) * 0.5, 0.0});
  for (const double dist_max : {1e6, 3.0}) {
    const SizeField f = PointThreshold(points, 0.5, dist_max, 1, 5);
    const Mesh mesh = testing::Perturb(testing::QuadGrid(48, 48), 0.3, 2);
    const std::vector<double> t = TargetSizes(f, mesh, mesh, Identity(mesh.ncells()));
    for (Id c = 0; c < mesh.ncells(); ++c) {
      std::array<double, 3> x{};
      for (int i = 0; i < 4; ++i) {
        for (int d = 0; d < 2; ++d) x[d] += mesh.coords[3 * mesh.cell(c)[i] + d] / 4;
      }
      ASSERT_NEAR(t[c], EvaluateSizeField(f, x, 2), 1e-9) << c;
    }
  }
}

TEST(SizeFieldTest, NodeAndCellValuesAndCellSizes) {
  const Mesh mesh = testing::QuadGrid(4, 4, 0.5);
  SizeField nodes;
  nodes.kind = SizeField::Kind::kNodeValues;
  for (Id v = 0; v < mesh.nverts(); ++v) nodes.values.push_back(1 + mesh.coords[3 * v]);
  ASSERT_OK(CheckSizeField(mesh, nodes));
  const std::vector<double> t = TargetSizes(nodes, mesh, mesh, Identity(mesh.ncells()));
  for (Id c = 0; c < mesh.ncells(); ++c) EXPECT_DOUBLE_EQ(t[c], 1 + 0.5 * (c % 4 + 0.5));
  SizeField cells;
  cells.kind = SizeField::Kind::kCellValues;
  for (Id c = 0; c < mesh.ncells(); ++c) cells.values.push_back(c + 1);
  // A derived mesh takes the value of the input cell its provenance names.
  const std::vector<double> tc = TargetSizes(cells, mesh, mesh, std::vector<Id>(mesh.ncells(), 5));
  for (double x : tc) EXPECT_EQ(x, 6);
  for (double s : CellSizes(mesh)) EXPECT_NEAR(s, 0.5, 1e-12);
  for (double s : CellSizes(testing::HexGrid(2, 3, 2, 2.0))) EXPECT_NEAR(s, 2.0, 1e-12);
  // A stretched hex: volume 1 * 2 * 4 = 8, size 2.
  Mesh hex = testing::HexGrid(1, 1, 1);
  for (Id v = 0; v < hex.nverts(); ++v) {
    hex.coords[3 * v + 1] *= 2;
    hex.coords[3 * v + 2] *= 4;
  }
  EXPECT_NEAR(CellSize(hex, 0), 2.0, 1e-12);
}

TEST(SizeFieldTest, RatioBins) {
  EXPECT_EQ(SizeRatioBin(0.2), 0);
  EXPECT_EQ(SizeRatioBin(0.25), 1);
  EXPECT_EQ(SizeRatioBin(0.5), 2);
  EXPECT_EQ(SizeRatioBin(1.0), 3);
  EXPECT_EQ(SizeRatioBin(2.0), 3);
  EXPECT_EQ(SizeRatioBin(2.5), 4);
  EXPECT_EQ(SizeRatioBin(4.5), 5);
}

TEST(SizeFieldTest, CheckRejectsBadFields) {
  const Mesh mesh = testing::QuadGrid(4, 4);
  SizeField nodes;
  nodes.kind = SizeField::Kind::kNodeValues;
  nodes.values.assign(3, 1.0);
  EXPECT_THAT(CheckSizeField(mesh, nodes), StatusIs(absl::StatusCode::kInvalidArgument, "25 nodes"));
  nodes.values.assign(25, 1.0);
  nodes.values[7] = 0;
  EXPECT_THAT(CheckSizeField(mesh, nodes), StatusIs(absl::StatusCode::kInvalidArgument, "values[7]"));
  EXPECT_THAT(CheckSizeField(mesh, BoxField({1, 0, 0}, {0, 1, 0}, 1, 1, 0)),
              StatusIs(absl::StatusCode::kInvalidArgument, "lo[0]"));
  EXPECT_THAT(CheckSizeField(mesh, BoxField({0, 0, 0}, {1, 1, 0}, -1, 1, 0)),
              StatusIs(absl::StatusCode::kInvalidArgument, "v_in"));
  EXPECT_THAT(CheckSizeField(mesh, BoxField({0, 0, 0}, {1, 1, 0}, 1, 1, -2)),
              StatusIs(absl::StatusCode::kInvalidArgument, "thickness"));
  EXPECT_THAT(CheckSizeField(mesh, PointThreshold({}, 0, 1, 1, 2)),
              StatusIs(absl::StatusCode::kInvalidArgument, "points"));
  EXPECT_THAT(CheckSizeField(mesh, PointThreshold({0, 0, 0}, 2, 1, 1, 2)),
              StatusIs(absl::StatusCode::kInvalidArgument, "dist_min"));
  SizeField facets = PointThreshold({}, 0, 1, 1, 2);
  facets.threshold.source = ThresholdField::Source::kFacets;
  facets.threshold.facet_nodes = {0, 99};
  EXPECT_THAT(CheckSizeField(mesh, facets), StatusIs(absl::StatusCode::kInvalidArgument, "facet_nodes[1]"));
}

// A target of 2.5 on the cells of [8, 24)^2 of a unit grid (1 elsewhere).
std::vector<double> SquareTarget(const Mesh& mesh, int n, int lo, int hi) {
  std::vector<double> t(mesh.ncells(), 1.0);
  for (Id c = 0; c < mesh.ncells(); ++c) {
    const int i = c % n, j = c / n;
    if (i >= lo && i < hi && j >= lo && j < hi) t[c] = 2.5;
  }
  return t;
}

TEST(SizeFieldTest, MarkedSetIsCleaned) {
  const Mesh mesh = testing::QuadGrid(32, 32);
  const std::vector<double> size = CellSizes(mesh);
  std::vector<double> t = SquareTarget(mesh, 32, 8, 24);
  std::vector<uint8_t> m = MarkForCoarsening(mesh, t, size, {});
  EXPECT_EQ(std::count(m.begin(), m.end(), 1), 16 * 16);
  // A one-cell hole is closed; a strip three cells wide (no pair fits) is opened away.
  t[12 + 32 * 12] = 1.0;
  for (int j = 0; j < 32; ++j) {
    for (int i = 27; i < 30; ++i) t[i + 32 * j] = 2.5;
  }
  m = MarkForCoarsening(mesh, t, size, {});
  EXPECT_EQ(std::count(m.begin(), m.end(), 1), 16 * 16);
  EXPECT_EQ(m[12 + 32 * 12], 1);
  // Restricted to the allowed cells.
  std::vector<uint8_t> allowed(mesh.ncells(), 0);
  for (Id c = 0; c < mesh.ncells(); ++c) allowed[c] = c % 32 < 16;
  m = MarkForCoarsening(mesh, t, size, allowed);
  EXPECT_EQ(std::count(m.begin(), m.end(), 1), 8 * 16);
  // Erosion by one node-sharing layer.
  std::vector<uint8_t> square = MarkForCoarsening(mesh, SquareTarget(mesh, 32, 8, 24), size, {});
  ErodeCells(mesh, 1, &square);
  EXPECT_EQ(std::count(square.begin(), square.end(), 1), 14 * 14);
}

struct SizeRun {
  CoarsenResult result;
  std::vector<uint8_t> first_region;  // input cells of the first level's region
};

SizeRun RunToSize(const Mesh& mesh, const SizeField& field, int levels = 4) {
  SizeRun run;
  run.first_region = MarkForCoarsening(mesh, TargetSizes(field, mesh, mesh, Identity(mesh.ncells())),
                                       CellSizes(mesh), {}, DefaultMarkOptions(mesh.cell_type));
  CoarsenOptions options;
  options.levels = levels;
  options.size_field = std::make_shared<SizeField>(field);
  absl::StatusOr<CoarsenResult> r = Coarsen(mesh, options);
  EXPECT_OK(r);
  if (r.ok()) run.result = *std::move(r);
  return run;
}

void ExpectFits(const Mesh& mesh, const SizeRun& run, int min_levels) {
  const CoarsenDiagnostics& d = run.result.diagnostics;
  ASSERT_TRUE(d.size_fit.has_value());
  const SizeFit& fit = *d.size_fit;
  EXPECT_TRUE(MeetsCoarsenGuarantees(mesh, run.result.mesh, run.first_region));
  EXPECT_LT(d.output_cells, d.input_cells);
  EXPECT_GE(d.levels_run, min_levels);
  EXPECT_EQ(d.region_cells_before, std::count(run.first_region.begin(), run.first_region.end(), 1));
  EXPECT_GT(fit.coarsened_cells, 0);
  EXPECT_EQ(fit.cells, d.output_cells);
  EXPECT_GE(fit.coarsened_within_factor_2, 0.8)
      << "histogram of the coarsened cells: " << ::testing::PrintToString(fit.coarsened_histogram);
  EXPECT_EQ(run.result.new_cells2old_cells.size(), static_cast<size_t>(run.result.mesh.ncells()));
  EXPECT_EQ(run.result.old_verts2new_verts.size(), static_cast<size_t>(mesh.nverts()));
  std::cout << "cells " << d.input_cells << " -> " << d.output_cells << ", levels " << d.levels_run
            << ", level regions " << ::testing::PrintToString(fit.level_region_cells) << ", coarsened cells "
            << fit.coarsened_cells << " within 2x " << fit.coarsened_within_factor_2 << " histogram "
            << ::testing::PrintToString(fit.coarsened_histogram) << ", all cells within 2x " << fit.within_factor_2
            << ", min SJ " << d.min_scaled_jacobian_after << ", " << d.total_ms << " ms\n";
  for (const std::string& note : d.notes) std::cout << "note: " << note << "\n";
}

TEST(SizeCoarsenTest, QuadGridBoxField) {
  const Mesh mesh = testing::QuadGrid(64, 64);
  const SizeRun run = RunToSize(mesh, BoxField({24, 24, 0}, {40, 40, 0}, 4, 1, 12));
  ExpectFits(mesh, run, 2);
}

TEST(SizeCoarsenTest, QuadGridThresholdToASideSet) {
  // Fine (1) along the bottom edge, coarse (4) from 28 cells up: the region touches three sides.
  const Mesh mesh = testing::QuadGrid(48, 48);
  SizeField f = PointThreshold({}, 4, 28, 1, 4);
  f.threshold.source = ThresholdField::Source::kFacets;
  for (Id i = 0; i < 48; ++i) f.threshold.facet_nodes.insert(f.threshold.facet_nodes.end(), {i, i + 1});
  const SizeRun run = RunToSize(mesh, f);
  ExpectFits(mesh, run, 2);
}

TEST(SizeCoarsenTest, QuadGridThresholdToAPoint) {
  const Mesh mesh = testing::Perturb(testing::QuadGrid(48, 48), 0.15, 4);
  const SizeRun run = RunToSize(mesh, PointThreshold({24, 24, 0}, 3, 15, 4, 1));
  ExpectFits(mesh, run, 1);
}

// Box-like contours on hexes: the fields' contour at sqrt(2) is the box's (round ones: below).
TEST(SizeCoarsenTest, HexGridBoxField) {
  const Mesh mesh = testing::HexGrid(20, 20, 20);
  const SizeRun run = RunToSize(mesh, BoxField({4, 4, 4}, {16, 16, 16}, 2, 1, 2));
  ExpectFits(mesh, run, 1);
}

TEST(SizeCoarsenTest, HexGridThresholdToABox) {
  const Mesh mesh = testing::HexGrid(20, 20, 20);
  SizeField f = PointThreshold({}, 0, 2, 2, 1);
  f.threshold.source = ThresholdField::Source::kBox;
  f.threshold.lo = {4, 4, 4};
  f.threshold.hi = {16, 16, 16};
  const SizeRun run = RunToSize(mesh, f);
  ExpectFits(mesh, run, 1);
}

// Round contours on hexes (a Ball, a Threshold to a point): a staircase region, coarsened since the hex
// pass trims the steps in its bands (before: unchanged, the pass undone). Measured 13824 -> 12800 and
// -> 13068 cells (first regions 2032 and 1736 cells), min SJ 0.26 / 0.40; the caps are those less 5% of
// the first region.
TEST(SizeCoarsenTest, HexGridBallAndPointThreshold) {
  const Mesh mesh = testing::HexGrid(24, 24, 24);
  for (const auto& [f, cap] : {std::pair{BallField({12, 12, 12}, 7, 2, 1, 2), 12900}, std::pair{PointThreshold({12, 12, 12}, 6, 9, 2, 1), 13155}}) {
    const SizeRun run = RunToSize(mesh, f);
    ExpectFits(mesh, run, 1);
    EXPECT_LE(run.result.diagnostics.output_cells, cap);
  }
}

TEST(SizeCoarsenTest, NothingTwiceTooFineLeavesTheMeshWithANote) {
  const Mesh mesh = testing::QuadGrid(16, 16);
  const SizeRun run = RunToSize(mesh, BoxField({0, 0, 0}, {16, 16, 0}, 1.3, 1, 0));
  EXPECT_EQ(run.result.mesh, mesh);
  ASSERT_TRUE(run.result.diagnostics.size_fit.has_value());
  EXPECT_EQ(run.result.diagnostics.size_fit->within_factor_2, 1.0);
  EXPECT_THAT(run.result.diagnostics.notes, ::testing::Contains(::testing::HasSubstr("no region wide enough")));
}

TEST(SizeCoarsenTest, ErrorsAndDeterminism) {
  const Mesh mesh = testing::QuadGrid(16, 16);
  CoarsenOptions options;
  options.size_field = std::make_shared<SizeField>(BoxField({0, 0, 0}, {1, 1, 0}, 0, 1, 0));
  EXPECT_THAT(Coarsen(mesh, options), StatusIs(absl::StatusCode::kInvalidArgument, "v_in"));
  const SizeField f = BoxField({4, 4, 0}, {12, 12, 0}, 3, 1, 4);
  const SizeRun a = RunToSize(testing::Perturb(mesh, 0.2, 1), f), b = RunToSize(testing::Perturb(mesh, 0.2, 1), f);
  EXPECT_EQ(a.result.mesh, b.result.mesh);
  options.size_field = std::make_shared<SizeField>(f);
  options.should_stop = [] { return true; };
  EXPECT_THAT(Coarsen(mesh, options), StatusIs(absl::StatusCode::kCancelled, "cancelled"));
}

}  // namespace
}  // namespace meshadapt::core
