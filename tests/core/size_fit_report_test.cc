// SPDX-License-Identifier: Apache-2.0
// The size-fit report (7 bins, cells and edges, asked-to-coarsen cells) and the gradation of a target
// size field, on hand-made meshes whose sizes are known exactly.
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <memory>
#include <random>
#include <vector>

#include "core/adjacency.h"
#include "core/size_coarsen.h"
#include "core/size_field.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "tests/testing/coarsen_checks.h"
#include "tests/testing/mesh_builders.h"
#include "tests/testing/status_matchers.h"

namespace meshadapt::core {
namespace {

using ::meshadapt::testing::StatusIs;
using ::testing::ElementsAre;
using ::testing::HasSubstr;

std::vector<Id> Identity(Id n) {
  std::vector<Id> v(n);
  for (Id i = 0; i < n; ++i) v[i] = i;
  return v;
}

SizeField CellValues(std::vector<double> values) {
  SizeField f;
  f.kind = SizeField::Kind::kCellValues;
  f.values = std::move(values);
  return f;
}

TEST(SizeFitReportTest, Bins) {
  EXPECT_EQ(SizeFitBin(0.2), 0);
  EXPECT_EQ(SizeFitBin(0.25), 1);
  EXPECT_EQ(SizeFitBin(0.5), 2);
  EXPECT_EQ(SizeFitBin(0.69), 2);
  EXPECT_EQ(SizeFitBin(0.7), 3);
  EXPECT_EQ(SizeFitBin(1.4), 3);
  EXPECT_EQ(SizeFitBin(1.5), 4);
  EXPECT_EQ(SizeFitBin(2.0), 4);
  EXPECT_EQ(SizeFitBin(2.5), 5);
  EXPECT_EQ(SizeFitBin(4.0), 5);
  EXPECT_EQ(SizeFitBin(4.5), 6);
}

// Four unit squares in a row, cell targets 5, 1/0.6, 1, 1/3: cell ratios 0.2, 0.6, 1, 3. Edge targets are
// the mean of the targets of the cells around the edge (per-cell values), so the 13 edges are: cell 0's
// three outer edges 0.2, the 0|1 edge 1 / mean(5, 1/0.6) = 0.3, cell 1's two 0.6, the 1|2 edge 0.75, cell
// 2's two 1, the 2|3 edge 1.5, cell 3's three 3.
TEST(SizeFitReportTest, CellAndEdgeCountsOnAKnownMesh) {
  const Mesh mesh = testing::QuadGrid(4, 1);
  const SizeField field = CellValues({5, 1 / 0.6, 1, 1 / 3.0});
  ASSERT_OK(CheckSizeField(mesh, field));
  SizeFit fit;
  ReportSizeFit(field, mesh, mesh, Identity(4), {1, 1, 0, 0}, &fit);
  EXPECT_THAT(fit.cell_fit.histogram, ElementsAre(1, 0, 1, 1, 0, 1, 0));
  EXPECT_EQ(fit.cell_fit.count, 4);
  EXPECT_DOUBLE_EQ(fit.cell_fit.within_07_14, 0.25);
  EXPECT_DOUBLE_EQ(fit.cell_fit.within_factor_2, 0.5);
  EXPECT_THAT(fit.edge_fit.histogram, ElementsAre(3, 1, 2, 3, 1, 3, 0));
  EXPECT_EQ(fit.edge_fit.count, 13);
  EXPECT_DOUBLE_EQ(fit.edge_fit.within_07_14, 3.0 / 13);
  EXPECT_DOUBLE_EQ(fit.edge_fit.within_factor_2, 6.0 / 13);
  // Asked to coarsen: target >= sqrt(2) x size, cells 0 (5) and 1 (1.67), not 2 (1) or 3.
  EXPECT_EQ(fit.asked_input_cells, 2);
  EXPECT_THAT(fit.asked_cell_fit.histogram, ElementsAre(1, 0, 1, 0, 0, 0, 0));
  EXPECT_THAT(fit.asked_edge_fit.histogram, ElementsAre(3, 1, 2, 1, 0, 0, 0));
  // The 6-bin figures stay as they were ([0.5, 1) and [1, 2] together: within 2x).
  EXPECT_THAT(fit.histogram, ElementsAre(1, 0, 1, 1, 1, 0));
  EXPECT_DOUBLE_EQ(fit.within_factor_2, 0.5);
  EXPECT_EQ(fit.coarsened_cells, 2);
  EXPECT_DOUBLE_EQ(fit.coarsened_within_factor_2, 0.5);
}

// Analytic fields are evaluated at the edge midpoint: a Box [0,1]^2 of 0.5 (inclusive, no transition) in
// 2 outside, on two unit squares. Cell 0's three edges and the shared edge x = 1 are inside (ratio 2),
// cell 1's three outer edges outside (ratio 0.5).
TEST(SizeFitReportTest, AnalyticEdgeTargetsAtTheMidpoint) {
  const Mesh mesh = testing::QuadGrid(2, 1);
  SizeField box;
  box.kind = SizeField::Kind::kBox;
  box.lo = {0, 0, 0};
  box.hi = {1, 1, 0};
  box.v_in = 0.5;
  box.v_out = 2;
  SizeFit fit;
  ReportSizeFit(box, mesh, mesh, Identity(2), {0, 0}, &fit);
  EXPECT_THAT(fit.edge_fit.histogram, ElementsAre(0, 0, 3, 0, 4, 0, 0));
  EXPECT_THAT(fit.cell_fit.histogram, ElementsAre(0, 0, 1, 0, 1, 0, 0));
  EXPECT_EQ(fit.asked_input_cells, 1);  // cell 1: target 2 >= sqrt(2)
}

// Node-sharing neighbours of every cell (sorted, itself excluded).
std::vector<std::vector<Id>> Neighbours(const Mesh& mesh) {
  const Csr v2c = BuildVertexToCells(mesh);
  std::vector<std::vector<Id>> n(mesh.ncells());
  for (Id c = 0; c < mesh.ncells(); ++c) {
    for (int i = 0; i < mesh.verts_per_cell(); ++i) {
      for (Id d : v2c.row(mesh.cell(c)[i])) {
        if (d != c) n[c].push_back(d);
      }
    }
    std::sort(n[c].begin(), n[c].end());
    n[c].erase(std::unique(n[c].begin(), n[c].end()), n[c].end());
  }
  return n;
}

double LargestNeighbourRatio(const Mesh& mesh, const std::vector<double>& t) {
  double worst = 1;
  const auto nbrs = Neighbours(mesh);
  for (Id c = 0; c < mesh.ncells(); ++c) {
    for (Id d : nbrs[c]) worst = std::max(worst, t[d] / t[c]);
  }
  return worst;
}

// A jump x16 across x = 8 of a 16 x 16 grid: graded with H = 2, columns 8, 9, 10 go to 2, 4, 8; the
// report names the jump.
TEST(GradationTest, AJumpOf16IsGradedTo2AndReported) {
  const Mesh mesh = testing::QuadGrid(16, 16);
  std::vector<double> t(mesh.ncells());
  for (Id c = 0; c < mesh.ncells(); ++c) t[c] = c % 16 < 8 ? 1 : 16;
  std::vector<double> graded = t;
  const SizeGradation g = GradeTargets(mesh, 2, &graded);
  EXPECT_LE(LargestNeighbourRatio(mesh, graded), 2 + 1e-12);
  for (Id c = 0; c < mesh.ncells(); ++c) {
    const int col = static_cast<int>(c % 16);
    const double want = col < 8 ? 1 : std::min(16.0, std::pow(2.0, col - 7));
    EXPECT_DOUBLE_EQ(graded[c], want) << "cell " << c;
  }
  EXPECT_EQ(g.cells_lowered, 3 * 16);
  EXPECT_DOUBLE_EQ(g.max_ratio, 16);
  EXPECT_THAT(g.max_ratio_cells, ElementsAre(7, 8));
  EXPECT_EQ(GradationNote(g), "the field asked for x16 between cells 7 and 8; limited to 2 (48 cells' targets lowered)");

  // Off: nothing changes, the jump is still named.
  std::vector<double> same = t;
  const SizeGradation off = GradeTargets(mesh, 0, &same);
  EXPECT_EQ(same, t);
  EXPECT_EQ(off.cells_lowered, 0);
  EXPECT_THAT(GradationNote(off), HasSubstr("x16 between cells 7 and 8 (gradation off)"));
}

// The sweep gives the largest field below the raw one with the limit: t[j] = min_i raw[i] x H^hops(i, j).
TEST(GradationTest, MatchesTheClosedFormOnARandomField) {
  const Mesh mesh = testing::QuadGrid(7, 6);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(0, 5);
  std::vector<double> raw(mesh.ncells());
  for (double& x : raw) x = std::exp(u(rng));
  std::vector<double> graded = raw;
  GradeTargets(mesh, 1.5, &graded);
  const auto nbrs = Neighbours(mesh);
  for (Id j = 0; j < mesh.ncells(); ++j) {
    // Hop distances from j (breadth first).
    std::vector<int> hops(mesh.ncells(), -1);
    std::vector<Id> queue = {j};
    hops[j] = 0;
    for (size_t q = 0; q < queue.size(); ++q) {
      for (Id d : nbrs[queue[q]]) {
        if (hops[d] < 0) {
          hops[d] = hops[queue[q]] + 1;
          queue.push_back(d);
        }
      }
    }
    double want = std::numeric_limits<double>::infinity();
    for (Id i = 0; i < mesh.ncells(); ++i) want = std::min(want, raw[i] * std::pow(1.5, hops[i]));
    EXPECT_NEAR(graded[j], want, 1e-9 * want) << "cell " << j;
  }
}

// Through CoarsenToSize: a per-cell field with a jump x16 is graded before coarsening (every level's targets
// within H of their neighbours'), the report carries the gradation and a note names the jump.
TEST(GradationTest, CoarsenToSizeGradesAndReports) {
  const Mesh mesh = testing::QuadGrid(32, 32);
  std::vector<double> values(mesh.ncells());
  for (Id c = 0; c < mesh.ncells(); ++c) values[c] = c % 32 < 16 ? 1 : 16;
  SizeField field = CellValues(values);
  SizeField graded = field;
  const SizeGradation g = GradeSizeField(mesh, &graded);
  ASSERT_EQ(graded.cell_limits.size(), static_cast<size_t>(mesh.ncells()));
  EXPECT_LE(LargestNeighbourRatio(mesh, TargetSizes(graded, mesh, mesh, Identity(mesh.ncells()))), 2 + 1e-12);
  EXPECT_EQ(g.cells_lowered, 3 * 32);

  CoarsenOptions options;
  options.levels = 4;
  options.size_field = std::make_shared<SizeField>(field);
  absl::StatusOr<CoarsenResult> r = Coarsen(mesh, options);
  ASSERT_OK(r);
  const CoarsenDiagnostics& d = r->diagnostics;
  ASSERT_TRUE(d.size_fit.has_value());
  EXPECT_EQ(d.size_fit->gradation.hgrad, 2);
  EXPECT_EQ(d.size_fit->gradation.cells_lowered, 3 * 32);
  EXPECT_DOUBLE_EQ(d.size_fit->gradation.max_ratio, 16);
  EXPECT_THAT(d.notes, ::testing::Contains(HasSubstr("the field asked for x16 between cells 15 and 16; limited to 2")));
  EXPECT_LT(d.output_cells, d.input_cells);
  EXPECT_EQ(d.size_fit->cell_fit.count, d.output_cells);

  // hgrad must be 0 (off) or > 1.
  field.hgrad = 1;
  EXPECT_THAT(CheckSizeField(mesh, field), StatusIs(absl::StatusCode::kInvalidArgument, "hgrad"));
  field.hgrad = 0;
  EXPECT_OK(CheckSizeField(mesh, field));
}

}  // namespace
}  // namespace meshadapt::core
