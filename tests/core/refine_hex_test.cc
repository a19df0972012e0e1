// SPDX-License-Identifier: Apache-2.0
// HEX8 refinement templates: each template alone on a unit cube, a central box in a 24^3 grid, a round
// region (the marking closure) and an extruded gmsh part.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "core/adjacency.h"
#include "core/grid.h"
#include "core/quality.h"
#include "core/refine_templates.h"
#include "core/validate.h"
#include "gtest/gtest.h"
#include "tests/testing/coarsen_checks.h"
#include "tests/testing/gmsh_meshes.h"
#include "tests/testing/mesh_builders.h"

namespace meshadapt::core {
namespace {

using ::meshadapt::testing::MeetsCoarsenGuarantees;

std::array<double, 3> Centroid(const Mesh& mesh, Id c) {
  std::array<double, 3> x = {0, 0, 0};
  for (int k = 0; k < 8; ++k) {
    for (int d = 0; d < 3; ++d) x[d] += mesh.coords[3 * static_cast<int64_t>(mesh.cell(c)[k]) + d] / 8;
  }
  return x;
}

bool InBox(const std::array<double, 3>& x, double lo, double hi) {
  return x[0] > lo && x[0] < hi && x[1] > lo && x[1] < hi && x[2] > lo && x[2] < hi;
}

// The cells whose centroid is in the cube (lo, hi)^3, as a list and as a mask.
std::vector<Id> CellsInCube(const Mesh& mesh, double lo, double hi, std::vector<uint8_t>* mask) {
  std::vector<Id> cells;
  mask->assign(mesh.ncells(), 0);
  for (Id c = 0; c < mesh.ncells(); ++c) {
    if (!InBox(Centroid(mesh, c), lo, hi)) continue;
    cells.push_back(c);
    (*mask)[c] = 1;
  }
  return cells;
}

// The children of `parent` as a mesh of their own (nodes renumbered in first-use order).
Mesh ChildrenOf(const TemplateRefinement& r, Id parent, std::vector<Id>* children) {
  Mesh sub;
  sub.cell_type = CellType::kHex8;
  std::map<Id, Id> old2new;
  for (Id c = 0; c < r.mesh.ncells(); ++c) {
    if (r.cell_parent[c] != parent) continue;
    children->push_back(c);
    for (int k = 0; k < 8; ++k) {
      const Id v = r.mesh.cell(c)[k];
      auto [it, inserted] = old2new.try_emplace(v, sub.nverts());
      if (inserted) sub.coords.insert(sub.coords.end(), &r.mesh.coords[3 * v], &r.mesh.coords[3 * v] + 3);
      sub.cell2verts.push_back(it->second);
    }
    sub.cell_blocks.push_back(1);
  }
  return sub;
}

double QuadArea(const Mesh& mesh, const Id* fv) {
  auto p = [&](int k) { return &mesh.coords[3 * static_cast<int64_t>(fv[k])]; };
  double d1[3], d2[3];
  for (int d = 0; d < 3; ++d) {
    d1[d] = p(2)[d] - p(0)[d];
    d2[d] = p(3)[d] - p(1)[d];
  }
  const double n[3] = {d1[1] * d2[2] - d1[2] * d2[1], d1[2] * d2[0] - d1[0] * d2[2], d1[0] * d2[1] - d1[1] * d2[0]};
  return 0.5 * std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
}

double MinQuality(const Mesh& mesh, const std::vector<Id>& cells) {
  double q = 1;
  for (Id c : cells) q = std::min(q, ScaledJacobian(mesh, c));
  return q;
}

// Unchanged input cells come first, in input order and with their own nodes; input nodes keep their ids.
void ExpectUnchangedFirst(const Mesh& in, const TemplateRefinement& r) {
  ASSERT_EQ(r.cell_parent.size(), static_cast<size_t>(r.mesh.ncells()));
  ASSERT_EQ(r.facet_on_parent.size(), static_cast<size_t>(6 * r.mesh.ncells()));
  ASSERT_EQ(r.node_parent.size(), static_cast<size_t>(r.mesh.nverts()));
  for (Id v = 0; v < r.mesh.nverts(); ++v) EXPECT_EQ(r.node_parent[v], v < in.nverts() ? v : kNone);
  EXPECT_TRUE(std::equal(in.coords.begin(), in.coords.end(), r.mesh.coords.begin()));
  std::vector<int> children(in.ncells(), 0);
  for (Id p : r.cell_parent) ++children[p];
  Id out = 0, prev = kNone;
  for (Id c = 0; c < in.ncells(); ++c) {
    if (children[c] != 1) continue;
    ASSERT_EQ(r.cell_parent[out], c);
    EXPECT_GT(c, prev);
    prev = c;
    EXPECT_TRUE(std::equal(in.cell(c), in.cell(c) + 8, r.mesh.cell(out)));
    EXPECT_EQ(r.mesh.cell_blocks[out], in.cell_blocks[c]);
    for (int f = 0; f < 6; ++f) EXPECT_EQ(r.facet_on_parent[6 * out + f], f);
    ++out;
  }
  EXPECT_EQ(r.cells_refined + r.cells_templated, in.ncells() - out);
}

// A 2 x 2 x 2 grid of unit cubes, one cube refined: its face neighbours take the face template, its edge
// neighbours the edge template, the opposite cube the corner template. Each refined cube in turn gives
// every template in several orientations.
TEST(RefineHexTest, EachTemplateAloneOnAUnitCube) {
  const Mesh grid = StructuredHexGrid(2, 2, 2).value();
  std::map<int, double> min_quality;  // children per template -> min scaled Jacobian
  for (Id refined = 0; refined < 8; ++refined) {
    SCOPED_TRACE(refined);
    const std::vector<Id> cells = {refined};
    const absl::StatusOr<TemplateRefinement> r = RefineHexCells(grid, cells);
    ASSERT_TRUE(r.ok()) << r.status();
    EXPECT_EQ(r->cells_refined, 1);
    EXPECT_EQ(r->cells_templated, 7);
    EXPECT_EQ(r->mesh.ncells(), 27 + 3 * 22 + 3 * 11 + 4);
    ExpectUnchangedFirst(grid, *r);
    std::vector<uint8_t> region(8, 0);
    region[refined] = 1;
    EXPECT_TRUE(MeetsCoarsenGuarantees(grid, r->mesh, region));
    for (Id parent = 0; parent < 8; ++parent) {
      SCOPED_TRACE(parent);
      // Shared corners with the refined cube: 8 (itself), 4 (face), 2 (edge), 1 (corner).
      int shared = 0;
      for (int a = 0; a < 8; ++a) {
        for (int b = 0; b < 8; ++b) shared += grid.cell(parent)[a] == grid.cell(refined)[b] ? 1 : 0;
      }
      const std::map<int, int> expected = {{8, 27}, {4, 22}, {2, 11}, {1, 4}};
      std::vector<Id> children;
      const Mesh sub = ChildrenOf(*r, parent, &children);
      ASSERT_EQ(sub.ncells(), expected.at(shared));
      // Valid with every interior face shared by two children in opposite orders (CheckValid), the volume
      // of the cube, and the boundary faces exactly the faces the provenance puts on a parent facet,
      // tiling each of the six unit faces.
      ASSERT_TRUE(CheckValid(sub).ok()) << CheckValid(sub);
      EXPECT_NEAR(testing::Measure(sub), 1.0, 1e-12);
      const std::vector<Id> adj = BuildFacetAdjacency(sub).value();
      std::array<double, 6> area{};
      for (Id f = 0; f < static_cast<Id>(adj.size()); ++f) {
        const int8_t on = r->facet_on_parent[6 * children[f / 6] + f % 6];
        if (adj[f] != kNone) {
          EXPECT_EQ(on, -1) << "interior child facet " << f << " said to lie on a parent facet";
          continue;
        }
        ASSERT_GE(on, 0) << "boundary child facet " << f << " on no parent facet";
        Id fv[4];
        FacetVerts(sub, f, fv);
        area[on] += QuadArea(sub, fv);
      }
      for (double a : area) EXPECT_NEAR(a, 1.0, 1e-12);
      const double q = MinQuality(r->mesh, children);
      auto [it, inserted] = min_quality.try_emplace(sub.ncells(), q);
      it->second = std::min(it->second, q);
    }
  }
  for (const auto& [n, q] : min_quality) std::printf("template of %d hexes: min scaled Jacobian %.3f\n", n, q);
  // Measured: 4 hexes 0.577, 11 hexes 0.485, 22 hexes 0.462, 27 hexes 1.
  EXPECT_GE(min_quality.at(4), 0.53);
  EXPECT_GE(min_quality.at(11), 0.44);
  EXPECT_GE(min_quality.at(22), 0.42);
  EXPECT_NEAR(min_quality.at(27), 1.0, 1e-12);
}

// The figure: a central box of 8^3 cells in a 24^3 grid. The box's cells are refined 27-fold,
// the layer around it takes the transition templates, nothing beyond changes.
TEST(RefineHexTest, CentralBoxIn24Grid) {
  const Mesh grid = StructuredHexGrid(24, 24, 24).value();
  std::vector<uint8_t> region;
  const std::vector<Id> cells = CellsInCube(grid, 8, 16, &region);
  ASSERT_EQ(cells.size(), 512u);
  const absl::StatusOr<TemplateRefinement> r = RefineHexCells(grid, cells);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_EQ(r->cells_refined, 512);
  EXPECT_EQ(r->cells_templated, 10 * 10 * 10 - 512);
  ExpectUnchangedFirst(grid, *r);
  EXPECT_TRUE(MeetsCoarsenGuarantees(grid, r->mesh, region));
  Id in_box = 0;
  for (Id c = 0; c < r->mesh.ncells(); ++c) in_box += InBox(Centroid(r->mesh, c), 8, 16) ? 1 : 0;
  const double x = static_cast<double>(in_box) / 512;
  const QualitySummary q = Summarize(ScaledJacobians(r->mesh));
  std::printf("24^3 box: %d -> %d cells, region x %.2f, min scaled Jacobian %.3f\n", grid.ncells(),
              r->mesh.ncells(), x, q.min);
  EXPECT_GE(x, 7.0);
  EXPECT_DOUBLE_EQ(x, 27.0);
  // Measured 0.462, the face template's (the target is 0.2).
  EXPECT_GE(q.min, 0.42);
}

// Levels: the box refined again (the 27-fold children inside it) nests, with the second transition inside
// the first level's fine cells; the first level's templates stay as they were.
TEST(RefineHexTest, SecondLevelOnTheSameBox) {
  Mesh mesh = StructuredHexGrid(9, 9, 9).value();
  const std::array<Id, 2> marked_per_level = {27, 27 * 27};
  for (int level = 0; level < 2; ++level) {
    SCOPED_TRACE(level);
    std::vector<uint8_t> region;
    const std::vector<Id> cells = CellsInCube(mesh, 3, 6, &region);
    ASSERT_EQ(static_cast<Id>(cells.size()), marked_per_level[level]);
    const absl::StatusOr<TemplateRefinement> r = RefineHexCells(mesh, cells);
    ASSERT_TRUE(r.ok()) << r.status();
    EXPECT_EQ(r->cells_refined, marked_per_level[level]);
    ExpectUnchangedFirst(mesh, *r);
    EXPECT_TRUE(MeetsCoarsenGuarantees(mesh, r->mesh, region));
    const QualitySummary q = Summarize(ScaledJacobians(r->mesh));
    std::printf("9^3 box, level %d: %d -> %d cells, min scaled Jacobian %.3f\n", level + 1, mesh.ncells(),
                r->mesh.ncells(), q.min);
    // Measured 0.462 at both levels.
    EXPECT_GE(q.min, 0.42);
    mesh = r->mesh;
  }
}

// A round cell list (a staircase: cells whose marks are two diagonal corners, three corners of a face...)
// needs the closure: the result is valid and conforming, and the closure is deterministic.
TEST(RefineHexTest, RoundRegionIsClosed) {
  const Mesh grid = StructuredHexGrid(12, 12, 12).value();
  std::vector<Id> cells;
  std::vector<uint8_t> region(grid.ncells(), 0);
  for (Id c = 0; c < grid.ncells(); ++c) {
    const std::array<double, 3> x = Centroid(grid, c);
    if (std::hypot(x[0] - 6, x[1] - 6, x[2] - 6) < 3.6) cells.push_back(c);
  }
  const absl::StatusOr<TemplateRefinement> r = RefineHexCells(grid, cells);
  ASSERT_TRUE(r.ok()) << r.status();
  ExpectUnchangedFirst(grid, *r);
  // Every changed input cell is in `region` for the locality check: cells beyond the closure are the
  // unchanged ones ExpectUnchangedFirst looked at.
  std::vector<int> children(grid.ncells(), 0);
  for (Id p : r->cell_parent) ++children[p];
  for (Id c = 0; c < grid.ncells(); ++c) region[c] = children[c] > 1 ? 1 : 0;
  EXPECT_TRUE(MeetsCoarsenGuarantees(grid, r->mesh, region));
  const QualitySummary q = Summarize(ScaledJacobians(r->mesh));
  std::printf("12^3 ball of %zu cells: %d refined, %d templated, %d -> %d cells, min scaled Jacobian %.3f\n",
              cells.size(), r->cells_refined, r->cells_templated, grid.ncells(), r->mesh.ncells(), q.min);
  // Measured: the closure fills the ball's 8^3 bounding box (a staircase has concave patterns no template
  // takes), min 0.462.
  EXPECT_EQ(r->cells_refined, 512);
  EXPECT_GE(q.min, 0.42);
  const absl::StatusOr<TemplateRefinement> again = RefineHexCells(grid, cells);
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(again->mesh, r->mesh);
  EXPECT_EQ(again->facet_on_parent, r->facet_on_parent);
}

// An extruded L-bracket with a bolt hole (raw blossom quads, four layers), a box through one arm.
TEST(RefineHexTest, ExtrudedGmshPart) {
  const char kGeo[] =
      "Mesh.Algorithm = 6;\nMesh.RecombineAll = 1;\nMesh.SubdivisionAlgorithm = 0;\n"
      "Mesh.CharacteristicLengthMax = 0.15;\n"
      "Point(1) = {0, 0, 0}; Point(2) = {3, 0, 0}; Point(3) = {3, 1.2, 0}; Point(4) = {1.2, 1.2, 0};\n"
      "Point(5) = {1.2, 3, 0}; Point(6) = {0, 3, 0};\n"
      "Point(7) = {0.6, 2.4, 0}; Point(8) = {0.85, 2.4, 0}; Point(9) = {0.6, 2.65, 0};\n"
      "Point(10) = {0.35, 2.4, 0}; Point(11) = {0.6, 2.15, 0};\n"
      "Line(1) = {1, 2}; Line(2) = {2, 3}; Line(3) = {3, 4}; Line(4) = {4, 5}; Line(5) = {5, 6};\n"
      "Line(6) = {6, 1}; Circle(7) = {8, 7, 9}; Circle(8) = {9, 7, 10}; Circle(9) = {10, 7, 11};\n"
      "Circle(10) = {11, 7, 8};\n"
      "Curve Loop(1) = {1, 2, 3, 4, 5, 6}; Curve Loop(2) = {7, 8, 9, 10}; Plane Surface(1) = {1, 2};\n"
      "out[] = Extrude {0, 0, 0.6} { Surface{1}; Layers{4}; Recombine; };\n"
      "Physical Volume(1) = {out[1]};\n";
  const absl::StatusOr<Mesh> mesh = testing::MeshWithGmsh("refine_hex_lbracket", kGeo, 3);
  ASSERT_TRUE(mesh.ok()) << mesh.status();
  auto in_box = [](const std::array<double, 3>& x) {
    return x[0] > 0.2 && x[0] < 1.0 && x[1] > 1.0 && x[1] < 2.8 && x[2] < 0.3;
  };
  std::vector<Id> cells;
  for (Id c = 0; c < mesh->ncells(); ++c) {
    const std::array<double, 3> x = Centroid(*mesh, c);
    if (in_box(x)) {
      cells.push_back(c);
    }
  }
  ASSERT_GT(cells.size(), 50u);
  const absl::StatusOr<TemplateRefinement> r = RefineHexCells(*mesh, cells);
  ASSERT_TRUE(r.ok()) << r.status();
  ExpectUnchangedFirst(*mesh, *r);
  std::vector<int> children(mesh->ncells(), 0);
  for (Id p : r->cell_parent) ++children[p];
  std::vector<uint8_t> changed(mesh->ncells(), 0);
  for (Id c = 0; c < mesh->ncells(); ++c) changed[c] = children[c] > 1 ? 1 : 0;
  EXPECT_TRUE(MeetsCoarsenGuarantees(*mesh, r->mesh, changed));
  const std::vector<double> q_in = ScaledJacobians(*mesh), q_out = ScaledJacobians(r->mesh);
  double in_min = 1;
  for (Id c : cells) in_min = std::min(in_min, q_in[c]);
  const QualitySummary q = Summarize(q_out);
  Id out_in_box = 0;
  for (Id c = 0; c < r->mesh.ncells(); ++c) out_in_box += in_box(Centroid(r->mesh, c)) ? 1 : 0;
  const double x = static_cast<double>(out_in_box) / static_cast<double>(cells.size());
  std::printf("extruded L-bracket: %zu marked, %d refined, %d templated, %d -> %d cells, region x %.2f, "
              "min scaled Jacobian %.3f (input region min %.3f)\n",
              cells.size(), r->cells_refined, r->cells_templated, mesh->ncells(), r->mesh.ncells(), x, q.min, in_min);
  EXPECT_GE(x, 7.0);
  // Measured 0.249 (a face template on a skewed blossom hex), the target 0.2.
  EXPECT_GE(q.min, 0.2);
}

// A unit cube beside a valid but skewed hex (its far face moved and twisted): the face template's second
// layer folds over in it. The error names the skewed hex.
TEST(RefineHexTest, DistortedNeighbourIsReported) {
  Mesh mesh = StructuredHexGrid(2, 1, 1).value();
  const std::array<std::pair<Id, std::array<double, 3>>, 4> moved = {
      {{2, {2, 0.2, 0.4}}, {5, {1.7, 1.7, 0.5}}, {8, {1.8, 0.5, 0.9}}, {11, {2.3, 0.9, 0.7}}}};
  for (const auto& [v, x] : moved) std::copy(x.begin(), x.end(), &mesh.coords[3 * v]);
  ASSERT_TRUE(CheckValid(mesh).ok());
  const std::vector<Id> cells = {0};
  const absl::StatusOr<TemplateRefinement> r = RefineHexCells(mesh, cells);
  EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(r.status().message().find("cell 1 "), std::string::npos) << r.status();
}

TEST(RefineHexTest, BadInput) {
  const Mesh grid = StructuredHexGrid(2, 2, 2).value();
  const std::vector<Id> out_of_range = {8};
  EXPECT_EQ(RefineHexCells(grid, out_of_range).status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(RefineHexCells(StructuredQuadGrid(2, 2).value(), {}).status().code(),
            absl::StatusCode::kInvalidArgument);
  // Nothing to refine: the mesh back as it was.
  const absl::StatusOr<TemplateRefinement> none = RefineHexCells(grid, {});
  ASSERT_TRUE(none.ok());
  EXPECT_EQ(none->mesh, grid);
}

}  // namespace
}  // namespace meshadapt::core
