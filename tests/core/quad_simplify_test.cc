// SPDX-License-Identifier: Apache-2.0
// Local quad simplification (core/quad_simplify.h) and the driver's choice between it and the dual pass, on
// meshes as users have them: gmsh meshes built inside the test (raw blossom quads, quasi-structured quads),
// regions inside, cutting holes and touching the boundary.
#include "core/quad_simplify.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <utility>
#include <cstdio>
#include <random>

#include "core/adjacency.h"
#include "core/coarsen.h"
#include "core/quality.h"
#include "core/size_field.h"
#include "core/validate.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "tests/testing/coarsen_checks.h"
#include "tests/testing/gmsh_meshes.h"
#include "tests/testing/mesh_builders.h"
#include "tests/testing/status_matchers.h"

namespace meshadapt::core {
namespace {

using ::meshadapt::testing::CoarsenIn;
using ::meshadapt::testing::Disc;
using ::meshadapt::testing::Drop;
using ::meshadapt::testing::MeetsCoarsenGuarantees;
using ::meshadapt::testing::QuadBox;
using ::meshadapt::testing::Selected;

struct Case {
  const char* name;
  const Mesh& (*mesh)();
  Region region;
  double one_level, two_levels;  // measured drop less at most 5 points
};

void PrintTo(const Case& c, std::ostream* os) { *os << c.name; }

void Report(const char* name, int levels, const CoarsenResult& r) {
  std::string methods;
  for (const std::string& m : r.diagnostics.level_methods) methods += m + " ";
  std::printf("%s levels=%d: %lld -> %lld (%.1f%%) min SJ %.3f methods %s ms %.0f\n", name, levels,
              static_cast<long long>(r.diagnostics.region_cells_before),
              static_cast<long long>(r.diagnostics.region_cells_after), 100 * Drop(r.diagnostics),
              r.diagnostics.min_scaled_jacobian_after, methods.c_str(), r.diagnostics.total_ms);
  for (const std::string& n : r.diagnostics.notes) std::printf("  %s\n", n.c_str());
  for (const StageTime& t : r.diagnostics.timing) std::printf("  %s %.1f ms", t.stage.c_str(), t.ms);
  std::printf("\n");
}

class QuadSimplifyFigures : public ::testing::TestWithParam<Case> {};

TEST_P(QuadSimplifyFigures, OneAndTwoLevels) {
  const Case& c = GetParam();
  const Mesh& mesh = c.mesh();
  for (int levels : {1, 2}) {
    SCOPED_TRACE(levels);
    const CoarsenResult r = CoarsenIn(mesh, c.region, levels);
    Report(c.name, levels, r);
    EXPECT_TRUE(MeetsCoarsenGuarantees(mesh, r.mesh, Selected(mesh, c.region)));
    EXPECT_GE(r.diagnostics.min_scaled_jacobian_after, 0.3);
    EXPECT_GE(Drop(r.diagnostics), levels == 1 ? c.one_level : c.two_levels)
        << r.diagnostics.region_cells_before << " -> " << r.diagnostics.region_cells_after;
    // The choice is never worse than the dual pass alone, and local simplification wins on these meshes.
    const CoarsenResult dual = CoarsenIn(mesh, c.region, levels, CoarsenOptions::QuadMethod::kDual);
    Report(c.name, levels, dual);
    EXPECT_LT(r.diagnostics.region_cells_after, dual.diagnostics.region_cells_after);
    ASSERT_FALSE(r.diagnostics.level_methods.empty());
    EXPECT_EQ(r.diagnostics.level_methods[0], "local");
  }
}

INSTANTIATE_TEST_SUITE_P(
    GmshMeshes, QuadSimplifyFigures,
    // Measured (one level / two): 73.5% / 86.4%, 72.0% / 84.6%, 71.7% / 83.0%, 74.9% / 92.1% (boundary
    // nodes of smooth parts merging; 72.6% / 85.6%, 72.7% / 84.1%, 70.5% / 80.3%, 74.0% / 84.8% before).
    ::testing::Values(
        Case{"raw_plate_interior", testing::GmshRawPlateWithHole, QuadBox(2.2, 0.3, 3.7, 1.7), 0.68, 0.82},
        Case{"quasi_structured_24x32", testing::GmshQuasiStructuredPlate, QuadBox(2.2, 0.2, 3.4, 1.8), 0.68, 0.80},
        Case{"perforated_box_cutting_holes", testing::GmshRawPerforatedPlate, QuadBox(0.5, 0.3, 2.4, 1.7), 0.66, 0.78},
        Case{"l_bracket_arm_touching_boundary", testing::GmshRawLBracket, QuadBox(1.6, 0.0, 3.0, 1.2), 0.70, 0.87}),
    [](const ::testing::TestParamInfo<Case>& info) { return std::string(info.param.name); });


// Boundary nodes of `mesh` (nodes of facets without a neighbour) with f(x, y), and the number of
// boundary edges both of whose nodes pass f.
std::pair<int64_t, int64_t> BoundaryIn(const Mesh& mesh, const std::function<bool(double, double)>& f) {
  const std::vector<Id> facet2opp = BuildFacetAdjacency(mesh).value();
  std::vector<uint8_t> on(mesh.nverts(), 0);
  int64_t edges = 0;
  for (Id e = 0; e < static_cast<Id>(facet2opp.size()); ++e) {
    if (facet2opp[e] != kNone) continue;
    Id fv[2];
    FacetVerts(mesh, e, fv);
    bool both = true;
    for (Id v : fv) {
      const bool in = f(mesh.coords[3 * static_cast<int64_t>(v)], mesh.coords[3 * static_cast<int64_t>(v) + 1]);
      on[v] |= in;
      both = both && in;
    }
    edges += both;
  }
  return {std::count(on.begin(), on.end(), 1), edges};
}

// With the boundary model, local simplification merges boundary nodes of smooth parts too: a box along
// the bottom of a grid coarsens its bottom edges (all 16 were kept before), within the guarantees; every
// bottom node stays on y = 0 (MeetsCoarsenGuarantees: on the straight input part to 1e-9).
TEST(QuadSimplifyBoundaryTest, BoxAlongTheBottomOfAGrid) {
  const Mesh mesh = testing::QuadGrid(32, 32);
  const Region box = QuadBox(8, -1, 24, 8);
  const auto bottom = [](double x, double y) { return y == 0 && x >= 8 && x <= 24; };
  for (int levels : {1, 2}) {
    SCOPED_TRACE(levels);
    const CoarsenResult r = CoarsenIn(mesh, box, levels, CoarsenOptions::QuadMethod::kLocal);
    Report("grid_bottom_box", levels, r);
    EXPECT_TRUE(MeetsCoarsenGuarantees(mesh, r.mesh, Selected(mesh, box)));
    EXPECT_GE(r.diagnostics.min_scaled_jacobian_after, 0.3);
    const auto [nodes_before, edges_before] = BoundaryIn(mesh, bottom);
    const auto [nodes_after, edges_after] = BoundaryIn(r.mesh, bottom);
    std::printf("bottom edges in the box: %lld -> %lld (nodes %lld -> %lld)\n", static_cast<long long>(edges_before),
                static_cast<long long>(edges_after), static_cast<long long>(nodes_before),
                static_cast<long long>(nodes_after));
    // Measured: 16 -> 8 and 16 -> 6 bottom edges, -64.8% and -71.1% of the region's cells.
    EXPECT_EQ(edges_before, 16);
    EXPECT_LE(edges_after, levels == 1 ? 8 : 6);
    EXPECT_GE(Drop(r.diagnostics), levels == 1 ? 0.60 : 0.67);
  }
}

// Region cells x in [x0, x1), y in [y0, y1) of an n x n grid, and the locks the driver gives: nodes of
// no region cell.
void GridBoxRoles(const Mesh& mesh, Id n, Id x0, Id x1, Id y0, Id y1, std::vector<CellRole>* roles,
                  std::vector<uint8_t>* locked) {
  roles->assign(mesh.ncells(), CellRole::kOutside);
  locked->assign(mesh.nverts(), 1);
  for (Id c = 0; c < mesh.ncells(); ++c) {
    const Id x = c % n, y = c / n;
    if (x < x0 || x >= x1 || y < y0 || y >= y1) continue;
    (*roles)[c] = CellRole::kRegion;
    for (int i = 0; i < 4; ++i) (*locked)[mesh.cell(c)[i]] = 0;
  }
}

// One engine run; it must change the mesh and leave it valid.
PassResult SimplifyChecked(const Mesh& mesh, const std::vector<CellRole>& roles, const std::vector<uint8_t>& locked,
                           const QuadSimplifyOptions& options) {
  CoarsenDiagnostics diag;
  PassResult r = RunQuadSimplify(mesh, roles, locked, options, &diag);
  EXPECT_TRUE(r.changed);
  EXPECT_OK(CheckValid(r.mesh));
  return r;
}

// The engine alone on the same box: without a model every boundary node stays; with one, bottom nodes merge
// and every surviving bottom node stays on y = 0.
TEST(QuadSimplifyBoundaryTest, EngineKeepsBoundaryNodesWithoutAModel) {
  const Mesh mesh = testing::QuadGrid(32, 32);
  std::vector<CellRole> roles;
  std::vector<uint8_t> locked;
  GridBoxRoles(mesh, 32, 8, 24, 0, 8, &roles, &locked);
  const BoundaryModel model = BoundaryModel::Build(mesh).value();
  const auto bottom = [](double, double y) { return y == 0; };
  for (const BoundaryModel* m : {static_cast<const BoundaryModel*>(nullptr), &model}) {
    SCOPED_TRACE(m != nullptr);
    QuadSimplifyOptions options;
    options.boundary = m;
    const PassResult r = SimplifyChecked(mesh, roles, locked, options);
    const int64_t edges = BoundaryIn(r.mesh, bottom).second;
    std::printf("engine, model %d: bottom edges 32 -> %lld\n", m != nullptr, static_cast<long long>(edges));
    if (m == nullptr) {
      EXPECT_EQ(edges, 32);
    } else {
      EXPECT_LE(edges, 24);  // measured 24
    }
    // Every output node that came from a bottom node is still on y = 0.
    for (Id v = 0; v < r.mesh.nverts(); ++v) {
      if (mesh.coords[3 * static_cast<int64_t>(r.vert2input[v]) + 1] == 0) {
        EXPECT_EQ(r.mesh.coords[3 * v + 1], 0);
      }
    }
  }
}

// The engine alone: the PassResult contract the driver relies on (maps, roles, untouched cells), the
// removal aim and determinism, on a perturbed grid with an interior region.
TEST(QuadSimplifyTest, PassResultContract) {
  const Mesh mesh = testing::Perturb(testing::QuadGrid(24, 24), 0.2, 3);
  std::vector<CellRole> roles;
  std::vector<uint8_t> locked;
  GridBoxRoles(mesh, 24, 4, 20, 4, 20, &roles, &locked);
  // Measured: 128 and 176 of the 256 region cells removed (the aim, then short of it by the size cap).
  for (const auto& [fraction, at_least] : {std::pair{0.5, 116}, std::pair{0.75, 163}}) {
    SCOPED_TRACE(fraction);
    QuadSimplifyOptions options;
    options.remove_fraction = fraction;
    const PassResult r = SimplifyChecked(mesh, roles, locked, options);
    ASSERT_TRUE(r.changed);
    const int64_t removed = mesh.ncells() - r.mesh.ncells();
    EXPECT_GE(removed, at_least);
    std::printf("remove_fraction %.2f: %lld of 256 removed\n", fraction, static_cast<long long>(removed));
    EXPECT_LE(removed, static_cast<int64_t>(fraction * 256) + 4) << removed;
    EXPECT_EQ(static_cast<int>(r.pair_nodes.size()), r.pairs);
    ASSERT_EQ(r.cell_roles.size(), static_cast<size_t>(r.mesh.ncells()));
    ASSERT_EQ(r.cell2input.size(), static_cast<size_t>(r.mesh.ncells()));
    ASSERT_EQ(r.vert2input.size(), static_cast<size_t>(r.mesh.nverts()));
    ASSERT_EQ(r.input2output.size(), static_cast<size_t>(mesh.nverts()));
    // Outside cells keep their nodes (through input2output) and coordinates; locked nodes never move.
    for (Id c = 0; c < r.mesh.ncells(); ++c) {
      const Id in = r.cell2input[c];
      EXPECT_EQ(r.cell_roles[c], roles[in]);
      if (roles[in] != CellRole::kOutside) continue;
      for (int i = 0; i < 4; ++i) EXPECT_EQ(r.input2output[mesh.cell(in)[i]], r.mesh.cell(c)[i]);
    }
    for (Id v = 0; v < r.mesh.nverts(); ++v) {
      const Id in = r.vert2input[v];
      ASSERT_NE(in, kNone);
      EXPECT_EQ(r.input2output[in], v);
      if (!locked[in]) continue;
      EXPECT_TRUE(r.vert_locked[v]);
      for (int k = 0; k < 3; ++k) EXPECT_EQ(r.mesh.coords[3 * v + k], mesh.coords[3 * in + k]);
    }
    CoarsenDiagnostics diag;
    const PassResult again = RunQuadSimplify(mesh, roles, locked, options, &diag);
    EXPECT_EQ(again.mesh, r.mesh);
  }
}

// Random boxes and discs on one raw mesh, one or two levels: every guarantee, never more cells.
TEST(QuadSimplifyPropertyTest, RandomBoxesAndDiscsOnARawMesh) {
  const Mesh& mesh = testing::GmshRawPlateWithHole();
  std::mt19937 rng(2026);
  std::uniform_real_distribution<double> ux(-0.2, 4.2), uy(-0.2, 2.2), ur(0.2, 0.9);
  for (int trial = 0; trial < 6; ++trial) {
    Region region;
    if (trial % 2 == 0) {
      double x0 = ux(rng), x1 = ux(rng), y0 = uy(rng), y1 = uy(rng);
      if (x0 > x1) std::swap(x0, x1);
      if (y0 > y1) std::swap(y0, y1);
      region = QuadBox(x0, y0, x1, y1);
    } else {
      const double x = ux(rng), y = uy(rng);
      region = Disc(x, y, ur(rng));
    }
    SCOPED_TRACE(::testing::PrintToString(std::make_tuple(trial, region.lo[0], region.lo[1], region.hi[0], region.hi[1],
                                                          region.centre[0], region.centre[1], region.radius)));
    const CoarsenResult r = CoarsenIn(mesh, region, 1 + trial % 2);
    EXPECT_TRUE(MeetsCoarsenGuarantees(mesh, r.mesh, Selected(mesh, region)));
    EXPECT_LE(r.diagnostics.region_cells_after, r.diagnostics.region_cells_before);
    EXPECT_GE(r.diagnostics.min_scaled_jacobian_after, std::min(0.3, r.diagnostics.min_scaled_jacobian_before) - 1e-12);
  }
}

double BlockArea(const Mesh& mesh, int32_t block) {
  double area = 0;
  for (Id c = 0; c < mesh.ncells(); ++c) {
    if (mesh.cell_blocks[c] != block) continue;
    const Id* q = mesh.cell(c);
    auto x = [&](int i) { return mesh.coords[3 * q[i]]; };
    auto y = [&](int i) { return mesh.coords[3 * q[i] + 1]; };
    area += 0.5 * ((x(2) - x(0)) * (y(3) - y(1)) - (x(3) - x(1)) * (y(2) - y(0)));
  }
  return area;
}

// The total length of the edges between cells of different blocks.
double InterfaceLength(const Mesh& mesh) {
  const std::vector<Id> facet2opp = BuildFacetAdjacency(mesh).value();
  double length = 0;
  for (Id f = 0; f < static_cast<Id>(facet2opp.size()); ++f) {
    const Id o = facet2opp[f];
    if (o == kNone || o < f || mesh.cell_blocks[f / 4] == mesh.cell_blocks[o / 4]) continue;
    Id fv[2];
    FacetVerts(mesh, f, fv);
    const double* a = &mesh.coords[3 * static_cast<int64_t>(fv[0])];
    const double* b = &mesh.coords[3 * static_cast<int64_t>(fv[1])];
    length += std::hypot(b[0] - a[0], b[1] - a[1]);
  }
  return length;
}

// Cell lists with gaps (random cells of random discs) and a whole block beside another: every guarantee, the
// block interface kept (its length; each block's area within the hausd band), fewer cells.
TEST(QuadSimplifyPropertyTest, CellListsAndBlocksOnARawMesh) {
  Mesh mesh = testing::GmshRawPlateWithHole();
  testing::SplitBlocks(&mesh, 2.0, 1, 2);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> ux(0.0, 4.0), uy(0.0, 2.0), ur(0.3, 0.8), keep(0.0, 1.0);
  for (int trial = 0; trial < 4; ++trial) {
    Region region;
    if (trial < 3) {
      region.kind = Region::Kind::kCells;
      const double x = ux(rng), y = uy(rng), radius = ur(rng);
      for (Id c = 0; c < mesh.ncells(); ++c) {
        double cx = 0, cy = 0;
        for (int i = 0; i < 4; ++i) {
          cx += 0.25 * mesh.coords[3 * mesh.cell(c)[i]];
          cy += 0.25 * mesh.coords[3 * mesh.cell(c)[i] + 1];
        }
        if (std::hypot(cx - x, cy - y) < radius && keep(rng) < 0.9) region.cells.push_back(c);
      }
    } else {
      region.kind = Region::Kind::kBlocks;
      region.blocks = {2};
    }
    SCOPED_TRACE(trial);
    const CoarsenResult r = CoarsenIn(mesh, region, 1 + trial % 2);
    EXPECT_TRUE(MeetsCoarsenGuarantees(mesh, r.mesh, Selected(mesh, region)));
    EXPECT_LT(r.mesh.ncells(), mesh.ncells());
    EXPECT_GE(r.diagnostics.min_scaled_jacobian_after, std::min(0.3, r.diagnostics.min_scaled_jacobian_before) - 1e-12);
    // The block interface is kept (its length exactly), and each block keeps its area but for what its
    // curved boundary (the hole) moved within hausd.
    EXPECT_NEAR(InterfaceLength(r.mesh), InterfaceLength(mesh), 1e-9 * InterfaceLength(mesh));
    EXPECT_NEAR(BlockArea(r.mesh, 1), BlockArea(mesh, 1), 1e-3 * BlockArea(mesh, 1));
    EXPECT_NEAR(BlockArea(r.mesh, 2), BlockArea(mesh, 2), 1e-3 * BlockArea(mesh, 2));
  }
}

// Given targets (QuadSimplifyOptions::target_sizes), the engine collapses the cells below half their
// target area first and stops where they reach it: two halves of a grid box asking for 2 and 3 times the
// cell size end with most region cells within 2x of their target size (measured 80.1%: the cells along
// the box's locked border cannot grow), the half asking for more with fewer cells (152 | 89), none past 1.4
// times its target (measured 1.28).
TEST(QuadSimplifyTest, TargetSizesRankAndStop) {
  const Mesh mesh = testing::QuadGrid(32, 32);
  std::vector<CellRole> roles;
  std::vector<uint8_t> locked;
  GridBoxRoles(mesh, 32, 2, 30, 2, 30, &roles, &locked);
  QuadSimplifyOptions options;
  options.remove_fraction = 1.0;
  options.target_sizes.resize(mesh.ncells());
  for (Id c = 0; c < mesh.ncells(); ++c) options.target_sizes[c] = c % 32 < 16 ? 2.0 : 3.0;
  const PassResult r = SimplifyChecked(mesh, roles, locked, options);
  int64_t region = 0, within = 0, left = 0, right = 0;
  double worst = 0;  // the largest size / target (the growth check is per collapse; smoothing moves a little)
  for (Id c = 0; c < r.mesh.ncells(); ++c) {
    const Id in = r.cell2input[c];
    if (roles[in] == CellRole::kOutside) continue;
    const double t = options.target_sizes[in], size = CellSize(r.mesh, c);
    worst = std::max(worst, size / t);
    ++region;
    within += size / t >= 0.5 && size / t <= 2;
    (in % 32 < 16 ? left : right) += 1;
  }
  std::printf("[ figures ] targets 2 | 3 on a 28 x 28 box: %lld region cells (%lld | %lld), %.1f%% within 2x, "
              "largest size / target %.3f\n",
              static_cast<long long>(region), static_cast<long long>(left), static_cast<long long>(right),
              100.0 * static_cast<double>(within) / static_cast<double>(region), worst);
  EXPECT_GT(left, right);
  EXPECT_LE(worst, 1.4);
  EXPECT_GE(static_cast<double>(within) / static_cast<double>(region), 0.75);  // measured 80.1%
}

}  // namespace
}  // namespace meshadapt::core
