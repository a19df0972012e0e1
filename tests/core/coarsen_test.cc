// SPDX-License-Identifier: Apache-2.0
// Quad coarsening end to end: the figures the issue asks for and the guarantees on every result.
#include "core/coarsen.h"

#include <random>

#include "core/adjacency.h"
#include "core/boundary_model.h"
#include "core/io/mesh_file.h"
#include "core/provenance.h"
#include "core/quad_pass.h"
#include "core/quality.h"
#include "core/region.h"
#include "core/validate.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "tests/testing/coarsen_checks.h"
#include "tests/testing/mesh_builders.h"
#include "tests/testing/status_matchers.h"

namespace meshadapt::core {
namespace {

using ::meshadapt::testing::CoarsenIn;
using ::meshadapt::testing::Drop;
using ::meshadapt::testing::MeetsCoarsenGuarantees;
using ::meshadapt::testing::Selected;
using ::meshadapt::testing::StatusIs;

constexpr auto Box = ::meshadapt::testing::QuadBox;

Mesh ReadData(const std::string& name) {
  return io::ReadMeshFile(std::string(MESHADAPT_TEST_DATA) + "/coarsen/" + name).value().mesh;
}

TEST(CoarsenTest, Grid64CentralBoxOneLevel) {
  const Mesh mesh = testing::QuadGrid(64, 64);
  const Region region = Box(16, 16, 48, 48);
  const CoarsenResult r = CoarsenIn(mesh, region);
  EXPECT_EQ(r.diagnostics.region_cells_before, 32 * 32);
  // Measured -73.0%: local simplification beats the dual pass's -64% here (a small box: the dual pass's
  // transition ring is a large share of it); on the 1000 x 1000 grid's bigger boxes the dual pass is kept.
  EXPECT_GE(Drop(r.diagnostics), 0.68) << r.diagnostics.region_cells_after;
  EXPECT_GE(r.diagnostics.min_scaled_jacobian_after, 0.3);
  EXPECT_TRUE(MeetsCoarsenGuarantees(mesh, r.mesh, Selected(mesh, region)));
  EXPECT_EQ(r.diagnostics.inverted_cells_after, 0);
  EXPECT_TRUE(r.diagnostics.conforming_after);
}

TEST(CoarsenTest, Grid64CentralBoxTwoLevels) {
  const Mesh mesh = testing::QuadGrid(64, 64);
  const Region region = Box(16, 16, 48, 48);
  const CoarsenResult r = CoarsenIn(mesh, region, 2);
  EXPECT_GE(Drop(r.diagnostics), 0.79) << r.diagnostics.region_cells_after;  // measured -83.6%
  EXPECT_GE(r.diagnostics.min_scaled_jacobian_after, 0.3);
  EXPECT_TRUE(MeetsCoarsenGuarantees(mesh, r.mesh, Selected(mesh, region)));
}

// ChangedCells (cell data `coarsened`): every cell of the box is new, every cell more than the transition
// layer away from it is its input cell, and the unchanged cells are exactly the ones kept bit for bit.
TEST(CoarsenTest, ChangedCellsMarkTheCoarsenedPart) {
  const Mesh mesh = testing::QuadGrid(64, 64);
  const CoarsenResult r = CoarsenIn(mesh, Box(16, 16, 48, 48), 2);
  const std::vector<uint8_t> changed = ChangedCells(mesh, r.mesh, r.old_verts2new_verts, r.new_cells2old_cells);
  ASSERT_EQ(changed.size(), static_cast<size_t>(r.mesh.ncells()));
  int64_t inside = 0, far = 0, unchanged = 0;
  for (Id c = 0; c < r.mesh.ncells(); ++c) {
    double x = 0, y = 0;
    for (int i = 0; i < 4; ++i) {
      x += r.mesh.coords[3 * static_cast<int64_t>(r.mesh.cell(c)[i])] / 4;
      y += r.mesh.coords[3 * static_cast<int64_t>(r.mesh.cell(c)[i]) + 1] / 4;
    }
    const bool in_box = x > 16 && x < 48 && y > 16 && y < 48;
    const bool away = x < 10 || x > 54 || y < 10 || y > 54;
    if (in_box) {
      inside += changed[c] == 1;
      EXPECT_EQ(changed[c], 1) << "cell " << c << " at " << x << ", " << y;
    }
    if (away) {
      far += changed[c] == 0;
      EXPECT_EQ(changed[c], 0) << "cell " << c << " at " << x << ", " << y;
    }
    unchanged += changed[c] == 0;
  }
  EXPECT_GT(inside, 0);
  EXPECT_GE(far, 64 * 64 - 44 * 44);
  // Never more unchanged cells than the input had outside the region.
  EXPECT_LE(unchanged, 64 * 64 - 32 * 32);
}

TEST(CoarsenTest, RegionTouchingTheBoundary) {
  const Mesh mesh = testing::QuadGrid(32, 32);
  const Region region = Box(16, 0, 32, 16);
  const CoarsenResult r = CoarsenIn(mesh, region);
  EXPECT_LT(r.diagnostics.region_cells_after, r.diagnostics.region_cells_before);
  EXPECT_TRUE(MeetsCoarsenGuarantees(mesh, r.mesh, Selected(mesh, region)));
}

TEST(CoarsenTest, RegionAcrossTheWholeMesh) {
  const Mesh mesh = testing::QuadGrid(24, 24);
  const Region region = Box(-1, -1, 25, 25);
  const CoarsenResult r = CoarsenIn(mesh, region);
  EXPECT_LE(r.diagnostics.region_cells_after, r.diagnostics.region_cells_before);
  EXPECT_TRUE(MeetsCoarsenGuarantees(mesh, r.mesh, Selected(mesh, region)));
}

TEST(CoarsenTest, RegionCoveringABlockInterface) {
  Mesh mesh = testing::QuadGrid(48, 48);
  testing::SplitBlocks(&mesh, 24.0, 1, 2);
  const Region region = Box(8, 8, 40, 40);
  const CoarsenResult r = CoarsenIn(mesh, region);
  EXPECT_LT(r.diagnostics.region_cells_after, r.diagnostics.region_cells_before);
  EXPECT_TRUE(MeetsCoarsenGuarantees(mesh, r.mesh, Selected(mesh, region)));
  // The interface x = 24 is still a straight line of edges between the blocks: every cell lies on one side.
  for (Id c = 0; c < r.mesh.ncells(); ++c) {
    for (int i = 0; i < 4; ++i) {
      const double x = r.mesh.coords[3 * static_cast<int64_t>(r.mesh.cell(c)[i])];
      if (r.mesh.cell_blocks[c] == 1) {
        EXPECT_LE(x, 24.0 + 1e-12);
      } else {
        EXPECT_GE(x, 24.0 - 1e-12);
      }
    }
  }
}

TEST(CoarsenTest, ProvenanceMaps) {
  const Mesh mesh = testing::Perturb(testing::QuadGrid(32, 32), 0.2, 9);
  const Region region = Box(8, 8, 24, 24);
  const CoarsenResult r = CoarsenIn(mesh, region, 2);
  ASSERT_EQ(r.old_verts2new_verts.size(), static_cast<size_t>(mesh.nverts()));
  ASSERT_EQ(r.new_cells2old_cells.size(), static_cast<size_t>(r.mesh.ncells()));
  const std::vector<uint8_t> in_region = Selected(mesh, region);
  std::vector<uint8_t> region_node(mesh.nverts(), 0);
  for (Id c = 0; c < mesh.ncells(); ++c) {
    for (int i = 0; in_region[c] && i < 4; ++i) region_node[mesh.cell(c)[i]] = 1;
  }
  for (Id v = 0; v < mesh.nverts(); ++v) {
    const Id w = r.old_verts2new_verts[v];
    if (region_node[v]) continue;
    // Nodes of no region cell survive, unmoved.
    ASSERT_NE(w, kNone) << v;
    for (int k = 0; k < 3; ++k) ASSERT_EQ(r.mesh.coords[3 * w + k], mesh.coords[3 * v + k]) << v;
  }
  for (Id c = 0; c < r.mesh.ncells(); ++c) {
    const Id old = r.new_cells2old_cells[c];
    ASSERT_GE(old, 0);
    ASSERT_LT(old, mesh.ncells());
    EXPECT_EQ(r.mesh.cell_blocks[c], mesh.cell_blocks[old]);
  }
}

TEST(CoarsenTest, TooSmallRegionIsUnchangedWithANote) {
  const Mesh mesh = testing::QuadGrid(16, 16);
  const CoarsenResult r = CoarsenIn(mesh, Box(7, 7, 9, 9));
  EXPECT_EQ(r.mesh, mesh);
  EXPECT_FALSE(r.diagnostics.notes.empty());
  const CoarsenResult empty = CoarsenIn(mesh, Box(100, 100, 101, 101));
  EXPECT_EQ(empty.mesh, mesh);
  EXPECT_THAT(empty.diagnostics.notes, ::testing::Contains(::testing::HasSubstr("selects no cells")));
}

TEST(CoarsenTest, Errors) {
  CoarsenOptions options;
  options.region = Box(0, 0, 1, 1);
  options.levels = 0;
  EXPECT_THAT(Coarsen(testing::QuadGrid(4, 4), options), StatusIs(absl::StatusCode::kInvalidArgument, "levels"));
  options.levels = 1;
  Mesh bad = testing::QuadGrid(4, 4);
  bad.cell2verts[0] = 99;
  EXPECT_THAT(Coarsen(bad, options), StatusIs(absl::StatusCode::kInvalidArgument, "references node"));
  options.region = Box(8, 8, 24, 24);
  options.should_stop = [] { return true; };
  EXPECT_THAT(Coarsen(testing::QuadGrid(32, 32), options), StatusIs(absl::StatusCode::kCancelled, "cancelled"));
}

TEST(CoarsenTest, Deterministic) {
  const Mesh mesh = testing::Perturb(testing::QuadGrid(40, 40), 0.2, 3);
  const Region region = Box(8, 8, 32, 32);
  const CoarsenResult a = CoarsenIn(mesh, region, 2);
  const CoarsenResult b = CoarsenIn(mesh, region, 2);
  EXPECT_EQ(a.mesh, b.mesh);
}

TEST(CoarsenTest, BackedOutPairsLeaveTheMeshBitIdentical) {
  // Banning every pair of a pass is the same as backing each one out: the mesh must come back unchanged.
  const Mesh mesh = testing::QuadGrid(32, 32);
  std::vector<CellRole> roles(mesh.ncells(), CellRole::kOutside);
  const std::vector<uint8_t> mask = Selected(mesh, Box(8, 8, 24, 24));
  for (Id c = 0; c < mesh.ncells(); ++c) roles[c] = mask[c] ? CellRole::kRegion : CellRole::kOutside;
  CoarsenDiagnostics diag;
  const std::vector<uint8_t> locked(mesh.nverts(), 0);
  const PassResult first = RunQuadPass(mesh, roles, locked, {}, &diag);
  ASSERT_TRUE(first.changed);
  std::set<PairKey> all;
  for (const auto& [key, nodes] : first.pair_nodes) all.insert(key);
  const PassResult none = RunQuadPass(mesh, roles, locked, all, &diag);
  EXPECT_FALSE(none.changed);
  EXPECT_EQ(none.mesh, mesh);
}

// Unstructured gmsh meshes (tests/data/coarsen/*.geo).
TEST(CoarsenTest, PlateWithHoleInteriorRegion) {
  const Mesh mesh = ReadData("plate_hole.msh");
  const Region region = Box(2.2, 0.2, 3.8, 1.8);
  const CoarsenResult one = CoarsenIn(mesh, region, 1);
  EXPECT_TRUE(MeetsCoarsenGuarantees(mesh, one.mesh, Selected(mesh, region)));
  // Measured -72.8% and -83.4% (local simplification; the dual pass alone: -59% and -74%).
  EXPECT_GE(Drop(one.diagnostics), 0.68) << one.diagnostics.region_cells_before << " -> "
                                         << one.diagnostics.region_cells_after;
  const CoarsenResult two = CoarsenIn(mesh, region, 2);
  EXPECT_TRUE(MeetsCoarsenGuarantees(mesh, two.mesh, Selected(mesh, region)));
  EXPECT_GE(Drop(two.diagnostics), 0.79) << two.diagnostics.region_cells_before << " -> "
                                         << two.diagnostics.region_cells_after;
}

TEST(CoarsenTest, UnstructuredDiskInteriorRegion) {
  // No structured patch anywhere: gmsh's frontal-Delaunay quads on a disk; the box is 30 cells across.
  const Mesh mesh = ReadData("disk_hole.msh");
  const Region region = Box(-0.9, -0.9, 0.9, 0.9);
  for (int levels : {1, 2}) {
    const CoarsenResult r = CoarsenIn(mesh, region, levels);
    EXPECT_TRUE(MeetsCoarsenGuarantees(mesh, r.mesh, Selected(mesh, region)));
    // Measured -72.6% / -84.2% (local simplification; the dual pass alone: -53% / -68%).
    EXPECT_GE(Drop(r.diagnostics), levels == 1 ? 0.68 : 0.80)
        << r.diagnostics.region_cells_before << " -> " << r.diagnostics.region_cells_after;
    EXPECT_GT(r.diagnostics.min_scaled_jacobian_after, 0.3);
  }
}

TEST(CoarsenTest, PlateWithHoleRegionsThatCutTheHoleOrTouchTheBoundary) {
  const Mesh mesh = ReadData("plate_hole.msh");
  for (const Region& region : {Box(0.4, 0.4, 1.6, 1.6), Box(0.0, 0.0, 1.5, 1.0), Box(2.5, 0.0, 4.0, 2.0)}) {
    for (int levels : {1, 2}) {
      const CoarsenResult r = CoarsenIn(mesh, region, levels);
      EXPECT_TRUE(MeetsCoarsenGuarantees(mesh, r.mesh, Selected(mesh, region)));
      EXPECT_LE(r.diagnostics.region_cells_after, r.diagnostics.region_cells_before);
    }
  }
}

TEST(CoarsenTest, LBracket) {
  const Mesh mesh = ReadData("l_bracket.msh");
  for (const Region& region : {Box(1.3, 0.0, 3.0, 1.2), Box(0.0, 0.0, 1.2, 1.2), Box(0.0, 1.5, 1.2, 3.0)}) {
    const CoarsenResult r = CoarsenIn(mesh, region, 2);
    EXPECT_TRUE(MeetsCoarsenGuarantees(mesh, r.mesh, Selected(mesh, region)));
    EXPECT_LE(r.diagnostics.region_cells_after, r.diagnostics.region_cells_before);
  }
}

// Random boxes over mesh families, fixed seeds.
TEST(CoarsenPropertyTest, RandomBoxesKeepEveryGuarantee) {
  struct Family {
    const char* name;
    Mesh mesh;
  };
  Mesh blocks = testing::QuadGrid(30, 30);
  testing::SplitBlocks(&blocks, 13.0, 4, 9);
  const std::vector<Family> families = {{"grid", testing::QuadGrid(30, 30)},
                                        {"perturbed", testing::Perturb(testing::QuadGrid(30, 30), 0.2, 7)},
                                        {"permuted", testing::Permute(testing::QuadGrid(30, 30), 8)},
                                        {"blocks", blocks}};
  std::mt19937 rng(1234);
  std::uniform_real_distribution<double> u(-2.0, 32.0);
  for (const Family& f : families) {
    for (int trial = 0; trial < 6; ++trial) {
      double x0 = u(rng), x1 = u(rng), y0 = u(rng), y1 = u(rng);
      if (x0 > x1) std::swap(x0, x1);
      if (y0 > y1) std::swap(y0, y1);
      SCOPED_TRACE(::testing::PrintToString(std::make_tuple(f.name, x0, y0, x1, y1)));
      const Region region = Box(x0, y0, x1, y1);
      const CoarsenResult r = CoarsenIn(f.mesh, region, 1 + trial % 2);
      EXPECT_TRUE(MeetsCoarsenGuarantees(f.mesh, r.mesh, Selected(f.mesh, region)));
      EXPECT_LE(r.diagnostics.region_cells_after, r.diagnostics.region_cells_before);
    }
  }
}

// The driver reports from the cells a pass touched (the others are input cells, with the input's quality,
// measure and selection), and the CLI hands it the adjacency Validate built: the output and every figure
// must be exactly what the whole output mesh gives, and the same as without those shortcuts.
void ExpectReuseIsExact(const char* name, const Mesh& mesh, const Region& region, int levels) {
  SCOPED_TRACE(name);
  CoarsenOptions plain;
  plain.region = region;
  plain.levels = levels;
  const absl::StatusOr<CoarsenResult> a = Coarsen(mesh, plain);
  ASSERT_TRUE(a.ok()) << a.status();
  Mesh validated = mesh;
  ValidationReport report;
  report.keep_facet2opp = true;
  ASSERT_TRUE(Validate(&validated, &report).ok());
  ASSERT_EQ(report.facet2opp, BuildFacetAdjacency(mesh).value());
  CoarsenOptions reuse = plain;
  reuse.input_validated = true;
  reuse.boundary_model = std::make_shared<const BoundaryModel>(
      BoundaryModel::Build(mesh, {.feature_angle_deg = plain.feature_angle_deg}, &report.facet2opp).value());
  const absl::StatusOr<CoarsenResult> b = Coarsen(mesh, reuse);
  ASSERT_TRUE(b.ok()) << b.status();
  EXPECT_EQ(a->mesh.coords, b->mesh.coords);
  EXPECT_EQ(a->mesh.cell2verts, b->mesh.cell2verts);
  EXPECT_EQ(a->mesh.cell_blocks, b->mesh.cell_blocks);
  EXPECT_EQ(a->old_verts2new_verts, b->old_verts2new_verts);
  EXPECT_EQ(a->new_cells2old_cells, b->new_cells2old_cells);
  const CoarsenDiagnostics& d = a->diagnostics;
  EXPECT_LT(d.output_cells, d.input_cells);
  const QualitySummary q = Summarize(ScaledJacobians(a->mesh));
  EXPECT_EQ(d.min_scaled_jacobian_after, q.min);
  EXPECT_EQ(d.mean_scaled_jacobian_after, q.mean);
  EXPECT_EQ(d.inverted_cells_after, 0);
  EXPECT_EQ(d.boundary.measure_before, MeshMeasure(mesh));
  EXPECT_EQ(d.boundary.measure_after, MeshMeasure(a->mesh));
  const std::vector<uint8_t> in_region = SelectRegion(a->mesh, region).value();
  EXPECT_EQ(d.region_cells_after, std::count(in_region.begin(), in_region.end(), 1));
  EXPECT_EQ(d.region_cells_after, b->diagnostics.region_cells_after);
  EXPECT_EQ(d.transition_valence, b->diagnostics.transition_valence);
  EXPECT_EQ(d.boundary.max_deviation, b->diagnostics.boundary.max_deviation);
  EXPECT_TRUE(MeetsCoarsenGuarantees(mesh, a->mesh, Selected(mesh, region)));
}

TEST(CoarsenTest, ReportFromTouchedCellsIsExact) {
  Mesh quads = testing::QuadGrid(40, 30);
  testing::SplitBlocks(&quads, 20, 1, 2);
  // On the boundary and across the block interface.
  ExpectReuseIsExact("quads, two blocks", quads, Box(0, 8, 24, 22), 2);
  ExpectReuseIsExact("perturbed quads, disc", testing::Perturb(testing::QuadGrid(32, 32), 0.1, 7),
                     testing::Disc(16, 16, 9), 1);
  ExpectReuseIsExact("hexes, box on the boundary", testing::HexGrid(16, 16, 16),
                     testing::BoxRegion(0, 4, 4, 10, 12, 12), 1);
  ExpectReuseIsExact("hexes, ball, two levels", testing::HexGrid(14, 14, 14), testing::SphereRegion(7, 7, 7, 5), 2);
}

}  // namespace
}  // namespace meshadapt::core
