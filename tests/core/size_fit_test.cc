// SPDX-License-Identifier: Apache-2.0
// Size fields on the meshes users have (issue 17): a raw gmsh plate with a hole, an extruded gmsh hex part
// and an octree-template hex mesh, coarsened to a Threshold field until the fit stops improving. The
// shares are measured here (tests/testing/size_checks.h), not taken from the report.
#include <chrono>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "core/quality.h"
#include "core/size_coarsen.h"
#include "core/size_field.h"
#include "gtest/gtest.h"
#include "core/io/mesh_file.h"
#include "tests/testing/coarsen_checks.h"
#include "tests/testing/gmsh_meshes.h"
#include "tests/testing/mesh_builders.h"
#include "tests/testing/size_checks.h"

namespace meshadapt::core {
namespace {

using ::meshadapt::testing::MeetsCoarsenGuarantees;
using ::meshadapt::testing::SizeShares;

using Source = ThresholdField::Source;

struct FitRun {
  CoarsenResult result;
  std::vector<SizeLevelGain> gains;
  SizeShares before, after;
  double ms = 0;
};

// CoarsenToSize with 8 levels; checks the guarantees against the first level's region and prints the
// figures (the test names them in its comment).
FitRun RunAndCheck(const char* name, const Mesh& mesh, const SizeField& field) {
  FitRun run;
  const std::vector<double> sizes = CellSizes(mesh);
  std::vector<Id> identity(mesh.ncells());
  for (Id c = 0; c < mesh.ncells(); ++c) identity[c] = c;
  const MarkOptions mark = DefaultMarkOptions(mesh.cell_type);
  const std::vector<uint8_t> first = MarkForCoarsening(mesh, TargetSizes(field, mesh, mesh, identity), sizes, {}, mark);
  CoarsenOptions options;
  options.levels = 8;
  const auto start = std::chrono::steady_clock::now();
  absl::StatusOr<CoarsenResult> r = CoarsenToSize(mesh, field, options, nullptr, &run.gains);
  run.ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  EXPECT_TRUE(r.ok()) << r.status();
  if (!r.ok()) return run;
  run.result = *std::move(r);
  const CoarsenDiagnostics& d = run.result.diagnostics;
  EXPECT_TRUE(MeetsCoarsenGuarantees(mesh, run.result.mesh, first));
  EXPECT_EQ(d.region_cells_before, std::count(first.begin(), first.end(), 1));
  run.before = testing::MeasureInputShares(mesh, field);
  run.after = testing::MeasureSizeShares(mesh, field, run.result.mesh, run.result.new_cells2old_cells, first);
  // The run's own per-level figures agree with the independent measure.
  if (!run.gains.empty()) {
    EXPECT_NEAR(run.gains.front().before.within_2x, run.before.within_2x, 1e-12);
    const SizeLevelGain* last_kept = nullptr;
    for (const SizeLevelGain& g : run.gains) last_kept = g.kept ? &g : last_kept;
    if (last_kept) {
      EXPECT_NEAR(last_kept->after.within_2x, run.after.within_2x, 1e-12);
    }
  }
  std::string regions;
  if (d.size_fit) {
    for (int64_t n : d.size_fit->level_region_cells) absl::StrAppend(&regions, " ", n);
  }
  std::printf("[ figures ] %s: %d -> %d cells, %d levels (regions%s), %.0f ms, min SJ %.3f; before: %s; after: %s\n",
              name, mesh.ncells(), run.result.mesh.ncells(), d.levels_run, regions.c_str(), run.ms,
              d.min_scaled_jacobian_after, run.before.ToString().c_str(), run.after.ToString().c_str());
  for (const std::string& note : d.notes) {
    if (note.find("size fit") != std::string::npos) std::printf("[ figures ]   %s\n", note.c_str());
  }
  return run;
}

// Issue 17's case on a raw blossom plate with a hole (4 x 2, hole r 0.3 at (1, 1), h 0.03: about 10k
// quads, cells about 0.028), `--size-threshold "0.3,1.5,0.04,0.16;points=2,1,0"`. Measured: 10050 -> 1138
// cells in 2 levels (the second gains 1 point in the band), 99.9% of the cells within 2x of their target
// and 99.5% within [0.7, 1.4] (before: 8.6% and 1.6%), min scaled Jacobian 0.50 (the engine's floor 0.3).
// Marking at ratio 2 instead of sqrt(2): 99.5% and 65.2% (L-bracket 71.9% / 19.7%, octree 96.6% / 59.6%).
TEST(SizeFitTest, RawPlateWithHoleThreshold) {
  const Mesh& mesh = testing::GmshRawPlateWithHole10k();
  ASSERT_GT(mesh.ncells(), 9500);
  ASSERT_LT(mesh.ncells(), 10500);
  const SizeField field = testing::MakeThreshold(Source::kPoints, {2, 1, 0}, 0.3, 1.5, 0.04, 0.16);
  const FitRun run = RunAndCheck("raw plate with hole", mesh, field);
  EXPECT_GE(run.after.within_2x, 0.95);
  EXPECT_GE(run.after.within_band, 0.94);
  EXPECT_GE(run.result.diagnostics.min_scaled_jacobian_after, 0.3);
  EXPECT_LE(run.result.diagnostics.levels_run, 4);
}

// The extruded gmsh L-bracket (tests/data/coarsen/l_bracket_hex.geo: blossom quads, h 0.07, 8 layers of
// 0.05: 11304 hexes, cells about 0.063), a Threshold from the bolt hole: 0.07 within 0.4, 0.16 from 1.2.
// Measured: 11304 -> 5148 cells in one level (the next marks nothing: every cell made by it is within
// sqrt(2) of its target), 83.9% within 2x and 25.9% within [0.7, 1.4] (before: 26.1%, 10.8%), min scaled
// Jacobian 0.23. A dual level doubles the size, so the band is out of reach where the target is not 2^k
// times the size.
TEST(SizeFitTest, ExtrudedHexLBracketThreshold) {
  const Mesh mesh = io::ReadMeshFile(std::string(MESHADAPT_TEST_DATA) + "/coarsen/l_bracket_hex.msh").value().mesh;
  const SizeField field = testing::MakeThreshold(Source::kPoints, {0.6, 2.4, 0.2}, 0.4, 1.2, 0.07, 0.16);
  const FitRun run = RunAndCheck("extruded L-bracket", mesh, field);
  EXPECT_GE(run.after.within_2x, 0.79);
  EXPECT_GT(run.result.diagnostics.min_scaled_jacobian_after, 0.2);
}

// The octree-template hex mesh (16 x 16, 2 coarse layers of size 2, the two template layers, 8 fine
// layers of unit cubes), a Threshold to a box over the middle of the fine part asking for 2.2 there, 1 from
// 1 cell away. Measured: 2752 -> 1798 cells in one level, 100% within 2x and 75.0% within [0.7, 1.4]
// (before: 68.6%, 43.6%), min scaled Jacobian 0.41.
TEST(SizeFitTest, OctreeTemplateHexThreshold) {
  const Mesh mesh = testing::OctreeTransitionHex(4, 4, 2, 8);
  const SizeField field = testing::MakeThreshold(Source::kBox, {}, 0, 1, 2.2, 1, {2, 2, 10}, {14, 14, 16});
  const FitRun run = RunAndCheck("octree-template hex", mesh, field);
  EXPECT_GE(run.after.within_2x, 0.95);
  EXPECT_GT(run.result.diagnostics.min_scaled_jacobian_after, 0.35);
}

}  // namespace
}  // namespace meshadapt::core
