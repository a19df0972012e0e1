// SPDX-License-Identifier: Apache-2.0
// Quad refinement end to end (issue 19): the templates, the driver, and the figures the issue asks for.
#include "core/refine.h"

#include <cmath>
#include <iostream>

#include "core/adapt.h"
#include "core/adjacency.h"
#include "core/boundary_model.h"
#include "core/coarsen.h"
#include "core/grid.h"
#include "core/quality.h"
#include "core/refine_templates.h"
#include "core/region.h"
#include "core/size_field.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "tests/testing/coarsen_checks.h"
#include "tests/testing/gmsh_meshes.h"
#include "tests/testing/mesh_builders.h"
#include "tests/testing/status_matchers.h"

namespace meshadapt::core {
namespace {

using ::meshadapt::testing::MeetsCoarsenGuarantees;
using ::meshadapt::testing::Selected;
using ::meshadapt::testing::StatusIs;

constexpr auto Box = ::meshadapt::testing::QuadBox;

RefineResult RefineIn(const Mesh& mesh, const Region& region, int levels = 1) {
  RefineOptions options;
  options.region = region;
  options.levels = levels;
  absl::StatusOr<RefineResult> r = Refine(mesh, options);
  EXPECT_TRUE(r.ok()) << r.status();
  return r.ok() ? *std::move(r) : RefineResult{};
}

double Ratio(const RefineDiagnostics& d) {
  return static_cast<double>(d.region_cells_after) / static_cast<double>(d.region_cells_before);
}

// The marked cells' templates close around them: nodes with a marked neighbour only on a diagonal, and
// cells with three marked corners, mark more; the cells they change are region + one ring of templates.
std::vector<uint8_t> ChangedInputCells(const Mesh& in, const RefineResult& r) {
  std::vector<uint8_t> changed(in.ncells(), 0);
  std::vector<int> children(in.ncells(), 0);
  for (Id p : r.new_cells2old_cells) ++children[p];
  for (Id c = 0; c < in.ncells(); ++c) changed[c] = children[c] != 1;
  return changed;
}

TEST(RefineQuadTest, Grid64CentralBox) {
  const Mesh mesh = testing::QuadGrid(64, 64);
  const Region region = Box(16, 16, 48, 48);
  const RefineResult r = RefineIn(mesh, region);
  const RefineDiagnostics& d = r.diagnostics;
  EXPECT_EQ(d.region_cells_before, 32 * 32);
  // Measured 9.0x: every region cell becomes 3 x 3; the transition ring is outside the box.
  EXPECT_GE(Ratio(d), 8.95);
  EXPECT_GE(Ratio(d), 3.5);
  // Measured 0.707 (the corner and edge templates' worst corner).
  EXPECT_GE(d.min_scaled_jacobian_after, 0.70);
  EXPECT_EQ(d.inverted_cells_after, 0);
  EXPECT_TRUE(d.conforming_after);
  EXPECT_EQ(d.cells_refined, 32 * 32);
  EXPECT_EQ(d.cells_templated, 4 * 32 + 4);  // edge templates along the sides, corner templates at corners
  // 64^2 - 32^2 - 132 unchanged + 9 * 1024 + 5 * 128 + 3 * 4.
  EXPECT_EQ(d.output_cells, 64 * 64 - 32 * 32 - 132 + 9 * 1024 + 5 * 128 + 3 * 4);
  EXPECT_TRUE(MeetsCoarsenGuarantees(mesh, r.mesh, Selected(mesh, region)));
  // Unchanged cells first, in input order, and every input node kept with its id.
  Id k = 0;
  const std::vector<uint8_t> changed = ChangedInputCells(mesh, r);
  for (Id c = 0; c < mesh.ncells(); ++c) {
    if (changed[c]) continue;
    for (int j = 0; j < 4; ++j) ASSERT_EQ(r.mesh.cell(k)[j], mesh.cell(c)[j]);
    ASSERT_EQ(r.new_cells2old_cells[k++], c);
  }
  for (Id v = 0; v < mesh.nverts(); ++v) ASSERT_EQ(r.new_verts2old_verts[v], v);
  for (Id v = mesh.nverts(); v < r.mesh.nverts(); ++v) ASSERT_EQ(r.new_verts2old_verts[v], kNone);
}

TEST(RefineQuadTest, TwoLevelsNest) {
  const Mesh mesh = testing::QuadGrid(64, 64);
  const Region region = Box(16, 16, 48, 48);
  const RefineResult r = RefineIn(mesh, region, 2);
  const RefineDiagnostics& d = r.diagnostics;
  EXPECT_EQ(d.levels_run, 2);
  EXPECT_EQ(d.level_region_cells[1], 9 * 32 * 32);
  // Measured 81.0x and min scaled Jacobian 0.492 (0.447 unsmoothed): the second level's transition lands on
  // the first's templates outside the box (a template of a template: the edge template's corner cell).
  EXPECT_GE(Ratio(d), 80.9);
  EXPECT_GE(d.min_scaled_jacobian_after, 0.45);
  EXPECT_TRUE(MeetsCoarsenGuarantees(mesh, r.mesh, Selected(mesh, region)));
}

// Marked nodes on a diagonal only (two opposite corners) or three corners have no template: the closure
// marks the cell fully, and the result stays conforming and valid.
TEST(RefineQuadTest, ClosureOfDiagonalAndThreeCornerPatterns) {
  const Mesh mesh = testing::QuadGrid(8, 8);
  // Cells (2,2) and (3,3) touch at one node, so (3,2) and (2,3) have three marked corners; (4,4) has two
  // opposite ones from (3,3) and (5,5). Each fully marked cell marks more: the closure fills the staircase.
  const std::vector<Id> cells = {2 + 8 * 2, 3 + 8 * 3, 5 + 8 * 5};
  absl::StatusOr<TemplateRefinement> t = RefineQuadCells(mesh, cells);
  ASSERT_TRUE(t.ok()) << t.status();
  EXPECT_TRUE(BuildFacetAdjacency(t->mesh).ok());
  for (Id c = 0; c < t->mesh.ncells(); ++c) ASSERT_GT(ScaledJacobian(t->mesh, c), 0.7) << c;
  EXPECT_EQ(t->cells_refined, 16);  // measured: the 4 x 4 block of cells (2..5, 2..5)
  std::vector<int> children(mesh.ncells(), 0);
  for (Id p : t->cell_parent) ++children[p];
  std::vector<uint8_t> refined(mesh.ncells(), 0);
  for (Id c = 0; c < mesh.ncells(); ++c) {
    refined[c] = children[c] == 9;
    const Id i = c % 8, j = c / 8;
    EXPECT_EQ(refined[c], i >= 2 && i <= 5 && j >= 2 && j <= 5) << c;
  }
  EXPECT_TRUE(MeetsCoarsenGuarantees(mesh, t->mesh, refined));
  double area = 0;
  for (Id c = 0; c < t->mesh.ncells(); ++c) area += CellMeasure(t->mesh, c);
  EXPECT_NEAR(area, 64.0, 1e-9);
}

TEST(RefineQuadTest, FacetsAndBlocksFollowTheirParents) {
  const Mesh mesh = testing::QuadGrid(4, 4);
  absl::StatusOr<TemplateRefinement> t = RefineQuadCells(mesh, std::vector<Id>{0, 5});
  ASSERT_TRUE(t.ok()) << t.status();
  ASSERT_EQ(t->cell_parent.size(), static_cast<size_t>(t->mesh.ncells()));
  ASSERT_EQ(t->facet_on_parent.size(), static_cast<size_t>(4 * t->mesh.ncells()));
  // The children's facets on each parent facet add up to its length.
  std::vector<double> len(4 * mesh.ncells(), 0);
  for (Id c = 0; c < t->mesh.ncells(); ++c) {
    for (int lf = 0; lf < 4; ++lf) {
      const int8_t pf = t->facet_on_parent[4 * c + lf];
      if (pf < 0) continue;
      const Id a = t->mesh.cell(c)[lf], b = t->mesh.cell(c)[(lf + 1) % 4];
      len[4 * t->cell_parent[c] + pf] +=
          std::hypot(t->mesh.coords[3 * a] - t->mesh.coords[3 * b], t->mesh.coords[3 * a + 1] - t->mesh.coords[3 * b + 1]);
    }
  }
  for (double l : len) EXPECT_NEAR(l, 1.0, 1e-12);
}

// An unstructured gmsh plate (Algorithm 11, quasi-structured) and a raw blossom one, interior box.
void CheckPlate(const Mesh& mesh, double min_ratio, double min_sj) {
  const Region region = Box(2.2, 0.2, 3.8, 1.8);
  const RefineResult r = RefineIn(mesh, region);
  const RefineDiagnostics& d = r.diagnostics;
  EXPECT_GE(Ratio(d), min_ratio) << d.region_cells_before << " -> " << d.region_cells_after;
  EXPECT_GE(Ratio(d), 3.5);
  EXPECT_GE(d.min_scaled_jacobian_after, min_sj);
  EXPECT_GE(d.min_scaled_jacobian_after, 0.3);
  EXPECT_TRUE(d.conforming_after);
  EXPECT_TRUE(MeetsCoarsenGuarantees(mesh, r.mesh, ChangedInputCells(mesh, r)));
  std::cout << "plate: region " << d.region_cells_before << " -> " << d.region_cells_after << " ("
            << Ratio(d) << "x), min SJ " << d.min_scaled_jacobian_before << " -> " << d.min_scaled_jacobian_after
            << ", templated " << d.cells_templated << "\n";
}

// Measured 9.0x both (every region cell 3 x 3), min scaled Jacobian 0.651 -> 0.498 (quasi-structured) and
// 0.709 -> 0.401 (raw): the transition templates on skewed cells (0.396 and 0.389 before smoothing).
TEST(RefineQuadTest, GmshQuasiStructuredPlate) { CheckPlate(testing::GmshQuasiStructuredPlate(), 8.95, 0.45); }

TEST(RefineQuadTest, GmshRawPlate) { CheckPlate(testing::GmshRawPlateWithHole(), 8.95, 0.35); }

// Smoothing the last level's template nodes: two levels on the raw plate, measured 0.315 -> 0.366.
TEST(RefineQuadTest, SmoothingTheTemplatesHelps) {
  RefineOptions options;
  options.region = Box(2.2, 0.2, 3.8, 1.8);
  options.levels = 2;
  options.smooth_templates = false;
  const RefineResult plain = Refine(testing::GmshRawPlateWithHole(), options).value();
  options.smooth_templates = true;
  const RefineResult smoothed = Refine(testing::GmshRawPlateWithHole(), options).value();
  EXPECT_GE(plain.diagnostics.min_scaled_jacobian_after, 0.31);
  EXPECT_GE(smoothed.diagnostics.min_scaled_jacobian_after, 0.36);
  EXPECT_EQ(plain.mesh.cell2verts, smoothed.mesh.cell2verts);  // only node positions differ
  EXPECT_EQ(smoothed.diagnostics.inverted_cells_after, 0);
}

// Refine, then coarsen the same box: no more cells there than the input had.
TEST(RefineQuadTest, RefineThenCoarsenReturnsNoMoreCells) {
  const Mesh mesh = testing::QuadGrid(64, 64);
  const Region region = Box(16, 16, 48, 48);
  const RefineResult r = RefineIn(mesh, region);
  const int64_t before = testing::CellsInBox(mesh, 16, 16, 48, 48);
  for (int levels = 1; levels <= 2; ++levels) {
    const CoarsenResult c = testing::CoarsenIn(r.mesh, region, levels);
    const int64_t after = testing::CellsInBox(c.mesh, 16, 16, 48, 48);
    std::cout << "refine then coarsen, levels " << levels << ": " << before << " -> "
              << testing::CellsInBox(r.mesh, 16, 16, 48, 48) << " -> " << after << "\n";
    // Measured 1024 -> 9216 -> 2667 (one level) and -> 797 (two levels).
    if (levels == 2) {
      EXPECT_LE(after, before);
      EXPECT_LE(after, 840);
    }
  }
}

TEST(RefineQuadTest, SetsAndFieldsFollow) {
  Mesh mesh = testing::QuadGrid(8, 8);
  for (Id c = 0; c < mesh.ncells(); ++c) mesh.cell_blocks[c] = c % 8 < 4 ? 1 : 2;
  RefineOptions options;
  options.region = Box(0, 0, 3, 3);  // touches the bottom and left boundary, across no block change
  // Side set: the bottom edge of the first 8 cells; node set: two input nodes.
  SideSet bottom;
  bottom.id = 7;
  bottom.name = "bottom";
  for (Id i = 0; i < 8; ++i) bottom.cells.push_back(i), bottom.local_facets.push_back(0);
  options.sets.side_sets.push_back(bottom);
  NodeSet pins;
  pins.id = 3;
  pins.nodes = {0, 40};
  options.sets.node_sets.push_back(pins);
  Field x;
  x.name = "x";
  for (Id v = 0; v < mesh.nverts(); ++v) x.values.push_back(2 * mesh.coords[3 * v] + mesh.coords[3 * v + 1]);
  Field rho;
  rho.name = "rho";
  rho.association = FieldAssociation::kCell;
  for (Id c = 0; c < mesh.ncells(); ++c) rho.values.push_back(1 + c);
  options.fields = {x, rho};
  absl::StatusOr<RefineResult> r = Refine(mesh, options);
  ASSERT_TRUE(r.ok()) << r.status();
  // The bottom side set: 8 facets of length 1 -> the same length, all on the boundary at y = 0.
  ASSERT_EQ(r->sets.side_sets.size(), 1u);
  const SideSet& s = r->sets.side_sets[0];
  EXPECT_EQ(s.size(), 3 * 3 + 2 + 4);  // 3 refined cells x 3, the edge template's 2 and 4 unchanged
  EXPECT_TRUE(ValidateSets(r->mesh, r->sets).ok());
  double length = 0;
  for (Id k = 0; k < s.size(); ++k) {
    const Id a = r->mesh.cell(s.cells[k])[s.local_facets[k]], b = r->mesh.cell(s.cells[k])[(s.local_facets[k] + 1) % 4];
    EXPECT_EQ(r->mesh.coords[3 * a + 1], 0.0);
    EXPECT_EQ(r->mesh.coords[3 * b + 1], 0.0);
    length += std::abs(r->mesh.coords[3 * a] - r->mesh.coords[3 * b]);
  }
  EXPECT_NEAR(length, 8.0, 1e-12);
  EXPECT_EQ(r->sets.node_sets[0].nodes, pins.nodes);
  // Blocks follow the parents; the linear point field is exact; the cell field keeps its integral.
  for (Id c = 0; c < r->mesh.ncells(); ++c) EXPECT_EQ(r->mesh.cell_blocks[c], mesh.cell_blocks[r->new_cells2old_cells[c]]);
  ASSERT_EQ(r->fields.size(), 2u);
  for (Id v = 0; v < r->mesh.nverts(); ++v) {
    EXPECT_NEAR(r->fields[0].values[v], 2 * r->mesh.coords[3 * v] + r->mesh.coords[3 * v + 1], 1e-12);
  }
  double integral = 0;
  for (Id c = 0; c < r->mesh.ncells(); ++c) integral += r->fields[1].values[c] * CellMeasure(r->mesh, c);
  EXPECT_NEAR(integral, 64.0 * 65.0 / 2.0, 1e-9);
}

TEST(RefineQuadTest, Deterministic) {
  const Mesh& mesh = testing::GmshRawPlateWithHole();
  const Region region = testing::Disc(2.5, 1.0, 0.6);
  const RefineResult a = RefineIn(mesh, region, 2), b = RefineIn(mesh, region, 2);
  EXPECT_EQ(a.mesh, b.mesh);
  EXPECT_EQ(a.new_cells2old_cells, b.new_cells2old_cells);
  EXPECT_TRUE(MeetsCoarsenGuarantees(mesh, a.mesh, ChangedInputCells(mesh, a)));
}

TEST(RefineQuadTest, SizeFieldRefinesTheLargeCells) {
  const Mesh mesh = testing::QuadGrid(32, 32);
  auto field = std::make_shared<SizeField>();
  field->kind = SizeField::Kind::kBox;
  field->lo = {0, 0, 0};
  field->hi = {8, 32, 0};
  field->v_in = 0.3;
  field->v_out = 1;
  RefineOptions options;
  options.size_field = field;
  options.levels = 3;
  absl::StatusOr<RefineResult> r = Refine(mesh, options);
  ASSERT_TRUE(r.ok()) << r.status();
  // One level: 1/3 is within sqrt(2) of 0.3, so the second level finds nothing to refine.
  EXPECT_EQ(r->diagnostics.levels_run, 1);
  EXPECT_EQ(r->diagnostics.region_cells_before, 8 * 32);
  EXPECT_EQ(r->diagnostics.region_cells_after, 9 * 8 * 32);
}

TEST(RefineTest, Errors) {
  const Mesh mesh = testing::QuadGrid(4, 4);
  RefineOptions options;
  options.region.kind = Region::Kind::kCells;
  options.region.cells = {16};
  EXPECT_THAT(Refine(mesh, options), StatusIs(absl::StatusCode::kInvalidArgument, "16"));
  EXPECT_THAT(RefineQuadCells(mesh, std::vector<Id>{3, 3}), StatusIs(absl::StatusCode::kInvalidArgument, "cell 3"));
  EXPECT_THAT(RefineQuadCells(mesh, std::vector<Id>{-1}), StatusIs(absl::StatusCode::kInvalidArgument, "cell -1"));
  options.region.cells = {1};
  options.levels = 0;
  EXPECT_THAT(Refine(mesh, options), StatusIs(absl::StatusCode::kInvalidArgument, "levels"));
  // An empty selection: the mesh back unchanged, with a note.
  options.levels = 1;
  options.region = Box(100, 100, 101, 101);
  absl::StatusOr<RefineResult> r = Refine(mesh, options);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->mesh, mesh);
  EXPECT_FALSE(r->diagnostics.notes.empty());
}

// HEX8 goes to RefineHexCells through the driver: the box's 8 cells become 27 each, the rest as guaranteed.
TEST(RefineTest, HexGoesToTheHexTemplates) {
  const Mesh mesh = StructuredHexGrid(6, 6, 6).value();
  RefineOptions options;
  options.region = testing::BoxRegion(2, 2, 2, 4, 4, 4);
  ASSERT_OK_AND_ASSIGN(const RefineResult r0, Refine(mesh, options));
  const RefineResult* r = &r0;
  EXPECT_EQ(r->diagnostics.region_cells_before, 8);
  EXPECT_EQ(r->diagnostics.region_cells_after, 8 * 27);
  EXPECT_TRUE(r->diagnostics.conforming_after);
  EXPECT_EQ(r->diagnostics.inverted_cells_after, 0);
  EXPECT_TRUE(MeetsCoarsenGuarantees(mesh, r->mesh, ChangedInputCells(mesh, *r)));
}

// HEX8 through the driver (core/refine_hex.cc's templates): a 24^3 grid's central 8^3 box, the issue's
// figure (region cells x >= 7, min scaled Jacobian >= 0.2).
TEST(RefineHexDriverTest, Grid24CentralBox) {
  const Mesh mesh = StructuredHexGrid(24, 24, 24).value();
  const Region region = testing::BoxRegion(8, 8, 8, 16, 16, 16);
  const RefineResult r = RefineIn(mesh, region);
  const RefineDiagnostics& d = r.diagnostics;
  EXPECT_EQ(d.region_cells_before, 512);
  EXPECT_GE(Ratio(d), 26.9);  // measured 27: every region hex becomes 27; the templates are outside the box
  EXPECT_GE(d.min_scaled_jacobian_after, 0.44);  // measured 0.4615
  EXPECT_EQ(d.inverted_cells_after, 0);
  EXPECT_TRUE(d.conforming_after);
  EXPECT_TRUE(MeetsCoarsenGuarantees(mesh, r.mesh, Selected(mesh, region)));
  std::cout << "24^3 box: x" << Ratio(d) << ", min SJ " << d.min_scaled_jacobian_after << "\n";
}

// An extruded gmsh plate with a hole (raw blossom quads, 3 layers): a ball at the hole, so new boundary nodes
// land on the curved hole and are put back on the input boundary model.
TEST(RefineHexDriverTest, ExtrudedPlateBallAtTheHole) {
  absl::StatusOr<Mesh> mesh = testing::MeshWithGmsh("refine_plate_hex", R"(
SetFactory("OpenCASCADE");
Rectangle(1) = {0, 0, 0, 2, 1};
Disk(2) = {0.6, 0.5, 0, 0.25};
BooleanDifference(3) = { Surface{1}; Delete; }{ Surface{2}; Delete; };
Mesh.CharacteristicLengthMax = 0.08;
Mesh.Algorithm = 6;
Mesh.RecombineAll = 1;
Extrude {0, 0, 0.2} { Surface{3}; Layers{3}; Recombine; }
)", 3);
  ASSERT_OK(mesh);
  Region region;
  region.kind = Region::Kind::kSphere;
  region.centre = {0.6, 0.5, 0.1};
  region.radius = 0.45;
  const RefineResult r = RefineIn(*mesh, region);
  const RefineDiagnostics& d = r.diagnostics;
  ASSERT_GT(d.region_cells_before, 0);
  EXPECT_GE(Ratio(d), 26.9);  // measured 27 (264 -> 7128); the issue asks >= 7
  EXPECT_GE(d.min_scaled_jacobian_after, 0.28);  // measured 0.292
  EXPECT_EQ(d.inverted_cells_after, 0);
  EXPECT_TRUE(d.conforming_after);
  EXPECT_GT(d.boundary_nodes_projected, 0);
  EXPECT_LE(d.max_boundary_deviation, 1e-9);  // measured 1.6e-16: new boundary nodes land on the input facets
  EXPECT_TRUE(MeetsCoarsenGuarantees(*mesh, r.mesh, ChangedInputCells(*mesh, r)));
  std::cout << "extruded plate ball: " << d.region_cells_before << " -> " << d.region_cells_after << " x" << Ratio(d)
            << ", min SJ " << d.min_scaled_jacobian_after << ", boundary deviation " << d.max_boundary_deviation
            << " (" << d.boundary_nodes_projected << " nodes)\n";
}

// A stop request (the server's cancel or deadline) ends Refine and Adapt with CANCELLED: before the first
// level, or at the second after one ran.
TEST(RefineTest, ShouldStopCancels) {
  const Mesh mesh = testing::QuadGrid(16, 16);
  RefineOptions options;
  options.region = Box(4, 4, 12, 12);
  options.levels = 2;
  options.should_stop = [] { return true; };
  EXPECT_THAT(Refine(mesh, options), StatusIs(absl::StatusCode::kCancelled, "cancelled"));
  int polls = 0;
  options.should_stop = [&polls] { return ++polls > 1; };
  EXPECT_THAT(Refine(mesh, options), StatusIs(absl::StatusCode::kCancelled, "cancelled"));
  EXPECT_EQ(polls, 2);
  AdaptOptions adapt;
  auto field = std::make_shared<SizeField>();
  field->kind = SizeField::Kind::kBox;
  field->lo = {0, 0, 0};
  field->hi = {4, 16, 0};
  field->v_in = 0.4;
  field->v_out = 2.5;
  adapt.size_field = field;
  adapt.should_stop = [] { return true; };
  EXPECT_THAT(Adapt(mesh, adapt), StatusIs(absl::StatusCode::kCancelled, "cancelled"));
}

}  // namespace
}  // namespace meshadapt::core
