// SPDX-License-Identifier: Apache-2.0
// Property tests of regions of any shape: random spheres (discs) and boxes, fixed seeds, on each mesh
// family as users have them (a perturbed grid, a raw gmsh part -- extruded for hexes -- and a 2:1
// template mesh), QUAD4 and HEX8. Every result meets every guarantee for the region given, never has more
// region cells than before, removes at least the measured share less 5 points, and is the same twice.
#include <algorithm>
#include <array>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include "core/coarsen.h"
#include "gtest/gtest.h"
#include "tests/testing/coarsen_checks.h"
#include "tests/testing/gmsh_meshes.h"
#include "tests/testing/mesh_builders.h"

namespace meshadapt::core {
namespace {

using ::meshadapt::testing::CoarsenIn;
using ::meshadapt::testing::Drop;
using ::meshadapt::testing::ExpectSameDiagnostics;
using ::meshadapt::testing::MeetsCoarsenGuarantees;
using ::meshadapt::testing::Selected;

// A small plate with a hole (raw Blossom quads, no subdivision), meshed by gmsh; `layers` > 0 extrudes it
// into that many hex layers of 0.1.
Mesh GmshPart(int layers) {
  std::string geo =
      "SetFactory(\"OpenCASCADE\");\nRectangle(1) = {0, 0, 0, 2, 1.2};\nDisk(2) = {0.5, 0.6, 0, 0.2};\n"
      "BooleanDifference{ Surface{1}; Delete; }{ Surface{2}; Delete; }\nMesh.Algorithm = 6;\n"
      "Mesh.RecombineAll = 1;\nMesh.SubdivisionAlgorithm = 0;\nMesh.CharacteristicLengthMax = 0.1;\n";
  if (layers > 0) {
    geo += "Recombine Surface{1};\nExtrude {0, 0, " + std::to_string(0.1 * layers) + "} { Surface{1}; Layers{" +
           std::to_string(layers) + "}; Recombine; }\n";
  }
  absl::StatusOr<Mesh> mesh =
      testing::MeshWithGmsh(layers > 0 ? "region_part_hex" : "region_part", geo, layers > 0 ? 3 : 2);
  EXPECT_TRUE(mesh.ok()) << mesh.status();
  return mesh.ok() ? *std::move(mesh) : Mesh();
}

std::array<double, 6> Bounds(const Mesh& mesh) {
  std::array<double, 6> b = {1e300, 1e300, 1e300, -1e300, -1e300, -1e300};
  for (Id v = 0; v < mesh.nverts(); ++v) {
    for (int k = 0; k < 3; ++k) {
      b[k] = std::min(b[k], mesh.coords[3 * v + k]);
      b[3 + k] = std::max(b[3 + k], mesh.coords[3 * v + k]);
    }
  }
  return b;
}

// Case i of a family: even i a sphere (disc), odd i a box, inside the mesh's bounding box, drawn from a
// generator seeded per family (the same regions on every run and platform: only integers are drawn).
Region RandomRegion(const Mesh& mesh, std::mt19937* rng, int i) {
  const std::array<double, 6> b = Bounds(mesh);
  const int dims = mesh.cell_type == CellType::kHex8 ? 3 : 2;
  auto at = [&](int k, int lo_pct, int hi_pct) {
    const int pct = lo_pct + static_cast<int>((*rng)() % static_cast<uint32_t>(hi_pct - lo_pct + 1));
    return b[k] + (b[3 + k] - b[k]) * pct / 100.0;
  };
  double extent = 1e300;
  for (int k = 0; k < dims; ++k) extent = std::min(extent, b[3 + k] - b[k]);
  Region region;
  if (i % 2 == 0) {
    region.kind = Region::Kind::kSphere;
    for (int k = 0; k < dims; ++k) region.centre[k] = at(k, 30, 70);
    region.radius = extent * (20 + static_cast<int>((*rng)() % 16)) / 100.0;
  } else {
    for (int k = 0; k < dims; ++k) {
      region.lo[k] = at(k, 10, 45);
      region.hi[k] = region.lo[k] + (b[3 + k] - b[k]) * (30 + static_cast<int>((*rng)() % 26)) / 100.0;
    }
  }
  return region;
}

struct Family {
  const char* name;
  std::function<Mesh()> build;
  uint32_t seed;
  std::vector<double> drops;  // measured per case (1 - region cells after / before)
};

void CheckFamily(const Family& f) {
  const Mesh mesh = f.build();
  ASSERT_GT(mesh.ncells(), 0);
  std::mt19937 rng(f.seed);
  for (size_t i = 0; i < f.drops.size(); ++i) {
    const Region region = RandomRegion(mesh, &rng, static_cast<int>(i));
    SCOPED_TRACE(std::string(f.name) + " case " + std::to_string(i) + (i % 2 ? " box lo " : " sphere ") +
                 ::testing::PrintToString(i % 2 ? region.lo : region.centre) + " " +
                 ::testing::PrintToString(i % 2 ? region.hi : std::array<double, 3>{region.radius, 0, 0}));
    const CoarsenResult a = CoarsenIn(mesh, region);
    EXPECT_GT(a.diagnostics.region_cells_before, 0);
    EXPECT_LE(a.diagnostics.region_cells_after, a.diagnostics.region_cells_before);
    EXPECT_LE(a.mesh.ncells(), mesh.ncells());
    EXPECT_GE(Drop(a.diagnostics), f.drops[i] - 0.05) << a.diagnostics.region_cells_after;
    EXPECT_TRUE(MeetsCoarsenGuarantees(mesh, a.mesh, Selected(mesh, region)));
    const CoarsenResult b = CoarsenIn(mesh, region);
    EXPECT_EQ(a.mesh.coords, b.mesh.coords);
    EXPECT_EQ(a.mesh.cell2verts, b.mesh.cell2verts);
    EXPECT_EQ(a.mesh.cell_blocks, b.mesh.cell_blocks);
    ExpectSameDiagnostics(a.diagnostics, b.diagnostics);
  }
}

TEST(RegionPropertyTest, QuadGrid) {
  CheckFamily({"quad grid",
               [] { return testing::Perturb(testing::QuadGrid(20, 20), 0.1, 3); },
               21,
               {0.551, 0.443, 0.532, 0.586}});
}
TEST(RegionPropertyTest, QuadGmshPart) {
  CheckFamily({"quad gmsh part", [] { return GmshPart(0); }, 22, {0.458, 0.500, 0.587, 0.419}});
}
TEST(RegionPropertyTest, QuadtreeTemplate) {
  CheckFamily({"quadtree", [] { return testing::QuadtreeQuad(4, 3, 8); }, 23, {0.489, 0.500, 0.511, 0.167}});
}
TEST(RegionPropertyTest, HexGrid) {
  CheckFamily({"hex grid", [] { return testing::HexGrid(10, 10, 10); }, 31, {0.090, 0.675, 0.183, 0.542}});
}
TEST(RegionPropertyTest, HexExtrudedGmshPart) {
  CheckFamily({"hex extruded part", [] { return GmshPart(10); }, 32, {0.099, 0.542, 0.329, 0.371}});
}
TEST(RegionPropertyTest, OctreeTemplate) {
  CheckFamily({"octree", [] { return testing::OctreeTransitionHex(3, 3, 2, 6); }, 33, {0.000, 0.481, 0.020, 0.194}});
}

// A sphere through a 4-layer extruded gmsh part (the region meets both faces; 292 cells): the gate backs out
// the pairs at its outermost cells, and the level is rerun with a layer peeled off one side. Measured -17.8%
// (-7.5% before the backouts counted as a near miss), min scaled Jacobian 0.50. CLI: the part's .geo text
// (GmshPart(4)) meshed with `gmsh -3 part.geo -format msh41 -o part.msh`, then
// `meshadapt coarsen part.msh out.msh --sphere 1.35,0.6,0.2,0.45`.
TEST(RegionShapeTest, SphereThroughExtrudedPart) {
  const Mesh mesh = GmshPart(4);
  Region sphere;
  sphere.kind = Region::Kind::kSphere;
  sphere.centre = {1.35, 0.6, 0.2};
  sphere.radius = 0.45;
  const CoarsenResult r = CoarsenIn(mesh, sphere);
  EXPECT_EQ(r.diagnostics.region_cells_before, 292);
  EXPECT_GE(Drop(r.diagnostics), 0.13) << r.diagnostics.region_cells_after;
  EXPECT_GE(r.diagnostics.min_scaled_jacobian_after, 0.45);
  EXPECT_TRUE(MeetsCoarsenGuarantees(mesh, r.mesh, Selected(mesh, sphere)));
  ASSERT_FALSE(r.diagnostics.notes.empty());
  EXPECT_NE(r.diagnostics.notes.back().find("region trimmed by"), std::string::npos) << r.diagnostics.notes.back();
}

}  // namespace
}  // namespace meshadapt::core
