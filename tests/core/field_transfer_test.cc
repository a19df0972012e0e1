// SPDX-License-Identifier: Apache-2.0
// Fields carried onto coarsened meshes (core/field_transfer.h): linear point fields exact at every output
// node, constants exact, cell-field integrals kept over the changed part, material ids by majority, and
// every unchanged node and cell copied, on grids and unstructured quads and hexes.
#include "core/field_transfer.h"

#include <cmath>
#include <functional>

#include "core/boundary_model.h"
#include "core/coarsen.h"
#include "core/quality.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "tests/testing/coarsen_checks.h"
#include "tests/testing/gmsh_meshes.h"
#include "tests/testing/mesh_builders.h"
#include "tests/testing/status_matchers.h"

namespace meshadapt::core {
namespace {

using ::meshadapt::testing::StatusIs;

using Point = std::array<double, 3>;

std::vector<double> AtNodes(const Mesh& m, const std::function<double(const Point&)>& f) {
  std::vector<double> v(m.nverts());
  for (Id n = 0; n < m.nverts(); ++n) v[n] = f({m.coords[3 * n], m.coords[3 * n + 1], m.coords[3 * n + 2]});
  return v;
}

Point Centroid(const Mesh& m, Id c) {
  Point p{0, 0, 0};
  for (int a = 0; a < m.verts_per_cell(); ++a) {
    for (int d = 0; d < 3; ++d) p[d] += m.coords[3 * m.cell(c)[a] + d] / m.verts_per_cell();
  }
  return p;
}

std::vector<double> AtCells(const Mesh& m, const std::function<double(const Point&)>& f) {
  std::vector<double> v(m.ncells());
  for (Id c = 0; c < m.ncells(); ++c) v[c] = f(Centroid(m, c));
  return v;
}

// Runs every check of the issue on one coarsening of `mesh` in `region`.
void ExpectTransfersExactly(const Mesh& mesh, const Region& region, int levels = 1) {
  const CoarsenResult r = testing::CoarsenIn(mesh, region, levels);
  ASSERT_LT(r.mesh.ncells(), mesh.ncells()) << "the case must coarsen";
  absl::StatusOr<FieldTransfer> t = FieldTransfer::Build(mesh, r.mesh, r.old_verts2new_verts, r.new_cells2old_cells);
  ASSERT_TRUE(t.ok()) << t.status();
  EXPECT_GT(t->changed_output_cells(), 0);
  EXPECT_LT(t->changed_output_cells(), r.mesh.ncells()) << "the change is local";

  // Linear point field (two components): exact at every output node.
  const bool hex = mesh.cell_type == CellType::kHex8;
  auto lin = [hex](const Point& p) { return 1.5 + 2 * p[0] - 3 * p[1] + (hex ? 0.5 * p[2] : 0.0); };
  std::vector<double> two(2 * mesh.nverts());
  const std::vector<double> l = AtNodes(mesh, lin);
  for (Id n = 0; n < mesh.nverts(); ++n) two[2 * n] = l[n], two[2 * n + 1] = -7 * l[n];
  FieldTransferReport rep;
  absl::StatusOr<std::vector<double>> out = t->PointField(two, 2, &rep);
  ASSERT_TRUE(out.ok()) << out.status();
  const std::vector<double> expect = AtNodes(r.mesh, lin);
  double scale = 0, worst = 0;
  for (double v : l) scale = std::max(scale, std::abs(v));
  for (Id n = 0; n < r.mesh.nverts(); ++n) {
    worst = std::max(worst, std::abs((*out)[2 * n] - expect[n]));
    worst = std::max(worst, std::abs((*out)[2 * n + 1] + 7 * expect[n]) / 7);
  }
  EXPECT_LE(worst, 1e-9 * scale) << "linear field not exact";
  EXPECT_EQ(rep.max_change_unmoved, 0);

  // Constant point and cell fields: exact.
  out = t->PointField(std::vector<double>(mesh.nverts(), 4.25), 1);
  ASSERT_TRUE(out.ok());
  for (double v : *out) ASSERT_EQ(v, 4.25);
  out = t->CellField(std::vector<double>(mesh.ncells(), -2.5), 1, CellFieldKind::kConservative, &rep);
  ASSERT_TRUE(out.ok());
  if (std::abs(rep.volume_after - rep.volume_before) <= 1e-12 * rep.volume_before) {
    for (double v : *out) ASSERT_EQ(v, -2.5);
  } else {
    // Boundary nodes slid on a curve: the integral is kept, the constant scaled by the volume ratio.
    const double scaled = -2.5 * rep.volume_before / rep.volume_after;
    for (Id c = 0; c < r.mesh.ncells(); ++c) {
      ASSERT_TRUE((*out)[c] == -2.5 || std::abs((*out)[c] - scaled) <= 1e-12) << (*out)[c];
    }
    EXPECT_NEAR(rep.integral_after, rep.integral_before, 1e-12 * std::abs(rep.integral_before));
  }

  // Smooth cell field: integral over the changed part kept, unchanged cells copied.
  auto smooth = [](const Point& p) { return 3 + std::sin(0.7 * p[0]) * std::cos(0.4 * p[1]) + 0.1 * p[2]; };
  const std::vector<double> cf = AtCells(mesh, smooth);
  out = t->CellField(cf, 1, CellFieldKind::kConservative, &rep);
  ASSERT_TRUE(out.ok());
  EXPECT_NEAR(rep.integral_after, rep.integral_before, 1e-9 * std::abs(rep.integral_before));
  EXPECT_EQ(rep.max_change_unmoved, 0);
  double lo = 1e300, hi = -1e300;
  for (double v : cf) lo = std::min(lo, v), hi = std::max(hi, v);
  for (double v : *out) {
    EXPECT_GE(v, lo - 1e-3 * (hi - lo));  // an average of the input stays in its range (up to the shift)
    EXPECT_LE(v, hi + 1e-3 * (hi - lo));
  }
  // The whole-mesh integral too: unchanged cells copy, so the difference is the changed part's.
  double whole_in = 0, whole_out = 0;
  for (Id c = 0; c < mesh.ncells(); ++c) whole_in += cf[c] * CellMeasure(mesh, c);
  for (Id c = 0; c < r.mesh.ncells(); ++c) whole_out += (*out)[c] * CellMeasure(r.mesh, c);
  EXPECT_NEAR(whole_out, whole_in, 1e-9 * std::abs(whole_in));

  // Material ids: the majority by volume is the block the coarsening kept for each output cell.
  std::vector<double> ids(mesh.ncells());
  for (Id c = 0; c < mesh.ncells(); ++c) ids[c] = mesh.cell_blocks[c];
  out = t->CellField(ids, 1, CellFieldKind::kCategorical);
  ASSERT_TRUE(out.ok());
  int64_t wrong = 0;
  for (Id c = 0; c < r.mesh.ncells(); ++c) wrong += (*out)[c] != r.mesh.cell_blocks[c];
  EXPECT_EQ(wrong, 0);
}

TEST(FieldTransferTest, QuadGridBoxAcrossTwoBlocks) {
  Mesh mesh = testing::QuadGrid(24, 24, 1.0 / 24);
  testing::SplitBlocks(&mesh, 0.5, 1, 2);
  ExpectTransfersExactly(mesh, testing::QuadBox(0.2, 0.2, 0.8, 0.8), 2);
}

TEST(FieldTransferTest, PerturbedQuadGridDisc) {
  Mesh mesh = testing::Perturb(testing::QuadGrid(24, 24, 1.0 / 24), 0.2 / 24, 7);
  testing::SplitBlocks(&mesh, 0.45, 3, 5);
  ExpectTransfersExactly(mesh, testing::Disc(0.5, 0.5, 0.3));
}

TEST(FieldTransferTest, RawGmshPlateWithHole) {
  Mesh mesh = testing::GmshRawPlateWithHole();
  testing::SplitBlocks(&mesh, 2.0, 1, 2);
  // Touches the hole, so boundary nodes slide on the curve.
  ExpectTransfersExactly(mesh, testing::QuadBox(0.4, 0.3, 2.6, 1.7));
}

TEST(FieldTransferTest, HexGridBoxOnTheBoundary) {
  Mesh mesh = testing::HexGrid(10, 10, 10, 0.1);
  testing::SplitBlocks(&mesh, 0.5, 1, 2);
  ExpectTransfersExactly(mesh, testing::BoxRegion(0.0, 0.2, 0.2, 0.8, 0.8, 0.8));
}

TEST(FieldTransferTest, HexBallTwoLevels) {
  const Mesh mesh = testing::Perturb(testing::HexGrid(12, 12, 12, 1.0 / 12), 0.1 / 12, 3);
  ExpectTransfersExactly(mesh, testing::SphereRegion(0.5, 0.5, 0.5, 0.4), 2);
}

TEST(FieldTransferTest, QuadtreeTemplateHex) {
  const Mesh mesh = testing::ExtrudedQuadtreeHex(6, 6, 12, 16);
  ExpectTransfersExactly(mesh, testing::BoxRegion(4, 6, 4, 20, 22, 12));
}

TEST(FieldTransferTest, UnchangedMeshCopiesEverything) {
  const Mesh mesh = testing::QuadGrid(4, 4);
  std::vector<Id> id_nodes(mesh.nverts()), id_cells(mesh.ncells());
  for (Id i = 0; i < mesh.nverts(); ++i) id_nodes[i] = i;
  for (Id i = 0; i < mesh.ncells(); ++i) id_cells[i] = i;
  absl::StatusOr<FieldTransfer> t = FieldTransfer::Build(mesh, mesh, id_nodes, id_cells);
  ASSERT_TRUE(t.ok());
  EXPECT_EQ(t->changed_output_cells(), 0);
  EXPECT_EQ(t->located_nodes(), 0);
  const std::vector<double> f = AtCells(mesh, [](const Point& p) { return p[0] * p[1]; });
  EXPECT_EQ(*t->CellField(f, 1, CellFieldKind::kConservative), f);
}

TEST(FieldTransferTest, BadInputIsRefusedNamingWhat) {
  const Mesh mesh = testing::QuadGrid(4, 4);
  std::vector<Id> nodes(mesh.nverts()), cells(mesh.ncells());
  for (Id i = 0; i < mesh.nverts(); ++i) nodes[i] = i;
  for (Id i = 0; i < mesh.ncells(); ++i) cells[i] = i;
  std::vector<Id> short_nodes(nodes.begin(), nodes.end() - 1);
  EXPECT_THAT(FieldTransfer::Build(mesh, mesh, short_nodes, cells),
              StatusIs(absl::StatusCode::kInvalidArgument, "input_node map has 24 entries for 25"));
  std::vector<Id> bad_cells = cells;
  bad_cells[3] = 99;
  EXPECT_THAT(FieldTransfer::Build(mesh, mesh, nodes, bad_cells),
              StatusIs(absl::StatusCode::kInvalidArgument, "output cell 3 comes from input cell 99"));
  absl::StatusOr<FieldTransfer> t = FieldTransfer::Build(mesh, mesh, nodes, cells);
  ASSERT_TRUE(t.ok());
  EXPECT_THAT(t->PointField(std::vector<double>(3, 0.0), 1),
              StatusIs(absl::StatusCode::kInvalidArgument, "3 values for 25 input nodes"));
  std::vector<double> nan(mesh.nverts(), 1.0);
  nan[7] = std::nan("");
  EXPECT_THAT(t->PointField(nan, 1), StatusIs(absl::StatusCode::kInvalidArgument, "node 7"));
  std::vector<double> frac(mesh.ncells(), 1.0);
  frac[5] = 1.5;
  EXPECT_THAT(t->CellField(frac, 1, CellFieldKind::kCategorical),
              StatusIs(absl::StatusCode::kInvalidArgument, "cell 5 is 1.5"));
}

}  // namespace
}  // namespace meshadapt::core
