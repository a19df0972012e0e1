// SPDX-License-Identifier: Apache-2.0
// Region-only coarsening (core/region_piece.h): the piece's run stitched back is bit for bit Coarsen on
// the whole mesh (cells, nodes, blocks, both maps, sets), and the piece is a small part of the mesh.
#include "core/region_piece.h"

#include <array>
#include <cmath>
#include <memory>

#include "core/boundary_model.h"
#include "core/coarsen.h"
#include "gtest/gtest.h"
#include "tests/testing/mesh_builders.h"
#include "tests/testing/set_checks.h"
#include "tests/testing/status_matchers.h"

namespace meshadapt::core {
namespace {

using P = std::array<double, 3>;

bool Near(double a, double b) { return std::abs(a - b) < 1e-9; }

CoarsenOptions BoxOptions(P lo, P hi, int levels) {
  CoarsenOptions o;
  o.region.kind = Region::Kind::kBox;
  o.region.lo = lo;
  o.region.hi = hi;
  o.levels = levels;
  return o;
}

// Two blocks split at x = split, a side set on the bottom (y = 0 for quads, z = 0 for hexes), one on the
// left side, a node set along the bottom-left edge and a probe node.
void AddBlocksAndSets(Mesh* mesh, double split, CoarsenOptions* o) {
  testing::SplitBlocks(mesh, split, 1, 2);
  const int up = mesh->cell_type == CellType::kHex8 ? 2 : 1;
  o->sets.block_names = {{1, "left"}, {2, "right"}};
  o->sets.side_sets.push_back(testing::SideSetWhere(*mesh, 1, "bottom", [up](const P& c) { return Near(c[up], 0); }));
  o->sets.side_sets.push_back(testing::SideSetWhere(*mesh, 2, "left", [](const P& c) { return Near(c[0], 0); }));
  o->sets.node_sets.push_back(
      testing::NodeSetWhere(*mesh, 3, "edge", [up](const P& x) { return Near(x[0], 0) && Near(x[up], 0); }));
  o->sets.node_sets.push_back(testing::NodeSetWhere(*mesh, 4, "probe", [](const P& x) {
    return Near(x[0], 10) && Near(x[1], 1);
  }));
}

void ExpectSameResult(const CoarsenResult& a, const CoarsenResult& b) {
  EXPECT_EQ(a.mesh.cell_type, b.mesh.cell_type);
  EXPECT_TRUE(a.mesh.coords == b.mesh.coords) << "coordinates differ (bitwise)";
  EXPECT_TRUE(a.mesh.cell2verts == b.mesh.cell2verts) << "connectivity differs";
  EXPECT_TRUE(a.mesh.cell_blocks == b.mesh.cell_blocks) << "blocks differ";
  EXPECT_TRUE(a.old_verts2new_verts == b.old_verts2new_verts) << "node map differs";
  EXPECT_TRUE(a.new_cells2old_cells == b.new_cells2old_cells) << "cell map differs";
  EXPECT_TRUE(a.sets == b.sets) << "sets differ";
  EXPECT_EQ(a.kept_cells, b.kept_cells);
  EXPECT_EQ(a.kept_nodes, b.kept_nodes);
  const CoarsenDiagnostics &x = a.diagnostics, &y = b.diagnostics;
  EXPECT_EQ(x.output_cells, y.output_cells);
  EXPECT_EQ(x.region_cells_before, y.region_cells_before);
  EXPECT_EQ(x.region_cells_after, y.region_cells_after);
  EXPECT_EQ(x.min_scaled_jacobian_before, y.min_scaled_jacobian_before);
  EXPECT_EQ(x.mean_scaled_jacobian_before, y.mean_scaled_jacobian_before);
  EXPECT_EQ(x.min_scaled_jacobian_after, y.min_scaled_jacobian_after);
  EXPECT_EQ(x.mean_scaled_jacobian_after, y.mean_scaled_jacobian_after);
  EXPECT_EQ(x.boundary.measure_before, y.boundary.measure_before);
  EXPECT_EQ(x.boundary.measure_after, y.boundary.measure_after);
  EXPECT_EQ(x.boundary.max_deviation, y.boundary.max_deviation);
  EXPECT_EQ(x.boundary.max_deviation_ratio, y.boundary.max_deviation_ratio);
  EXPECT_EQ(x.transition_valence, y.transition_valence);
  EXPECT_EQ(x.level_methods, y.level_methods);
  ASSERT_EQ(x.side_sets.size(), y.side_sets.size());
  for (size_t i = 0; i < x.side_sets.size(); ++i) EXPECT_EQ(x.side_sets[i].after, y.side_sets[i].after);
  for (size_t i = 0; i < x.blocks.size(); ++i) EXPECT_EQ(x.blocks[i].after, y.blocks[i].after);
}

// Both paths on the same mesh and options; the piece must be at most max_piece_share of the mesh and the
// run must have coarsened (so a stitch doing nothing fails).
void CheckRegionOnly(const Mesh& mesh, const CoarsenOptions& options, double max_piece_share) {
  const absl::StatusOr<CoarsenResult> whole = Coarsen(mesh, options);
  ASSERT_TRUE(whole.ok()) << whole.status();
  ASSERT_LT(whole->mesh.ncells(), mesh.ncells()) << "the whole-mesh run coarsened nothing";
  const absl::StatusOr<RegionPiece> piece = CutRegionPiece(mesh, options);
  ASSERT_TRUE(piece.ok()) << piece.status();
  EXPECT_LE(piece->cut.mesh.ncells(), max_piece_share * mesh.ncells());
  const absl::StatusOr<CoarsenResult> piece_run = Coarsen(piece->cut.mesh, piece->options);
  ASSERT_TRUE(piece_run.ok()) << piece_run.status();
  const absl::StatusOr<CoarsenResult> stitched = StitchRegionPiece(mesh, options, *piece, *piece_run);
  ASSERT_TRUE(stitched.ok()) << stitched.status();
  ExpectSameResult(*stitched, *whole);
  // With the whole mesh's boundary model (as the CLI passes it) the boundary report is Coarsen's too.
  CoarsenOptions with_model = options;
  absl::StatusOr<BoundaryModel> model = BoundaryModel::Build(mesh);
  ASSERT_TRUE(model.ok()) << model.status();
  with_model.boundary_model = std::make_shared<const BoundaryModel>(*std::move(model));
  const absl::StatusOr<CoarsenResult> direct = CoarsenRegionOnly(mesh, with_model);
  ASSERT_TRUE(direct.ok()) << direct.status();
  ExpectSameResult(*direct, *whole);
  const CoarsenDiagnostics::Boundary &x = direct->diagnostics.boundary, &y = whole->diagnostics.boundary;
  EXPECT_EQ(x.corners, y.corners);
  EXPECT_EQ(x.corners_kept, y.corners_kept);
  EXPECT_EQ(x.feature_nodes, y.feature_nodes);
  EXPECT_EQ(x.feature_nodes_kept, y.feature_nodes_kept);
  EXPECT_EQ(x.smooth_parts, y.smooth_parts);
  EXPECT_EQ(x.feature_curves, y.feature_curves);
}

TEST(RegionPieceTest, QuadInteriorBoxWithBlocksAndSetsIsBitIdentical) {
  Mesh mesh = testing::QuadGrid(64, 48);
  CoarsenOptions o = BoxOptions({20, 12, 0}, {44, 36, 0}, 2);
  AddBlocksAndSets(&mesh, 32, &o);
  CheckRegionOnly(mesh, o, 0.3);
}

TEST(RegionPieceTest, QuadBoxOnTheBoundaryWithSetsIsBitIdentical) {
  Mesh mesh = testing::QuadGrid(64, 48);
  CoarsenOptions o = BoxOptions({-1, -1, 0}, {24, 20, 0}, 1);
  AddBlocksAndSets(&mesh, 12, &o);
  CheckRegionOnly(mesh, o, 0.25);
}

TEST(RegionPieceTest, QuadRingAcrossItsCurvedBoundaryIsBitIdentical) {
  const Mesh mesh = testing::QuadRing(12, 96, 1.0, 2.0);
  CoarsenOptions o = BoxOptions({1.0, -0.8, 0}, {2.5, 0.8, 0}, 1);
  CheckRegionOnly(mesh, o, 0.35);
}

TEST(RegionPieceTest, HexInteriorBoxWithBlocksAndSetsIsBitIdentical) {
  Mesh mesh = testing::HexGrid(24, 24, 20);
  CoarsenOptions o = BoxOptions({8, 8, 6}, {16, 16, 14}, 1);  // 8^3 cells; the piece 14^3 of 11520
  AddBlocksAndSets(&mesh, 12, &o);
  CheckRegionOnly(mesh, o, 0.25);
}

TEST(RegionPieceTest, HexBoxOnTheBoundaryWithSetsIsBitIdentical) {
  Mesh mesh = testing::HexGrid(20, 20, 16);
  CoarsenOptions o = BoxOptions({-1, -1, -1}, {8, 8, 6}, 1);  // 8 x 8 x 6 at a corner; the piece 11 x 11 x 9
  AddBlocksAndSets(&mesh, 4, &o);
  CheckRegionOnly(mesh, o, 0.2);
}

TEST(RegionPieceTest, CellListRegionIsBitIdentical) {
  const Mesh mesh = testing::QuadGrid(48, 48);
  CoarsenOptions o;
  o.region.kind = Region::Kind::kCells;
  for (int j = 10; j < 30; ++j) {
    for (int i = 12; i < 32; ++i) o.region.cells.push_back(i + 48 * j);
  }
  CheckRegionOnly(mesh, o, 0.3);
}

TEST(RegionPieceTest, APieceFromAnotherRegionIsRefused) {
  const Mesh mesh = testing::QuadGrid(32, 32);
  const CoarsenOptions o = BoxOptions({8, 8, 0}, {24, 24, 0}, 1);
  const absl::StatusOr<RegionPiece> piece = CutRegionPiece(mesh, o);
  ASSERT_TRUE(piece.ok()) << piece.status();
  EXPECT_FALSE(RegionPiecePays(*piece, mesh));  // 22 x 22 of 32 x 32 cells
  // A run that changed the rim (here: the whole piece coarsened as a region) cannot be stitched.
  CoarsenOptions all = piece->options;
  all.region.lo = {-1, -1, 0};
  all.region.hi = {40, 40, 0};
  all.piece = nullptr;
  const absl::StatusOr<CoarsenResult> run = Coarsen(piece->cut.mesh, all);
  ASSERT_TRUE(run.ok()) << run.status();
  EXPECT_EQ(StitchRegionPiece(mesh, o, *piece, *run).status().code(), absl::StatusCode::kFailedPrecondition);
}

}  // namespace
}  // namespace meshadapt::core
