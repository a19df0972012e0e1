// SPDX-License-Identifier: Apache-2.0
// HEX8 coarsening of round regions (spheres and round cell lists in grids): their pillow is a staircase,
// and a family whose pair bands cross its steps runs on the region less the cells under those steps.
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "core/coarsen.h"
#include "core/region.h"
#include "core/validate.h"
#include "gtest/gtest.h"
#include "tests/testing/coarsen_checks.h"
#include "tests/testing/mesh_builders.h"

namespace meshadapt::core {
namespace {

using ::meshadapt::testing::BoxRegion;
using ::meshadapt::testing::CoarsenIn;
using ::meshadapt::testing::Drop;
using ::meshadapt::testing::MeetsCoarsenGuarantees;
using ::meshadapt::testing::Selected;
using ::meshadapt::testing::SphereRegion;

// The same cells as a cell list.
Region AsCells(const Mesh& mesh, const Region& region) {
  const std::vector<uint8_t> mask = Selected(mesh, region);
  Region cells;
  cells.kind = Region::Kind::kCells;
  for (Id c = 0; c < mesh.ncells(); ++c) {
    if (mask[c]) cells.cells.push_back(c);
  }
  return cells;
}

// One level on each region: the figure and the guarantees; `before` region cells in each (0: any).
void ExpectDrops(const Mesh& mesh, const std::vector<std::pair<Region, double>>& cases, Id before = 0) {
  for (const auto& [region, drop] : cases) {
    SCOPED_TRACE(::testing::PrintToString(static_cast<int>(region.kind)) + " " + ::testing::PrintToString(region.lo));
    const CoarsenResult r = CoarsenIn(mesh, region);
    if (before > 0) {
      EXPECT_EQ(r.diagnostics.region_cells_before, before);
    }
    EXPECT_LE(r.diagnostics.region_cells_after, r.diagnostics.region_cells_before);
    EXPECT_GE(Drop(r.diagnostics), drop) << r.diagnostics.region_cells_after;
    EXPECT_GE(r.diagnostics.min_scaled_jacobian_after, 0.2);
    EXPECT_TRUE(MeetsCoarsenGuarantees(mesh, r.mesh, Selected(mesh, region)));
  }
}

// The case: r = 0.3 in a 40^3 unit grid, 7208 cells, as a cell list and as a sphere. Before: 0%
// (every pair backed out, "a ring does not face its partner"). Measured -61.8% / -60.6%, min scaled
// Jacobian 0.23, three passes: in each, the family's bands take the step pieces of the staircase pillow,
// the cells under them are trimmed once and the gate backs out the pairs still left below the floor.
TEST(HexRegionTest, SphereIn40Grid) {
  const Mesh mesh = testing::HexGrid(40, 40, 40, 1.0 / 40);
  const Region sphere = SphereRegion(0.5, 0.5, 0.5, 0.3);
  ExpectDrops(mesh, {{AsCells(mesh, sphere), 0.57}, {sphere, 0.56}}, 7208);
}

// The same radius in a 32^3 grid (3648 cells): measured -50.7% as a sphere, -52.9% as a cell list (region
// cells after: the coarsened cells, transition included, plus the listed cells left unchanged), min scaled
// Jacobian 0.25.
TEST(HexRegionTest, SphereAndCellListIn32Grid) {
  const Mesh mesh = testing::HexGrid(32, 32, 32, 1.0 / 32);
  const Region sphere = SphereRegion(0.5, 0.5, 0.5, 0.3);
  ExpectDrops(mesh, {{sphere, 0.46}, {AsCells(mesh, sphere), 0.48}}, 3648);
}

// Random spheres and boxes on a perturbed grid: every guarantee, never more cells. Measured drops (region
// cells by centroid, transition included; before: 0% on all but the fourth and sixth): -26%, 0% (a box
// whose pairs are all backed out), -26%, -70%, -34%, -53%.
TEST(HexRegionPropertyTest, RandomSpheresAndBoxes) {
  const Mesh mesh = testing::Perturb(testing::HexGrid(16, 16, 16), 0.1, 5);
  std::mt19937 rng(13);
  std::uniform_real_distribution<double> centre(5, 11), radius(3, 6.5), lo(1, 7), size(4, 9);
  for (int i = 0; i < 6; ++i) {
    Region region;
    if (i % 2 == 0) {
      region = SphereRegion(centre(rng), centre(rng), centre(rng), radius(rng));
    } else {
      region.lo = {lo(rng), lo(rng), lo(rng)};
      for (int k = 0; k < 3; ++k) region.hi[k] = region.lo[k] + size(rng);
    }
    SCOPED_TRACE(::testing::PrintToString(region.centre) + " " + std::to_string(region.radius) + " " +
                 ::testing::PrintToString(region.lo));
    const CoarsenResult r = CoarsenIn(mesh, region);
    EXPECT_LE(r.mesh.ncells(), mesh.ncells());
    EXPECT_TRUE(MeetsCoarsenGuarantees(mesh, r.mesh, Selected(mesh, region)));
  }
}

// A quadtree-like mesh with a conforming 2:1 transition template, extruded (6336 hexes): interior boxes
// across the transition row, in the coarse part, in the fine part and around the transition. Measured
// -71.9%, -77.5%, -75.3%, -66.8% (min scaled Jacobian 0.22-0.25), the same before this file's changes: the
// template's U-turning sheets stay in the transition row and the coarse sheets run through it. Octree meshes
// with 3D templates (transitions in every direction, corners) are not built here.
TEST(HexRegionTest, QuadtreeTemplateMesh) {
  const Mesh mesh = testing::ExtrudedQuadtreeHex(6, 6, 12, 16);
  ASSERT_TRUE(CheckValid(mesh).ok());
  EXPECT_EQ(mesh.ncells(), 396 * 16);
  EXPECT_NEAR(testing::Measure(mesh), 24.0 * 26 * 16, 1e-9);
  ExpectDrops(mesh, {{BoxRegion(4, 6, 4, 20, 22, 12), 0.66},
                     {BoxRegion(4, 2, 4, 20, 11, 12), 0.72},
                     {BoxRegion(4, 15, 4, 20, 24, 12), 0.70},
                     {BoxRegion(4, 9, 4, 20, 17, 12), 0.61}});
}

// An octree-like mesh refined 2:1 across a plane through two template layers (2880 hexes: 2 x 2 x 2 below,
// unit cubes above). Before this branch the box across the templates got 0% ("pass skipped: it would
// remove about 388 cells but its pillow adds 636", as the issue measured on third-party octree meshes):
// the templates' U-turning sheets leave side pieces in the pillow between a family's rings. Measured now
// (one level): across both template layers and into both parts -42.6% (before 0%); the templates and a
// layer either side -32.4% (-2.8% untrimmed: two passes removed 15 cells net and the third would remove
// about 208 cells for a pillow of 256; the two coarse layers below the templates cost more pillow than
// their sheets give back, and the level rerun without them removes 132 cells instead of 56); the coarse
// part and the first template -41.7% (-28.3% untrimmed; rerun without the 36 cells touching its top);
// the fine part -72.0% (unchanged). Min scaled Jacobian 0.24-0.49.
TEST(HexRegionTest, OctreeTransitionMesh) {
  const Mesh mesh = testing::OctreeTransitionHex(4, 4, 4, 8);
  ASSERT_TRUE(CheckValid(mesh).ok());
  EXPECT_EQ(mesh.ncells(), 2880);
  EXPECT_NEAR(testing::Measure(mesh), 16.0 * 16 * 20, 1e-9 * 16 * 16 * 20);
  ExpectDrops(mesh, {{BoxRegion(2, 2, 3, 14, 14, 17), 0.37},
                     {BoxRegion(2, 2, 5, 14, 14, 13), 0.30},
                     {BoxRegion(2, 2, 0.5, 14, 14, 9), 0.37},
                     {BoxRegion(2, 2, 11, 14, 14, 19), 0.67}});
}

}  // namespace
}  // namespace meshadapt::core
