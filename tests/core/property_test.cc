// SPDX-License-Identifier: Apache-2.0
// Properties of validation and adjacency over families of built meshes (grids, perturbed, permuted, voxel
// shapes with holes): involutive facet matching, Euler characteristic, CSR consistency, invariance under
// renumbering.
#include <algorithm>
#include <array>
#include <functional>
#include <string>

#include "core/adjacency.h"
#include "core/quality.h"
#include "core/validate.h"
#include "gtest/gtest.h"
#include "tests/testing/mesh_builders.h"
#include "tests/testing/status_matchers.h"

namespace meshadapt::core {
namespace {

using namespace ::meshadapt::testing;  // NOLINT: builders read better unqualified here

struct Family {
  std::string name;
  std::function<Mesh()> build;
  int euler;            // V - E + F (quads) or V - E + F - C (hexes)
  int boundary_facets;  // expected count of unmatched facets
  double measure;       // expected area / volume
};

void PrintTo(const Family& family, std::ostream* os) { *os << family.name; }

std::vector<uint8_t> HollowColumn(int n) {  // n^3 voxels minus a column through the middle: a solid torus
  std::vector<uint8_t> mask(n * n * n, 1);
  for (int k = 0; k < n; ++k) mask[n / 2 + n * (n / 2 + n * k)] = 0;
  return mask;
}

std::vector<Family> Families() {
  return {
      {"quad_1x1", [] { return QuadGrid(1, 1); }, 1, 4, 1.0},
      {"quad_7x5", [] { return QuadGrid(7, 5); }, 1, 24, 35.0},
      {"quad_7x5_perturbed", [] { return Perturb(QuadGrid(7, 5), 0.2, 11); }, 1, 24, 35.0},
      {"quad_7x5_permuted", [] { return Permute(Perturb(QuadGrid(7, 5), 0.2, 12), 13); }, 1, 24, 35.0},
      {"quad_fine", [] { return QuadGrid(40, 30, 0.025); }, 1, 140, 0.75},
      {"hex_1x1x1", [] { return HexGrid(1, 1, 1); }, 1, 6, 1.0},
      {"hex_4x3x2", [] { return HexGrid(4, 3, 2); }, 1, 2 * (12 + 6 + 8), 24.0},
      {"hex_4x3x2_perturbed", [] { return Perturb(HexGrid(4, 3, 2), 0.2, 21); }, 1, 52, 24.0},
      {"hex_5x5x5_permuted", [] { return Permute(Perturb(HexGrid(5, 5, 5), 0.2, 22), 23); }, 1, 150, 125.0},
      // 5^3 minus a 1x1x5 column: 120 voxels; boundary 150 - 2 outer + 20 inner faces; genus 1.
      {"hex_torus", [] { return HexFromVoxels(5, 5, 5, HollowColumn(5)); }, 0, 168, 120.0},
      {"hex_torus_permuted", [] { return Permute(HexFromVoxels(5, 5, 5, HollowColumn(5)), 31); }, 0, 168, 120.0},
  };
}

class FamilyTest : public ::testing::TestWithParam<Family> {};

TEST_P(FamilyTest, Validates) {
  Mesh mesh = GetParam().build();
  ValidationReport report;
  EXPECT_OK(Validate(&mesh, &report));
  EXPECT_TRUE(report.warnings.empty());
  EXPECT_FALSE(report.reoriented);
}

TEST_P(FamilyTest, FacetMatchingIsAnInvolutionAcrossCells) {
  const Mesh mesh = GetParam().build();
  ASSERT_OK_AND_ASSIGN(std::vector<Id> facet2opp, BuildFacetAdjacency(mesh));
  const Id nf = FacetsPerCell(mesh.cell_type);
  int boundary = 0;
  for (Id f = 0; f < static_cast<Id>(facet2opp.size()); ++f) {
    const Id g = facet2opp[f];
    if (g == kNone) {
      ++boundary;
      continue;
    }
    ASSERT_EQ(facet2opp[g], f);
    ASSERT_NE(f / nf, g / nf);
    std::array<Id, 4> a{}, b{};
    FacetVerts(mesh, f, a.data());
    FacetVerts(mesh, g, b.data());
    std::sort(a.begin(), a.end());
    std::sort(b.begin(), b.end());
    ASSERT_EQ(a, b);
  }
  EXPECT_EQ(boundary, GetParam().boundary_facets);
}

TEST_P(FamilyTest, EulerCharacteristic) {
  const Mesh mesh = GetParam().build();
  ASSERT_OK_AND_ASSIGN(std::vector<Id> facet2opp, BuildFacetAdjacency(mesh));
  const int64_t nedges = BuildEdgeTable(mesh).nedges();
  int64_t nboundary = std::count(facet2opp.begin(), facet2opp.end(), kNone);
  const int64_t nfacets = (static_cast<int64_t>(facet2opp.size()) + nboundary) / 2;
  int64_t chi = mesh.nverts() - nedges;
  chi += mesh.cell_type == CellType::kQuad4 ? mesh.ncells() : nfacets - mesh.ncells();
  EXPECT_EQ(chi, GetParam().euler);
}

TEST_P(FamilyTest, EdgeTableAndVertexToCellsAgreeWithCells) {
  const Mesh mesh = GetParam().build();
  const EdgeTable edges = BuildEdgeTable(mesh);
  for (Id e = 1; e < edges.nedges(); ++e) {  // sorted, unique, lo < hi
    ASSERT_LT(edges.edge2verts[2 * e], edges.edge2verts[2 * e + 1]);
    ASSERT_LT(std::make_pair(edges.edge2verts[2 * e - 2], edges.edge2verts[2 * e - 1]),
              std::make_pair(edges.edge2verts[2 * e], edges.edge2verts[2 * e + 1]));
  }
  const Csr vert2cells = BuildVertexToCells(mesh);
  ASSERT_EQ(vert2cells.nrows(), mesh.nverts());
  int64_t total = 0;
  for (Id v = 0; v < mesh.nverts(); ++v) {
    for (Id c : vert2cells.row(v)) {
      const Id* cell = mesh.cell(c);
      ASSERT_NE(std::find(cell, cell + mesh.verts_per_cell(), v), cell + mesh.verts_per_cell());
      ++total;
    }
  }
  EXPECT_EQ(total, static_cast<int64_t>(mesh.cell2verts.size()));
}

TEST_P(FamilyTest, MeasureAndQuality) {
  const Mesh mesh = GetParam().build();
  EXPECT_NEAR(Measure(mesh), GetParam().measure, 1e-9 * GetParam().measure);
  const QualitySummary q = Summarize(ScaledJacobians(mesh));
  EXPECT_GT(q.min, 0.0);
  EXPECT_LE(q.max, 1.0);
}

TEST_P(FamilyTest, RenumberingKeepsCountsAndQuality) {
  const Mesh mesh = GetParam().build();
  for (uint64_t seed : {1, 2, 3}) {
    SCOPED_TRACE(seed);
    Mesh permuted = Permute(mesh, seed);
    EXPECT_OK(Validate(&permuted));
    EXPECT_EQ(BuildEdgeTable(permuted).nedges(), BuildEdgeTable(mesh).nedges());
    EXPECT_NEAR(Measure(permuted), Measure(mesh), 1e-9 * GetParam().measure);
    // Scaled Jacobian is invariant under a rotation of a cell's numbering.
    std::vector<double> a = ScaledJacobians(mesh), b = ScaledJacobians(permuted);
    std::sort(a.begin(), a.end());
    std::sort(b.begin(), b.end());
    for (size_t i = 0; i < a.size(); ++i) ASSERT_NEAR(a[i], b[i], 1e-12);
  }
}

INSTANTIATE_TEST_SUITE_P(Meshes, FamilyTest, ::testing::ValuesIn(Families()),
                         [](const ::testing::TestParamInfo<Family>& info) { return info.param.name; });

}  // namespace
}  // namespace meshadapt::core
