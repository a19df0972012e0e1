// SPDX-License-Identifier: Apache-2.0
// The QUAD4 driver's choice of method under kAuto (core/quad_method_choice.h, core/coarsen.cc): the region
// measure, and that a grid goes to the dual pass while a raw blossom mesh runs local simplification alone,
// with the same output as the method pinned.
#include "core/quad_method_choice.h"

#include <string>
#include <vector>

#include "core/coarsen.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "tests/testing/coarsen_checks.h"
#include "tests/testing/gmsh_meshes.h"
#include "tests/testing/mesh_builders.h"

namespace meshadapt::core {
namespace {

using ::meshadapt::testing::CoarsenIn;
using ::meshadapt::testing::MeetsCoarsenGuarantees;
using ::meshadapt::testing::QuadBox;
using ::meshadapt::testing::Selected;
using ::testing::ElementsAre;

std::vector<CellRole> RolesIn(const Mesh& mesh, const Region& region) {
  const std::vector<uint8_t> mask = Selected(mesh, region);
  std::vector<CellRole> roles(mesh.ncells(), CellRole::kOutside);
  for (Id c = 0; c < mesh.ncells(); ++c) {
    if (mask[c]) roles[c] = CellRole::kRegion;
  }
  return roles;
}

TEST(QuadMethodChoiceTest, IrregularShare) {
  // A 10 x 10 box of a grid: its 9 x 9 interior nodes, all of valence 4.
  const Mesh grid = testing::QuadGrid(32, 32);
  const RegionIrregularity g = MeasureRegionIrregularity(grid, RolesIn(grid, QuadBox(10, 10, 20, 20)));
  EXPECT_EQ(g.interior_nodes, 81);
  EXPECT_EQ(g.irregular_nodes, 0);
  // The whole grid: only nodes off the boundary count.
  std::vector<CellRole> all(grid.ncells(), CellRole::kRegion);
  EXPECT_EQ(MeasureRegionIrregularity(grid, all).interior_nodes, 31 * 31);
  // Raw blossom quads: measured 0.122 of 1394 in this box (a 2x subdivision stays below 0.08).
  const Mesh& raw = testing::GmshRawPlateWithHole();
  const RegionIrregularity r = MeasureRegionIrregularity(raw, RolesIn(raw, QuadBox(2.2, 0.3, 3.7, 1.7)));
  EXPECT_GT(r.interior_nodes, 1300);
  EXPECT_GT(r.share(), kUnstructuredIrregularShare);
}

TEST(QuadMethodChoiceTest, GridGoesToTheDualPass) {
  // A large box of a grid: the dual pass removes so much that local simplification cannot beat it.
  const Mesh mesh = testing::QuadGrid(128, 128);
  const Region region = QuadBox(14, 14, 114, 114);
  const CoarsenResult r = CoarsenIn(mesh, region);
  EXPECT_THAT(r.diagnostics.level_methods, ElementsAre("dual"));
  const CoarsenResult dual = CoarsenIn(mesh, region, 1, CoarsenOptions::QuadMethod::kDual);
  EXPECT_TRUE(r.mesh == dual.mesh);
  EXPECT_TRUE(MeetsCoarsenGuarantees(mesh, r.mesh, Selected(mesh, region)));
}

TEST(QuadMethodChoiceTest, RawBlossomRunsLocalSimplificationAlone) {
  const Mesh& mesh = testing::GmshRawPlateWithHole();
  const Region region = QuadBox(2.2, 0.3, 3.7, 1.7);
  const CoarsenResult r = CoarsenIn(mesh, region, 2);
  EXPECT_THAT(r.diagnostics.level_methods, ElementsAre("local", "local"));
  for (const char* level : {"level 1: ", "level 2: "}) {
    bool found = false;
    for (const std::string& n : r.diagnostics.notes) {
      found |= n.starts_with(level) && n.find("the dual pass not run") != std::string::npos;
    }
    EXPECT_TRUE(found) << level;
  }
  const CoarsenResult local = CoarsenIn(mesh, region, 2, CoarsenOptions::QuadMethod::kLocal);
  EXPECT_TRUE(r.mesh == local.mesh);
  EXPECT_TRUE(MeetsCoarsenGuarantees(mesh, r.mesh, Selected(mesh, region)));
}

}  // namespace
}  // namespace meshadapt::core
