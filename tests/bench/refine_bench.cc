// SPDX-License-Identifier: Apache-2.0
// Refinement benchmarks (issue 19): one level of 3-refinement on a 1000 x 1000 quad grid with central squares
// of three sizes (the cost should grow with the cells produced), and the test meshes' figures. The counter
// s_per_cell is the wall time per produced cell (output cells that are not an unchanged input cell).
// Run: build/bin/meshadapt_refine_bench [--benchmark_repetitions=3]
#include <string>

#include "benchmark/benchmark.h"
#include "core/refine.h"
#include "tests/testing/gmsh_meshes.h"
#include "tests/testing/mesh_builders.h"

namespace meshadapt {
namespace {

core::Region Box(double x0, double y0, double x1, double y1) {
  core::Region r;
  r.lo = {x0, y0, 0};
  r.hi = {x1, y1, 0};
  return r;
}

void Run(benchmark::State& state, const core::Mesh& mesh, const core::Region& region, int levels) {
  core::RefineOptions options;
  options.region = region;
  options.levels = levels;
  options.input_validated = true;  // as the CLI and the server call it
  core::RefineDiagnostics last;
  for (auto _ : state) {
    absl::StatusOr<core::RefineResult> r = core::Refine(mesh, options);
    if (!r.ok()) {
      state.SkipWithError(std::string(r.status().message()).c_str());
      return;
    }
    last = r->diagnostics;
  }
  // Input cells left unchanged: those with exactly one output cell that is them (not refined, not templated).
  const double produced = static_cast<double>(last.output_cells) -
                          static_cast<double>(last.input_cells - (last.levels_run == 1 ? last.cells_refined + last.cells_templated : 0));
  state.counters["region_before"] = static_cast<double>(last.region_cells_before);
  state.counters["region_after"] = static_cast<double>(last.region_cells_after);
  state.counters["produced"] = produced;
  state.counters["min_sj"] = last.min_scaled_jacobian_after;
  state.counters["s_per_cell"] =
      benchmark::Counter(produced, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}

const core::Mesh& Grid1M() {
  static const core::Mesh* mesh = new core::Mesh(testing::QuadGrid(1000, 1000));
  return *mesh;
}

void BM_RefineGrid1M(benchmark::State& state) {
  const double half = static_cast<double>(state.range(0)) / 2;
  Run(state, Grid1M(), Box(500 - half, 500 - half, 500 + half, 500 + half), 1);
}
BENCHMARK(BM_RefineGrid1M)->Arg(125)->Arg(250)->Arg(500)->Unit(benchmark::kMillisecond);

void BM_RefineGrid64Box32(benchmark::State& state) {
  static const core::Mesh* mesh = new core::Mesh(testing::QuadGrid(64, 64));
  Run(state, *mesh, Box(16, 16, 48, 48), static_cast<int>(state.range(0)));
}
BENCHMARK(BM_RefineGrid64Box32)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);

void BM_RefineGmshRawPlate(benchmark::State& state) {
  Run(state, testing::GmshRawPlateWithHole(), Box(2.2, 0.2, 3.8, 1.8), static_cast<int>(state.range(0)));
}
BENCHMARK(BM_RefineGmshRawPlate)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace meshadapt

BENCHMARK_MAIN();
