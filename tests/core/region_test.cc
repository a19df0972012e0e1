// SPDX-License-Identifier: Apache-2.0
#include "core/region.h"

#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <vector>

#include "core/adjacency.h"
#include "core/validate.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "tests/testing/mesh_builders.h"
#include "tests/testing/status_matchers.h"

namespace meshadapt::core {
namespace {

using ::meshadapt::testing::StatusIs;

int64_t Count(const std::vector<uint8_t>& mask) {
  int64_t n = 0;
  for (uint8_t m : mask) n += m != 0;
  return n;
}

std::vector<uint8_t> Mask(Id ncells, const std::vector<Id>& cells) {
  std::vector<uint8_t> mask(ncells, 0);
  for (Id c : cells) mask[c] = 1;
  return mask;
}

std::vector<Id> Selected(const std::vector<uint8_t>& mask) {
  std::vector<Id> cells;
  for (Id c = 0; c < static_cast<Id>(mask.size()); ++c) {
    if (mask[c]) cells.push_back(c);
  }
  return cells;
}

Region Box(std::array<double, 3> lo, std::array<double, 3> hi) {
  Region r;
  r.kind = Region::Kind::kBox;
  r.lo = lo;
  r.hi = hi;
  return r;
}

Region Sphere(std::array<double, 3> centre, double radius) {
  Region r;
  r.kind = Region::Kind::kSphere;
  r.centre = centre;
  r.radius = radius;
  return r;
}

Region Cells(std::vector<Id> cells) {
  Region r;
  r.kind = Region::Kind::kCells;
  r.cells = std::move(cells);
  return r;
}

Region Blocks(std::vector<int32_t> blocks) {
  Region r;
  r.kind = Region::Kind::kBlocks;
  r.blocks = std::move(blocks);
  return r;
}

// n quads around node 0 spanning `span` radians: quad i is (0, P[2i], P[2i+1], P[2i+2]) with P on the unit
// circle. A full turn closes the fan (node 0 interior); less leaves it open (node 0 on the boundary).
Mesh Wheel(int n, double span) {
  const bool closed = span >= 2 * std::numbers::pi - 1e-12;
  const int npoints = closed ? 2 * n : 2 * n + 1;
  Mesh m;
  m.coords = {0, 0, 0};
  for (int j = 0; j < npoints; ++j) {
    const double a = span * j / (2 * n);
    m.coords.insert(m.coords.end(), {std::cos(a), std::sin(a), 0});
  }
  auto p = [&](int j) { return static_cast<Id>(1 + j % npoints); };
  for (int i = 0; i < n; ++i) m.cell2verts.insert(m.cell2verts.end(), {0, p(2 * i), p(2 * i + 1), p(2 * i + 2)});
  m.cell_blocks.assign(n, 1);
  return m;
}

// The property ShapeRegion promises, checked without facet2opp: at every node, the selected cells around it
// are connected through edges that end at the node (so they form one fan).
::testing::AssertionResult SelectedFansAreContiguous(const Mesh& mesh, const std::vector<uint8_t>& mask) {
  std::vector<std::vector<Id>> node2cells(mesh.nverts());
  for (Id c = 0; c < mesh.ncells(); ++c) {
    if (!mask[c]) continue;
    for (int i = 0; i < 4; ++i) node2cells[mesh.cell(c)[i]].push_back(c);
  }
  auto share_edge_at = [&](Id a, Id b, Id v) {
    // Cells a and b share an edge (v, w): both have w next to v.
    auto neighbours = [&](Id c) {
      const Id* cv = mesh.cell(c);
      for (int i = 0; i < 4; ++i) {
        if (cv[i] == v) return std::array<Id, 2>{cv[(i + 1) % 4], cv[(i + 3) % 4]};
      }
      return std::array<Id, 2>{kNone, kNone};
    };
    const auto na = neighbours(a), nb = neighbours(b);
    return na[0] == nb[0] || na[0] == nb[1] || na[1] == nb[0] || na[1] == nb[1];
  };
  for (Id v = 0; v < mesh.nverts(); ++v) {
    const std::vector<Id>& cells = node2cells[v];
    if (cells.size() <= 1) continue;
    std::vector<uint8_t> reached(cells.size(), 0);
    std::vector<size_t> stack = {0};
    reached[0] = 1;
    while (!stack.empty()) {
      const size_t i = stack.back();
      stack.pop_back();
      for (size_t j = 0; j < cells.size(); ++j) {
        if (!reached[j] && share_edge_at(cells[i], cells[j], v)) {
          reached[j] = 1;
          stack.push_back(j);
        }
      }
    }
    for (size_t j = 0; j < cells.size(); ++j) {
      if (!reached[j]) {
        return ::testing::AssertionFailure()
               << "at node " << v << ", selected cells " << cells[0] << " and " << cells[j] << " are in different fans";
      }
    }
  }
  return ::testing::AssertionSuccess();
}

int64_t Shape(const Mesh& mesh, double max_growth, std::vector<uint8_t>* mask) {
  const std::vector<Id> facet2opp = BuildFacetAdjacency(mesh).value();
  return ShapeRegion(mesh, facet2opp, max_growth, mask);
}

// --- SelectRegion ---

TEST(RegionSelectTest, BoxSelectsTheCellsWithCentroidsInside) {
  const Mesh mesh = testing::QuadGrid(8, 8);
  ASSERT_OK_AND_ASSIGN(std::vector<uint8_t> mask, SelectRegion(mesh, Box({2, 2, 0}, {6, 6, 0})));
  EXPECT_EQ(Count(mask), 16);
  for (int j = 0; j < 8; ++j) {
    for (int i = 0; i < 8; ++i) EXPECT_EQ(mask[i + 8 * j], i >= 2 && i < 6 && j >= 2 && j < 6) << i << " " << j;
  }
  // Inclusive bounds: a box through the centroids still holds them, a point box holds one.
  ASSERT_OK_AND_ASSIGN(mask, SelectRegion(mesh, Box({2.5, 2.5, 0}, {5.5, 5.5, 0})));
  EXPECT_EQ(Count(mask), 16);
  ASSERT_OK_AND_ASSIGN(mask, SelectRegion(mesh, Box({2.5, 3.5, 0}, {2.5, 3.5, 0})));
  EXPECT_EQ(Selected(mask), std::vector<Id>{2 + 8 * 3});
}

TEST(RegionSelectTest, BoxIgnoresZForQuads) {
  const Mesh mesh = testing::QuadGrid(8, 8);
  ASSERT_OK_AND_ASSIGN(std::vector<uint8_t> mask, SelectRegion(mesh, Box({2, 2, 10}, {6, 6, -10})));
  EXPECT_EQ(Count(mask), 16);
  ASSERT_OK_AND_ASSIGN(mask, SelectRegion(mesh, Box({2, 2, std::nan("")}, {6, 6, 0})));
  EXPECT_EQ(Count(mask), 16);
}

TEST(RegionSelectTest, BoxUsesZForHexes) {
  const Mesh mesh = testing::HexGrid(4, 4, 4);
  ASSERT_OK_AND_ASSIGN(std::vector<uint8_t> mask, SelectRegion(mesh, Box({0, 0, 0}, {4, 4, 2})));
  EXPECT_EQ(Count(mask), 32);
  ASSERT_OK_AND_ASSIGN(mask, SelectRegion(mesh, Box({1, 1, 1}, {3, 3, 3})));
  EXPECT_EQ(Count(mask), 8);
}

TEST(RegionSelectTest, SphereSelectsCentroidsWithinTheRadius) {
  const Mesh quads = testing::QuadGrid(8, 8);
  ASSERT_OK_AND_ASSIGN(std::vector<uint8_t> mask, SelectRegion(quads, Sphere({4, 4, 99}, 1)));  // a disc
  EXPECT_EQ(Selected(mask), (std::vector<Id>{27, 28, 35, 36}));
  ASSERT_OK_AND_ASSIGN(mask, SelectRegion(quads, Sphere({4, 4, 0}, 1.6)));  // plus the 8 at sqrt(2.5)
  EXPECT_EQ(Count(mask), 12);
  ASSERT_OK_AND_ASSIGN(mask, SelectRegion(quads, Sphere({0.5, 0.5, 0}, std::sqrt(2.0))));  // inclusive
  EXPECT_EQ(Selected(mask), (std::vector<Id>{0, 1, 8, 9}));

  const Mesh hexes = testing::HexGrid(4, 4, 4);
  ASSERT_OK_AND_ASSIGN(mask, SelectRegion(hexes, Sphere({2, 2, 2}, 1)));
  EXPECT_EQ(Count(mask), 8);
  ASSERT_OK_AND_ASSIGN(mask, SelectRegion(hexes, Sphere({2, 2, 10}, 1)));
  EXPECT_EQ(Count(mask), 0);
}

TEST(RegionSelectTest, CellsSelectsTheListedCells) {
  const Mesh mesh = testing::QuadGrid(8, 8);
  ASSERT_OK_AND_ASSIGN(std::vector<uint8_t> mask, SelectRegion(mesh, Cells({63, 5, 0, 5})));
  EXPECT_EQ(Selected(mask), (std::vector<Id>{0, 5, 63}));
}

TEST(RegionSelectTest, BlocksSelectsTheListedBlocks) {
  Mesh mesh = testing::QuadGrid(8, 8);
  testing::SplitBlocks(&mesh, 3.0, 3, 7);
  ASSERT_OK_AND_ASSIGN(std::vector<uint8_t> mask, SelectRegion(mesh, Blocks({3})));
  EXPECT_EQ(Count(mask), 24);
  EXPECT_TRUE(mask[2] && !mask[3]);
  ASSERT_OK_AND_ASSIGN(mask, SelectRegion(mesh, Blocks({7, 3})));
  EXPECT_EQ(Count(mask), 64);
  ASSERT_OK_AND_ASSIGN(mask, SelectRegion(mesh, Blocks({42})));  // no such block: nothing, not an error
  EXPECT_EQ(Count(mask), 0);
}

TEST(RegionSelectTest, AnEmptySelectionIsNotAnError) {
  const Mesh mesh = testing::QuadGrid(4, 4);
  ASSERT_OK_AND_ASSIGN(std::vector<uint8_t> mask, SelectRegion(mesh, Box({10, 10, 0}, {20, 20, 0})));
  EXPECT_EQ(mask, std::vector<uint8_t>(16, 0));
  ASSERT_OK_AND_ASSIGN(mask, SelectRegion(mesh, Sphere({-5, -5, 0}, 1)));
  EXPECT_EQ(mask, std::vector<uint8_t>(16, 0));
}

TEST(RegionSelectTest, BadBoxesAreInvalidArguments) {
  const Mesh quads = testing::QuadGrid(4, 4);
  EXPECT_THAT(SelectRegion(quads, Box({0, 6, 0}, {4, 2, 0})),
              StatusIs(absl::StatusCode::kInvalidArgument, "region.lo[1] = 6 is greater than region.hi[1] = 2"));
  EXPECT_THAT(SelectRegion(quads, Box({0, 0, 0}, {std::nan(""), 2, 0})),
              StatusIs(absl::StatusCode::kInvalidArgument, "region.hi[0] = nan is not finite"));
  EXPECT_THAT(SelectRegion(quads, Box({0, -std::numeric_limits<double>::infinity(), 0}, {1, 2, 0})),
              StatusIs(absl::StatusCode::kInvalidArgument, "region.lo[1] = -inf is not finite"));
  const Mesh hexes = testing::HexGrid(2, 2, 2);
  EXPECT_THAT(SelectRegion(hexes, Box({0, 0, 2}, {1, 1, 1})),
              StatusIs(absl::StatusCode::kInvalidArgument, "region.lo[2] = 2 is greater than region.hi[2] = 1"));
  EXPECT_THAT(SelectRegion(hexes, Box({0, 0, std::numeric_limits<double>::infinity()}, {1, 1, 1})),
              StatusIs(absl::StatusCode::kInvalidArgument, "region.lo[2] = inf is not finite"));
}

TEST(RegionSelectTest, BadSpheresAreInvalidArguments) {
  const Mesh mesh = testing::QuadGrid(4, 4);
  EXPECT_THAT(SelectRegion(mesh, Sphere({1, 1, 0}, 0)),
              StatusIs(absl::StatusCode::kInvalidArgument, "region.radius = 0 must be positive"));
  EXPECT_THAT(SelectRegion(mesh, Sphere({1, 1, 0}, -2.5)),
              StatusIs(absl::StatusCode::kInvalidArgument, "region.radius = -2.5 must be positive"));
  EXPECT_THAT(SelectRegion(mesh, Sphere({1, 1, 0}, std::numeric_limits<double>::infinity())),
              StatusIs(absl::StatusCode::kInvalidArgument, "region.radius = inf is not finite"));
  EXPECT_THAT(SelectRegion(mesh, Sphere({1, 1, 0}, std::nan(""))),
              StatusIs(absl::StatusCode::kInvalidArgument, "region.radius = nan is not finite"));
  EXPECT_THAT(SelectRegion(mesh, Sphere({1, std::nan(""), 0}, 1)),
              StatusIs(absl::StatusCode::kInvalidArgument, "region.centre[1] = nan is not finite"));
  EXPECT_THAT(SelectRegion(testing::HexGrid(2, 2, 2), Sphere({1, 1, std::nan("")}, 1)),
              StatusIs(absl::StatusCode::kInvalidArgument, "region.centre[2] = nan is not finite"));
}

TEST(RegionSelectTest, BadCellListsAreInvalidArguments) {
  const Mesh mesh = testing::QuadGrid(40, 20);
  EXPECT_THAT(
      SelectRegion(mesh, Cells({1, 2, 3, 900})),
      StatusIs(absl::StatusCode::kInvalidArgument, "region.cells[3] = 900 is out of range: the mesh has 800 cells"));
  EXPECT_THAT(SelectRegion(mesh, Cells({800})),
              StatusIs(absl::StatusCode::kInvalidArgument, "region.cells[0] = 800 is out of range"));
  EXPECT_THAT(SelectRegion(mesh, Cells({0, -1})),
              StatusIs(absl::StatusCode::kInvalidArgument, "region.cells[1] = -1 is out of range"));
  EXPECT_THAT(SelectRegion(mesh, Cells({})), StatusIs(absl::StatusCode::kInvalidArgument, "region.cells is empty"));
}

TEST(RegionSelectTest, AnEmptyBlockListIsAnInvalidArgument) {
  EXPECT_THAT(SelectRegion(testing::QuadGrid(2, 2), Blocks({})),
              StatusIs(absl::StatusCode::kInvalidArgument, "region.blocks is empty"));
}

// --- ShapeRegion ---

TEST(RegionShapeTest, ClosingFillsAnLShapedSelection) {
  const Mesh mesh = testing::QuadGrid(6, 6);
  auto cell = [](int i, int j) { return static_cast<Id>(i + 6 * j); };
  // An L: the bottom row (1..3, 1) and the left column (1, 2..3). (2, 2) touches it on two edges, then
  // (3, 2) and (2, 3), then (3, 3): the closing is the 3 x 3 square.
  std::vector<uint8_t> mask = Mask(36, {cell(1, 1), cell(2, 1), cell(3, 1), cell(1, 2), cell(1, 3)});
  EXPECT_EQ(Shape(mesh, 1.0, &mask), 4);
  std::vector<Id> square;
  for (int j = 1; j <= 3; ++j) {
    for (int i = 1; i <= 3; ++i) square.push_back(cell(i, j));
  }
  EXPECT_EQ(Selected(mask), square);
}

TEST(RegionShapeTest, ClosingFillsANotch) {
  const Mesh mesh = testing::QuadGrid(6, 6);
  auto cell = [](int i, int j) { return static_cast<Id>(i + 6 * j); };
  std::vector<Id> block;
  for (int j = 1; j <= 3; ++j) {
    for (int i = 1; i <= 4; ++i) {
      if (!(i == 2 && j == 3)) block.push_back(cell(i, j));
    }
  }
  std::vector<uint8_t> mask = Mask(36, block);
  EXPECT_EQ(Shape(mesh, 0.1, &mask), 1);
  EXPECT_TRUE(mask[cell(2, 3)]);
  EXPECT_EQ(Count(mask), 12);
}

TEST(RegionShapeTest, ConvexSelectionsAreLeftAlone) {
  const Mesh mesh = testing::QuadGrid(8, 8);
  std::vector<uint8_t> mask = SelectRegion(mesh, Box({2, 1, 0}, {7, 5, 0})).value();
  const std::vector<uint8_t> before = mask;
  EXPECT_EQ(Shape(mesh, 1.0, &mask), 0);
  EXPECT_EQ(mask, before);
  std::vector<uint8_t> none(64, 0);
  EXPECT_EQ(Shape(mesh, 1.0, &none), 0);
  EXPECT_EQ(Count(none), 0);
}

TEST(RegionShapeTest, DiagonalCellsAreJoinedByClosing) {
  // Cells 5 and 10 of a 4 x 4 grid touch only at node (2, 2). Cell 6 touches both on an edge each.
  const Mesh mesh = testing::QuadGrid(4, 4);
  std::vector<uint8_t> mask = Mask(16, {5, 10});
  EXPECT_EQ(Shape(mesh, 0.5, &mask), 1);  // cap 1: cell 6, then cell 9 would exceed it
  EXPECT_EQ(Selected(mask), (std::vector<Id>{5, 6, 10}));
  EXPECT_TRUE(SelectedFansAreContiguous(mesh, mask));
  mask = Mask(16, {5, 10});
  EXPECT_EQ(Shape(mesh, 1.0, &mask), 2);
  EXPECT_EQ(Selected(mask), (std::vector<Id>{5, 6, 9, 10}));
}

TEST(RegionShapeTest, GrowthCapZeroDropsTheSmallerFan) {
  const Mesh mesh = testing::QuadGrid(4, 4);
  std::vector<uint8_t> mask = Mask(16, {5, 10});
  EXPECT_EQ(Shape(mesh, 0.0, &mask), -1);  // equal fans: the one with the lower cell id stays
  EXPECT_EQ(Selected(mask), std::vector<Id>{5});
}

TEST(RegionShapeTest, ManifoldFillsTheSmallerGapAroundANode) {
  const Mesh mesh = Wheel(8, 2 * std::numbers::pi);
  ASSERT_OK(CheckValid(mesh));
  // Around node 0: runs {0} and {3}; gaps {1, 2} and {4..7}. No cell touches two selected ones, so
  // closing does nothing and the manifold step fills the smaller gap.
  std::vector<uint8_t> mask = Mask(8, {0, 3});
  EXPECT_EQ(Shape(mesh, 1.0, &mask), 2);
  EXPECT_EQ(Selected(mask), (std::vector<Id>{0, 1, 2, 3}));
  // Equal gaps {1, 2, 3} and {5, 6, 7}: the one with the lower cell id.
  mask = Mask(8, {0, 4});
  EXPECT_EQ(Shape(mesh, 2.0, &mask), 3);
  EXPECT_EQ(Selected(mask), (std::vector<Id>{0, 1, 2, 3, 4}));
  // Three runs: fill the two smaller of the three gaps.
  mask = Mask(8, {0, 2, 5});
  EXPECT_EQ(Shape(mesh, 1.0, &mask), 3);
  EXPECT_EQ(Selected(mask), (std::vector<Id>{0, 1, 2, 3, 4, 5}));
  EXPECT_TRUE(SelectedFansAreContiguous(mesh, mask));
}

TEST(RegionShapeTest, AnOpenFanFillsOnlyItsInteriorGap) {
  const Mesh mesh = Wheel(5, std::numbers::pi);  // node 0 on the boundary
  ASSERT_OK(CheckValid(mesh));
  std::vector<uint8_t> mask = Mask(5, {0, 3});
  EXPECT_EQ(Shape(mesh, 1.0, &mask), 2);
  EXPECT_EQ(Selected(mask), (std::vector<Id>{0, 1, 2, 3}));
  // The ends of an open fan are not gaps: {1, 2} is one fan already.
  mask = Mask(5, {1, 2});
  EXPECT_EQ(Shape(mesh, 1.0, &mask), 0);
  EXPECT_EQ(Selected(mask), (std::vector<Id>{1, 2}));
}

TEST(RegionShapeTest, APinchedNodeIsJudgedPerFan) {
  // Two quads meeting only at node 2: two open fans there, each one run, so nothing to repair.
  Mesh mesh;
  mesh.coords = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0, 2, 1, 0, 2, 2, 0, 1, 2, 0};
  mesh.cell2verts = {0, 1, 2, 3, 2, 4, 5, 6};
  mesh.cell_blocks = {1, 1};
  ASSERT_OK(CheckValid(mesh));
  std::vector<uint8_t> mask = {1, 1};
  EXPECT_EQ(Shape(mesh, 1.0, &mask), 0);
  EXPECT_EQ(mask, (std::vector<uint8_t>{1, 1}));
}

TEST(RegionShapeTest, GrowthCapDecidesBetweenFillingAndDropping) {
  const Mesh mesh = Wheel(8, 2 * std::numbers::pi);
  // Runs {0, 1, 2} and {5}; gaps {3, 4} and {6, 7}, two cells each.
  std::vector<uint8_t> mask = Mask(8, {0, 1, 2, 5});
  EXPECT_EQ(Shape(mesh, 0.25, &mask), -1);  // cap 1 < 2: drop the smaller fan
  EXPECT_EQ(Selected(mask), (std::vector<Id>{0, 1, 2}));
  mask = Mask(8, {0, 1, 2, 5});
  EXPECT_EQ(Shape(mesh, 0.5, &mask), 2);  // cap 2: fill {3, 4}
  EXPECT_EQ(Selected(mask), (std::vector<Id>{0, 1, 2, 3, 4, 5}));
}

TEST(RegionShapeTest, GrowthNeverExceedsTheCap) {
  const Mesh mesh = testing::QuadGrid(12, 12);
  std::mt19937 rng(7);
  for (double growth : {0.0, 0.1, 0.3}) {
    std::vector<uint8_t> mask(mesh.ncells());
    for (uint8_t& m : mask) m = rng() % 3 == 0;
    const int64_t before = Count(mask);
    const std::vector<uint8_t> start = mask;
    const int64_t net = Shape(mesh, growth, &mask);
    EXPECT_EQ(net, Count(mask) - before);
    int64_t added = 0;
    for (size_t c = 0; c < mask.size(); ++c) added += mask[c] && !start[c];
    EXPECT_LE(added, static_cast<int64_t>(std::floor(growth * before))) << growth;
    EXPECT_TRUE(SelectedFansAreContiguous(mesh, mask)) << growth;
  }
}

TEST(RegionShapeTest, ACheckerboardBecomesOneFanAtEveryNode) {
  const Mesh mesh = testing::QuadGrid(8, 8);
  for (double growth : {0.0, 0.25, 0.5, 1.0, 10.0}) {
    std::vector<uint8_t> mask(64, 0);
    for (int j = 1; j <= 6; ++j) {
      for (int i = 1; i <= 6; ++i) mask[i + 8 * j] = (i + j) % 2 == 0;
    }
    ASSERT_FALSE(SelectedFansAreContiguous(mesh, mask));
    Shape(mesh, growth, &mask);
    EXPECT_TRUE(SelectedFansAreContiguous(mesh, mask)) << growth;
    EXPECT_GT(Count(mask), 0) << growth;
  }
}

TEST(RegionShapeTest, RandomSelectionsOnIrregularNumberingsBecomeManifold) {
  for (uint64_t seed = 1; seed <= 6; ++seed) {
    const Mesh mesh = testing::Permute(testing::Perturb(testing::QuadGrid(15, 11), 0.2, seed), seed);
    std::mt19937 rng(static_cast<uint32_t>(seed));
    std::vector<uint8_t> mask(mesh.ncells());
    for (uint8_t& m : mask) m = rng() % 2;
    Shape(mesh, 0.5, &mask);
    EXPECT_TRUE(SelectedFansAreContiguous(mesh, mask)) << seed;
  }
}

TEST(RegionShapeTest, IsDeterministic) {
  const Mesh mesh = testing::Permute(testing::QuadGrid(20, 20), 3);
  std::mt19937 rng(11);
  std::vector<uint8_t> start(mesh.ncells());
  for (uint8_t& m : start) m = rng() % 3 == 0;
  std::vector<uint8_t> a = start, b = start;
  const int64_t na = Shape(mesh, 0.2, &a);
  const int64_t nb = Shape(mesh, 0.2, &b);
  EXPECT_EQ(na, nb);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, start);
}

TEST(RegionShapeTest, HexesGetClosing) {
  const Mesh mesh = testing::HexGrid(4, 4, 1);
  // An L of hexes in one layer: the corner hex (2, 2) shares two faces with it.
  std::vector<uint8_t> mask = Mask(16, {1 + 4 * 1, 2 + 4 * 1, 1 + 4 * 2});
  EXPECT_EQ(Shape(mesh, 1.0, &mask), 1);
  EXPECT_TRUE(mask[2 + 4 * 2]);
}

}  // namespace
}  // namespace meshadapt::core
