// SPDX-License-Identifier: Apache-2.0
// Hex doublets: detection and their removal by pillowing (core/hex_doublet.h).
#include "core/hex_doublet.h"

#include <numeric>
#include <vector>

#include "core/adjacency.h"
#include "gtest/gtest.h"
#include "tests/testing/mesh_builders.h"

namespace meshadapt::core {
namespace {

// A 2 x 2 square split into two quads that share the two edges at an inner node v (a quad doublet),
// extruded one layer: two hexes sharing the two faces around the edge above v.
Mesh ExtrudedDoublet() {
  Mesh mesh;
  mesh.cell_type = CellType::kHex8;
  const double xy[5][2] = {{0, 0}, {2, 0}, {2, 2}, {0, 2}, {1.2, 0.8}};  // A B C D v
  for (double z : {0.0, 1.0}) {
    for (const auto& p : xy) mesh.coords.insert(mesh.coords.end(), {p[0], p[1], z});
  }
  for (const std::vector<Id>& q : {std::vector<Id>{0, 1, 2, 4}, std::vector<Id>{0, 4, 2, 3}}) {
    for (Id v : q) mesh.cell2verts.push_back(v);
    for (Id v : q) mesh.cell2verts.push_back(v + 5);
    mesh.cell_blocks.push_back(1);
  }
  return mesh;
}

PassResult AsPassResult(const Mesh& mesh) {
  PassResult r;
  r.mesh = mesh;
  r.cell_roles.assign(mesh.ncells(), CellRole::kTransition);
  r.vert_locked.assign(mesh.nverts(), 0);
  r.vert2input.resize(mesh.nverts());
  std::iota(r.vert2input.begin(), r.vert2input.end(), 0);
  r.input2output = r.vert2input;
  r.cell2input.resize(mesh.ncells());
  std::iota(r.cell2input.begin(), r.cell2input.end(), 0);
  return r;
}

TEST(HexDoubletTest, FindsTwoHexesSharingTwoFaces) {
  const Mesh mesh = ExtrudedDoublet();
  const std::vector<HexDoublet> d = FindHexDoublets(mesh, BuildFacetAdjacency(mesh).value());
  ASSERT_EQ(d.size(), 1u);
  EXPECT_EQ(d[0].a, 0);
  EXPECT_EQ(d[0].b, 1);
  EXPECT_EQ(d[0].shared, 2);
  const Mesh grid = testing::HexGrid(3, 3, 3);
  EXPECT_TRUE(FindHexDoublets(grid, BuildFacetAdjacency(grid).value()).empty());
}

// The second hex is pillowed on its two shared faces (its other faces are on the mesh boundary): four
// conforming hexes, no doublet left, new cells transition cells on the pillowed hex, new nodes free.
TEST(HexDoubletTest, PillowingRemovesTheDoublet) {
  PassResult r = AsPassResult(ExtrudedDoublet());
  EXPECT_EQ(PillowHexDoublets(&r, nullptr), 1);
  EXPECT_EQ(r.mesh.ncells(), 4);
  const absl::StatusOr<std::vector<Id>> adj = BuildFacetAdjacency(r.mesh);
  ASSERT_TRUE(adj.ok()) << adj.status();
  EXPECT_TRUE(FindHexDoublets(r.mesh, *adj).empty());
  EXPECT_EQ(r.cell_roles.size(), 4u);
  EXPECT_EQ(r.cell2input, (std::vector<Id>{0, 1, 1, 1}));
  EXPECT_EQ(r.vert_locked.size(), static_cast<size_t>(r.mesh.nverts()));
  EXPECT_EQ(r.vert2input.size(), static_cast<size_t>(r.mesh.nverts()));
  EXPECT_EQ(r.vert2input.back(), kNone);
}

TEST(HexDoubletTest, NothingToDoOnAGrid) {
  PassResult r = AsPassResult(testing::HexGrid(2, 2, 2));
  const Mesh before = r.mesh;
  EXPECT_EQ(PillowHexDoublets(&r, nullptr), 0);
  EXPECT_EQ(r.mesh, before);
}

}  // namespace
}  // namespace meshadapt::core
