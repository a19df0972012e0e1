// SPDX-License-Identifier: Apache-2.0
// HEX8 coarsening: targets on grids, regions on the mesh boundary, unstructured gmsh meshes, properties.
#include <algorithm>
#include <cstdio>
#include <random>
#include <string>

#include "core/coarsen.h"
#include "core/io/mesh_file.h"
#include "core/region.h"
#include "gtest/gtest.h"
#include "tests/testing/coarsen_checks.h"
#include "tests/testing/gmsh_meshes.h"
#include "tests/testing/mesh_builders.h"
#include "tests/testing/status_matchers.h"

namespace meshadapt::core {
namespace {

using ::meshadapt::testing::CoarsenIn;
using ::meshadapt::testing::Drop;
using ::meshadapt::testing::MeetsCoarsenGuarantees;
using ::meshadapt::testing::Selected;

Region Box3(double x0, double y0, double z0, double x1, double y1, double z1) {
  Region r;
  r.lo = {x0, y0, z0};
  r.hi = {x1, y1, z1};
  return r;
}

Mesh ReadData(const std::string& name) {
  return io::ReadMeshFile(std::string(MESHADAPT_TEST_DATA) + "/coarsen/" + name).value().mesh;
}

// The issue's targets: 40^3 grid, central 20^3, one level: at least 70% fewer region cells (transition
// included) and min scaled Jacobian at least 0.2. Measured: -81.6%, 0.38 (each pass takes the direction
// with the most sheets, caps layout with a g = 0 pair at the far cap).
TEST(HexCoarsenTest, Grid40CentralBox) {
  const Mesh mesh = testing::HexGrid(40, 40, 40);
  const Region region = Box3(10, 10, 10, 30, 30, 30);
  const CoarsenResult r = CoarsenIn(mesh, region);
  EXPECT_EQ(r.diagnostics.region_cells_before, 8000);
  EXPECT_GE(Drop(r.diagnostics), 0.70) << r.diagnostics.region_cells_after;
  EXPECT_GE(r.diagnostics.min_scaled_jacobian_after, 0.2);
  EXPECT_EQ(r.diagnostics.passes_run, 3);
  EXPECT_TRUE(MeetsCoarsenGuarantees(mesh, r.mesh, Selected(mesh, region)));
}

// Two levels: the second runs on the survivors; the quality floor (0.2 here) backs out pairs that would
// leave worse cells. Measured -86.5%, min scaled Jacobian 0.21.
TEST(HexCoarsenTest, Grid40TwoLevels) {
  const Mesh mesh = testing::HexGrid(40, 40, 40);
  const Region region = Box3(10, 10, 10, 30, 30, 30);
  const CoarsenResult r = CoarsenIn(mesh, region, 2);
  EXPECT_GE(Drop(r.diagnostics), 0.82) << r.diagnostics.region_cells_after;
  EXPECT_GE(r.diagnostics.min_scaled_jacobian_after, 0.2);
  EXPECT_TRUE(MeetsCoarsenGuarantees(mesh, r.mesh, Selected(mesh, region)));
}

// 64^3 grid, central 40^3: at least 78% (measured -84.5%, min scaled Jacobian 0.33).
TEST(HexCoarsenTest, Grid64CentralBox) {
  const Mesh mesh = testing::HexGrid(64, 64, 64);
  const Region region = Box3(12, 12, 12, 52, 52, 52);
  const CoarsenResult r = CoarsenIn(mesh, region);
  EXPECT_EQ(r.diagnostics.region_cells_before, 64000);
  EXPECT_GE(Drop(r.diagnostics), 0.78) << r.diagnostics.region_cells_after;
  EXPECT_GE(r.diagnostics.min_scaled_jacobian_after, 0.2);
  EXPECT_TRUE(MeetsCoarsenGuarantees(mesh, r.mesh, Selected(mesh, region)));
}

// Regions on one face, along an edge and in a corner of the box: faces of the region on the mesh boundary
// get no pillow and the sheet next to them is a spacer. Measured -79% / -77% / -78%.
TEST(HexCoarsenTest, RegionsTouchingAFaceAnEdgeAndACorner) {
  const Mesh mesh = testing::HexGrid(24, 24, 24);
  for (const Region& region : {Box3(6, 6, 0, 18, 18, 12), Box3(0, 0, 6, 12, 12, 18), Box3(0, 0, 0, 12, 12, 12)}) {
    SCOPED_TRACE(::testing::PrintToString(region.lo) + " " + ::testing::PrintToString(region.hi));
    const CoarsenResult r = CoarsenIn(mesh, region);
    EXPECT_GE(Drop(r.diagnostics), 0.60) << r.diagnostics.region_cells_after;
    EXPECT_GE(r.diagnostics.min_scaled_jacobian_after, 0.2);
    EXPECT_TRUE(MeetsCoarsenGuarantees(mesh, r.mesh, Selected(mesh, region)));
  }
}

// A region through the whole thickness: its side sheets leave the pillow through two open rings, both
// ending on the mesh boundary. Measured -77%.
TEST(HexCoarsenTest, RegionThroughTheMesh) {
  const Mesh mesh = testing::HexGrid(24, 24, 12);
  const Region region = Box3(6, 6, -1, 18, 18, 13);
  const CoarsenResult r = CoarsenIn(mesh, region);
  EXPECT_GE(Drop(r.diagnostics), 0.60) << r.diagnostics.region_cells_after;
  EXPECT_GE(r.diagnostics.min_scaled_jacobian_after, 0.2);
  EXPECT_TRUE(MeetsCoarsenGuarantees(mesh, r.mesh, Selected(mesh, region)));
}

// The whole mesh has nothing to pillow: every other sheet of a family is extracted directly (measured
// -84% in one level, -97.5% in two, min scaled Jacobian 1 on a grid).
TEST(HexCoarsenTest, WholeMeshWithoutAPillow) {
  const Mesh mesh = testing::HexGrid(24, 24, 24);
  const Region region = Box3(-1, -1, -1, 25, 25, 25);
  const CoarsenResult one = CoarsenIn(mesh, region);
  EXPECT_GE(Drop(one.diagnostics), 0.80) << one.diagnostics.region_cells_after;
  EXPECT_TRUE(MeetsCoarsenGuarantees(mesh, one.mesh, Selected(mesh, region)));
  const CoarsenResult two = CoarsenIn(mesh, region, 2);
  EXPECT_GE(Drop(two.diagnostics), 0.95) << two.diagnostics.region_cells_after;
  EXPECT_TRUE(MeetsCoarsenGuarantees(mesh, two.mesh, Selected(mesh, region)));
}

// A block one cell thick inside the region: extracting its layer would delete it, so that is backed out.
TEST(HexCoarsenTest, AThinBlockKeepsItsCells) {
  Mesh mesh = testing::HexGrid(8, 8, 8);
  for (Id c = 0; c < mesh.ncells(); ++c) {
    double z = 0;
    for (int i = 0; i < 8; ++i) z += mesh.coords[3 * mesh.cell(c)[i] + 2] / 8;
    if (z > 3 && z < 4) mesh.cell_blocks[c] = 2;
  }
  const Region region = Box3(-1, -1, -1, 9, 9, 9);
  const CoarsenResult r = CoarsenIn(mesh, region);
  EXPECT_LT(r.mesh.ncells(), mesh.ncells());
  EXPECT_NE(std::count(r.mesh.cell_blocks.begin(), r.mesh.cell_blocks.end(), 2), 0);
  EXPECT_TRUE(MeetsCoarsenGuarantees(mesh, r.mesh, Selected(mesh, region)));
}

// Regions across a block interface (the plane x = 6): no node may leave the plane, including copies of the
// nodes where the interface meets the mesh boundary (they slide along that line only).
TEST(HexCoarsenTest, BlockInterfaceStaysAPlane) {
  Mesh mesh = testing::HexGrid(12, 12, 12);
  testing::SplitBlocks(&mesh, 6.0, 1, 2);
  for (const Region& region : {Box3(-1, -1, -1, 11, 11, 8), Box3(-1, -1, -1, 14, 14, 7), Box3(2, 2, 2, 10, 10, 10)}) {
    SCOPED_TRACE(::testing::PrintToString(region.lo) + " " + ::testing::PrintToString(region.hi));
    const CoarsenResult r = CoarsenIn(mesh, region);
    EXPECT_TRUE(MeetsCoarsenGuarantees(mesh, r.mesh, Selected(mesh, region)));
    int wrong = 0;
    for (Id c = 0; c < r.mesh.ncells(); ++c) {
      for (int i = 0; i < 8; ++i) {
        const double x = r.mesh.coords[3 * r.mesh.cell(c)[i]];
        wrong += r.mesh.cell_blocks[c] == 1 ? x > 6 + 1e-9 : x < 6 - 1e-9;
      }
    }
    EXPECT_EQ(wrong, 0);
  }
}

// The same on unstructured meshes: the whole extruded plate (measured -66%) and gmsh's tet-to-hex
// subdivision (-10%).
TEST(HexCoarsenTest, WholeUnstructuredMeshes) {
  for (const char* file : {"plate_hole_hex.msh", "tet_subdivided_hex.msh"}) {
    SCOPED_TRACE(file);
    const Mesh mesh = ReadData(file);
    const Region region = Box3(-9, -9, -9, 9, 9, 9);
    const CoarsenResult r = CoarsenIn(mesh, region);
    EXPECT_LT(r.mesh.ncells(), mesh.ncells());
    EXPECT_TRUE(MeetsCoarsenGuarantees(mesh, r.mesh, Selected(mesh, region)));
  }
}

// A staircase region (a cylinder of grid cells): the in-plane families' bands cross the steps, so the
// pass takes the layer family first; the third pass runs a stepped family on the region less the cells
// under its steps (tests/core/hex_region_test.cc). Before: -63.5% (cells shaping dropped counted as gone);
// measured -66.8% (1664 -> 552), min scaled Jacobian 0.21.
TEST(HexCoarsenTest, StaircaseRegionFallsBackToAnotherFamily) {
  const Mesh mesh = testing::HexGrid(24, 24, 14);
  Region region;
  region.kind = Region::Kind::kCells;
  for (Id c = 0; c < mesh.ncells(); ++c) {
    double x[3] = {0, 0, 0};
    for (int i = 0; i < 8; ++i) {
      for (int k = 0; k < 3; ++k) x[k] += mesh.coords[3 * mesh.cell(c)[i] + k] / 8;
    }
    if ((x[0] - 12) * (x[0] - 12) + (x[1] - 12) * (x[1] - 12) < 64 && x[2] > 3 && x[2] < 11) region.cells.push_back(c);
  }
  const CoarsenResult r = CoarsenIn(mesh, region);
  EXPECT_GE(r.diagnostics.passes_run, 1);
  EXPECT_LT(r.mesh.ncells(), mesh.ncells());
  EXPECT_GE(Drop(r.diagnostics), 0.62) << r.diagnostics.region_cells_after;
  EXPECT_GE(r.diagnostics.min_scaled_jacobian_after, 0.2);
  EXPECT_TRUE(MeetsCoarsenGuarantees(mesh, r.mesh, Selected(mesh, region)));
}

TEST(HexCoarsenTest, PerturbedPermutedAndBlocks) {
  Mesh blocks = testing::HexGrid(20, 20, 20);
  testing::SplitBlocks(&blocks, 10.0, 1, 2);
  for (const Mesh& mesh : {testing::Perturb(testing::HexGrid(20, 20, 20), 0.15, 3),
                           testing::Permute(testing::HexGrid(20, 20, 20), 4), blocks}) {
    const Region region = Box3(3, 3, 3, 17, 17, 17);
    const CoarsenResult r = CoarsenIn(mesh, region);
    EXPECT_LE(r.diagnostics.region_cells_after, r.diagnostics.region_cells_before);
    EXPECT_TRUE(MeetsCoarsenGuarantees(mesh, r.mesh, Selected(mesh, region)));
  }
}

TEST(HexCoarsenTest, GmshExtrudedHexes) {
  const Mesh mesh =
      io::ReadMeshFile(std::string(MESHADAPT_TEST_DATA) + "/gmsh/extruded_hex_41_binary.msh").value().mesh;
  const Region region = Box3(-1, -1, -1, 3, 3, 3);
  const CoarsenResult r = CoarsenIn(mesh, region);
  EXPECT_LE(r.diagnostics.region_cells_after, r.diagnostics.region_cells_before);
  EXPECT_TRUE(MeetsCoarsenGuarantees(mesh, r.mesh, Selected(mesh, region)));
}

// Extruded recombined gmsh meshes (tests/data/coarsen/*_hex.geo), interior regions at least 20 cells
// across and 6 layers thick: the layer family pairs, the unstructured in-plane families do not pay.
struct ExtrudedCase {
  const char* file;
  Region region;
  double min_drop;  // what this region must reach; 0: guarantees and no growth only
};

TEST(HexCoarsenTest, UnstructuredExtrudedMeshes) {
  const std::vector<ExtrudedCase> cases = {
      {"plate_hole_hex.msh", Box3(2.2, 0.3, 0.04, 3.7, 1.7, 0.36), 0.15},   // measured -60%
      {"plate_hole_hex.msh", Box3(2.1, 0.1, 0.04, 3.9, 1.9, 0.36), 0.15},   // -61%
      {"plate_hole_hex.msh", Box3(2.2, 0.3, -1, 3.7, 1.7, 1), 0.15},        // through the plate: -57%
      {"plate_hole_hex.msh", Box3(0.2, 0.2, 0.04, 1.9, 1.8, 0.36), 0.0},    // around the hole: skipped
      {"plate_hole_hex.msh", Box3(1.5, 0.3, 0.04, 2.5, 1.7, 0.36), 0.0},    // across the blocks: skipped
      {"l_bracket_hex.msh", Box3(1.4, 0.1, 0.04, 2.9, 1.1, 0.36), 0.15},    // -56%
      {"l_bracket_hex.msh", Box3(1.3, 0.05, 0.04, 2.95, 1.15, 0.36), 0.0},  // 0%: every pair backed out
  };
  for (const ExtrudedCase& c : cases) {
    SCOPED_TRACE(std::string(c.file) + " " + ::testing::PrintToString(c.region.lo));
    const Mesh mesh = ReadData(c.file);
    const CoarsenResult r = CoarsenIn(mesh, c.region);
    EXPECT_LE(r.diagnostics.region_cells_after, r.diagnostics.region_cells_before);
    EXPECT_GE(Drop(r.diagnostics), c.min_drop) << r.diagnostics.region_cells_after;
    EXPECT_TRUE(MeetsCoarsenGuarantees(mesh, r.mesh, Selected(mesh, c.region)));
  }
}

// The issue's case: the extruded gmsh L-bracket (11304 hexes), a box over the corner of the L through the
// thickness (its faces on the top and bottom of the plate). Issue 13 measured -6% before the hex ring and
// region work; measured now -62.2% (1968 -> 743 region cells, three passes, 6 pairs backed out for cells
// left below the quality floor), min scaled Jacobian 0.34. Same as
// `meshadapt coarsen tests/data/coarsen/l_bracket_hex.msh out.msh --box 0.1,0.1,0,1.1,1.1,0.4`.
TEST(HexCoarsenTest, LBracketCornerBox) {
  const Mesh mesh = ReadData("l_bracket_hex.msh");
  ASSERT_EQ(mesh.ncells(), 11304);
  const Region region = Box3(0.1, 0.1, 0, 1.1, 1.1, 0.4);
  const CoarsenResult r = CoarsenIn(mesh, region);
  EXPECT_EQ(r.diagnostics.region_cells_before, 1968);
  EXPECT_GE(Drop(r.diagnostics), 0.575) << r.diagnostics.region_cells_after;
  EXPECT_GE(r.diagnostics.min_scaled_jacobian_after, 0.29);
  EXPECT_LT(r.mesh.ncells(), mesh.ncells());
  EXPECT_TRUE(MeetsCoarsenGuarantees(mesh, r.mesh, Selected(mesh, region)));
}

// gmsh's all-hex subdivision of a tet mesh: no sheet family pays for its pillow, so the mesh comes back
// unchanged with the reason; never more cells.
TEST(HexCoarsenTest, TetSubdividedHexes) {
  const Mesh mesh = ReadData("tet_subdivided_hex.msh");
  for (const Region& region : {Box3(0.9, 0.9, 0.2, 1.8, 1.8, 0.8), Box3(0, 0, 0, 1, 1, 0.5)}) {
    const CoarsenResult r = CoarsenIn(mesh, region);
    EXPECT_LE(r.mesh.ncells(), mesh.ncells());
    EXPECT_LE(r.diagnostics.region_cells_after, r.diagnostics.region_cells_before);
    EXPECT_TRUE(MeetsCoarsenGuarantees(mesh, r.mesh, Selected(mesh, region)));
  }
}

// A unit cube meshed by gmsh as tetrahedra split into hexes (SubdivisionAlgorithm 2, h 0.2: 4500 hexes), an
// interior box of 844 of them: no sheet family pays for its pillow, so the mesh comes back unchanged and
// the notes say why with the numbers. Measured (gmsh 4.8.4): the three families would remove about 326,
// 185 and 109 cells against a pillow of 478 (the region's 844 cells have 478 boundary faces: a pillow costs
// 57% of the region before any pair forms, and only one hex in about 2.6 lies on a sheet the family can
// extract).
TEST(HexCoarsenTest, TetSubdividedBoxSaysWhyNothingPays) {
  const absl::StatusOr<Mesh> mesh = testing::MeshWithGmsh("tet_subdivided_cube", R"(
SetFactory("OpenCASCADE");
Box(1) = {0, 0, 0, 1, 1, 1};
Mesh.CharacteristicLengthMax = 0.2;
Mesh.SubdivisionAlgorithm = 2;
)",
                                                          3);
  ASSERT_TRUE(mesh.ok()) << mesh.status();
  const Region region = Box3(0.2, 0.2, 0.2, 0.8, 0.8, 0.8);
  const CoarsenResult r = CoarsenIn(*mesh, region);
  EXPECT_LE(r.mesh.ncells(), mesh->ncells());
  EXPECT_LE(r.diagnostics.region_cells_after, r.diagnostics.region_cells_before);
  EXPECT_TRUE(MeetsCoarsenGuarantees(*mesh, r.mesh, Selected(*mesh, region)));
  // Every family tried was skipped for its pillow, and the note gives both figures.
  int skipped = 0;
  int64_t best_gain = 0, pillow = 0;
  for (const std::string& note : r.diagnostics.notes) {
    const size_t at = note.find("pass skipped: it would remove about ");
    if (at == std::string::npos) continue;
    long long gain = 0, cost = 0;
    ASSERT_EQ(std::sscanf(note.c_str() + at, "pass skipped: it would remove about %lld cells but its pillow adds %lld",
                          &gain, &cost),
              2)
        << note;
    EXPECT_LT(gain, cost) << note;
    best_gain = std::max<int64_t>(best_gain, gain);
    pillow = cost;
    ++skipped;
  }
  EXPECT_EQ(skipped, 3);
  EXPECT_EQ(r.diagnostics.passes_skipped, 3);
  EXPECT_GT(best_gain, 0);
  EXPECT_GT(pillow, best_gain);
  std::printf("[ figures ] tet-subdivided cube: region %lld -> %lld, best family removes about %lld, pillow %lld\n",
              static_cast<long long>(r.diagnostics.region_cells_before),
              static_cast<long long>(r.diagnostics.region_cells_after), static_cast<long long>(best_gain),
              static_cast<long long>(pillow));
}

TEST(HexCoarsenTest, Deterministic) {
  const Mesh mesh = testing::Perturb(testing::HexGrid(16, 16, 16), 0.1, 11);
  const Region region = Box3(3, 3, 3, 13, 13, 13);
  const CoarsenResult a = CoarsenIn(mesh, region), b = CoarsenIn(mesh, region);
  EXPECT_EQ(a.mesh, b.mesh);
  EXPECT_EQ(a.new_cells2old_cells, b.new_cells2old_cells);
}

TEST(HexCoarsenPropertyTest, RandomBoxesKeepEveryGuarantee) {
  const Mesh mesh = testing::Perturb(testing::HexGrid(16, 16, 16), 0.1, 5);
  std::mt19937 rng(99);
  std::uniform_real_distribution<double> u(-1.0, 17.0);
  for (int trial = 0; trial < 8; ++trial) {
    double a[6];
    for (double& x : a) x = u(rng);
    const Region region = Box3(std::min(a[0], a[3]), std::min(a[1], a[4]), std::min(a[2], a[5]), std::max(a[0], a[3]),
                               std::max(a[1], a[4]), std::max(a[2], a[5]));
    SCOPED_TRACE(trial);
    const CoarsenResult r = CoarsenIn(mesh, region);
    EXPECT_LE(r.diagnostics.region_cells_after, r.diagnostics.region_cells_before);
    EXPECT_TRUE(MeetsCoarsenGuarantees(mesh, r.mesh, Selected(mesh, region)));
  }
}

}  // namespace
}  // namespace meshadapt::core
