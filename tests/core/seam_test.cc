// SPDX-License-Identifier: Apache-2.0
// Coincident duplicate nodes: two parts meshed separately, side by side, their seam nodes duplicated.
// Validation reports the seam; coarsening a box that straddles it keeps every seam node matched.
#include <algorithm>
#include <memory>
#include <string>
#include <vector>

#include "core/coarsen.h"
#include "core/coincident.h"
#include "core/region_piece.h"
#include "core/size_field.h"
#include "core/validate.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "tests/testing/coarsen_checks.h"
#include "tests/testing/mesh_builders.h"
#include "tests/testing/status_matchers.h"

namespace meshadapt::testing {
namespace {

using ::testing::HasSubstr;

// `a` and a copy of `b` moved by `dx` along x, as one mesh: no node shared.
core::Mesh SideBySide(const core::Mesh& a, const core::Mesh& b, double dx) {
  core::Mesh m = a;
  const core::Id offset = a.nverts();
  for (core::Id v = 0; v < b.nverts(); ++v) {
    m.coords.insert(m.coords.end(), {b.coords[3 * v] + dx, b.coords[3 * v + 1], b.coords[3 * v + 2]});
  }
  for (core::Id id : b.cell2verts) m.cell2verts.push_back(id + offset);
  m.cell_blocks.insert(m.cell_blocks.end(), b.cell_blocks.begin(), b.cell_blocks.end());
  return m;
}

// Output nodes on the plane x == `x`, and how many of them have a coincident partner.
struct SeamCount {
  int64_t on_seam = 0, matched = 0;
};
SeamCount CountSeam(const core::Mesh& mesh, double x) {
  const core::CoincidentNodes coincident = core::FindCoincidentNodes(mesh);
  SeamCount count;
  for (core::Id v = 0; v < mesh.nverts(); ++v) {
    if (mesh.coords[3 * v] != x) continue;
    ++count.on_seam;
    count.matched += !coincident.vert_is_coincident.empty() && coincident.vert_is_coincident[v];
  }
  return count;
}

bool HasNote(const core::CoarsenDiagnostics& d, const std::string& text) {
  for (const std::string& note : d.notes) {
    if (note.find(text) != std::string::npos) return true;
  }
  return false;
}

TEST(SeamTest, ValidateReportsCoincidentNodesAsAWarning) {
  core::Mesh mesh = SideBySide(QuadGrid(12, 12), QuadGrid(12, 12), 12);
  // Float noise on one side (a coordinate written and read back): still the same point.
  mesh.coords[3 * (169 + 13 * 5)] += 1e-13;
  core::ValidationReport report;
  ASSERT_TRUE(core::Validate(&mesh, &report).ok());
  EXPECT_EQ(report.coincident_pairs, 13);
  EXPECT_EQ(report.first_coincident[0], 12);   // (12, 0) of the left grid
  EXPECT_EQ(report.first_coincident[1], 169);  // (0, 0) of the right one
  ASSERT_EQ(report.warnings.size(), 1u);
  EXPECT_THAT(report.warnings[0], HasSubstr("13 pair(s) of coincident nodes"));
  EXPECT_THAT(report.warnings[0], HasSubstr("nodes 12 and 169 at (12, 0, 0)"));
  // One part alone: no warning; nodes 1e-6 of the diagonal apart are not coincident.
  core::Mesh single = QuadGrid(12, 12);
  core::ValidationReport clean;
  ASSERT_TRUE(core::Validate(&single, &clean).ok());
  EXPECT_EQ(clean.coincident_pairs, 0);
  EXPECT_TRUE(clean.warnings.empty());
  core::Mesh apart = SideBySide(QuadGrid(12, 12), QuadGrid(12, 12), 12 + 3e-5);
  EXPECT_EQ(core::FindCoincidentNodes(apart).pairs, 0);
}

TEST(SeamTest, QuadCoarseningKeepsTheSeamMatchedOnBothSides) {
  const core::Mesh mesh = SideBySide(QuadGrid(16, 12), QuadGrid(16, 12), 16);
  const core::Region region = QuadBox(4, 1, 28, 11);
  const core::CoarsenResult r = CoarsenIn(mesh, region, 1);
  EXPECT_TRUE(MeetsCoarsenGuarantees(mesh, r.mesh, Selected(mesh, region)));
  const SeamCount seam = CountSeam(r.mesh, 16);
  EXPECT_EQ(seam.on_seam, 26);
  EXPECT_EQ(seam.matched, 26);
  EXPECT_TRUE(HasNote(r.diagnostics, "13 pair(s) of coincident nodes form a seam")) << r.diagnostics.notes[0];
  EXPECT_TRUE(HasNote(r.diagnostics, "kept matched on both sides"));
  // Both sides are still coarsened away from the seam.
  std::printf("[ figures ] quad seam: %d -> %d cells\n", mesh.ncells(), r.mesh.ncells());
  EXPECT_LE(r.mesh.ncells(), 283);  // measured 264 (-31%); 5 points of margin
  EXPECT_LT(CellsInBox(r.mesh, 4, 1, 13, 11), CellsInBox(mesh, 4, 1, 13, 11));
  EXPECT_LT(CellsInBox(r.mesh, 19, 1, 28, 11), CellsInBox(mesh, 19, 1, 28, 11));
}

// Region-only (core/region_piece.h): the region's piece holds one side of the seam only (the other grid
// shares no node with it), so only the whole mesh's search sees the seam; the piece's run keeps the same
// cells out and the stitched result, notes included, is Coarsen's.
TEST(SeamTest, RegionOnlyKeepsTheWholeMeshSeam) {
  const core::Mesh mesh = SideBySide(QuadGrid(40, 12), QuadGrid(16, 12), 40);
  core::CoarsenOptions options;
  options.region = QuadBox(26, 1, 40, 11);  // up to the seam at x = 40, this side only
  ASSERT_OK_AND_ASSIGN(const core::CoarsenResult whole, core::Coarsen(mesh, options));
  ASSERT_OK_AND_ASSIGN(const core::RegionPiece piece, core::CutRegionPiece(mesh, options));
  EXPECT_EQ(std::count(piece.options.piece->frozen_cells.begin(), piece.options.piece->frozen_cells.end(), 1), 24);
  ASSERT_OK_AND_ASSIGN(const core::CoarsenResult stitched, core::CoarsenRegionOnly(mesh, options));
  EXPECT_LT(whole.mesh.ncells(), mesh.ncells());
  EXPECT_TRUE(stitched.mesh == whole.mesh);
  EXPECT_TRUE(stitched.old_verts2new_verts == whole.old_verts2new_verts);
  EXPECT_TRUE(stitched.new_cells2old_cells == whole.new_cells2old_cells);
  EXPECT_EQ(stitched.diagnostics.notes, whole.diagnostics.notes);
  EXPECT_TRUE(HasNote(stitched.diagnostics, "kept matched on both sides"));
}

TEST(SeamTest, HexCoarseningKeepsTheSeamMatchedOnBothSides) {
  const core::Mesh mesh = SideBySide(HexGrid(12, 10, 8), HexGrid(12, 10, 8), 12);
  // The box spans both parts from end to end (a region touching the boundary needs no costly pillow).
  const core::Region region = BoxRegion(0, 0, 0, 24, 10, 8);
  const core::CoarsenResult r = CoarsenIn(mesh, region, 1);
  EXPECT_TRUE(MeetsCoarsenGuarantees(mesh, r.mesh, Selected(mesh, region)));
  const SeamCount seam = CountSeam(r.mesh, 12);
  EXPECT_EQ(seam.on_seam, 2 * 11 * 9);
  EXPECT_EQ(seam.matched, 2 * 11 * 9);
  EXPECT_TRUE(HasNote(r.diagnostics, "99 pair(s) of coincident nodes form a seam"));
  std::printf("[ figures ] hex seam: %d -> %d cells\n", mesh.ncells(), r.mesh.ncells());
  EXPECT_LE(r.mesh.ncells(), 1536);  // measured 1440 (-25%); 5 points of margin
}

TEST(SeamTest, SizeFieldCoarseningKeepsTheSeamMatchedToo) {
  const core::Mesh mesh = SideBySide(QuadGrid(16, 12), QuadGrid(16, 12), 16);
  core::CoarsenOptions options;
  auto field = std::make_shared<core::SizeField>();
  field->kind = core::SizeField::Kind::kBox;
  field->lo = {0, 0, 0};
  field->hi = {32, 12, 0};
  field->v_in = field->v_out = 4;
  options.size_field = field;
  options.levels = 2;
  const absl::StatusOr<core::CoarsenResult> r = core::Coarsen(mesh, options);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_TRUE(core::CheckValid(r->mesh).ok());
  const SeamCount seam = CountSeam(r->mesh, 16);
  EXPECT_EQ(seam.on_seam, 26);
  EXPECT_EQ(seam.matched, 26);
  std::printf("[ figures ] quad seam, size field: %d -> %d cells\n", mesh.ncells(), r->mesh.ncells());
  EXPECT_LE(r->mesh.ncells(), 91);  // measured 72 (-81%); 5 points of margin
}

}  // namespace
}  // namespace meshadapt::testing
