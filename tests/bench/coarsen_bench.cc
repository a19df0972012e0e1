// SPDX-License-Identifier: Apache-2.0
// Coarsening benchmarks: one level on a 1000 x 1000 quad grid with central square regions of four sizes
// (the cost should grow linearly with the region), and the figures on the test meshes.
// Run: build/bin/meshadapt_coarsen_bench [--benchmark_repetitions=3]
#include <algorithm>
#include <chrono>

#include "benchmark/benchmark.h"
#include "core/coarsen.h"
#include "core/field_transfer.h"
#include "core/io/mesh_file.h"
#include "core/size_coarsen.h"
#include "core/size_field.h"
#include "tests/testing/gmsh_meshes.h"
#include "tests/testing/mesh_builders.h"
#include "tests/testing/size_checks.h"

namespace meshadapt {
namespace {

const core::Mesh& Grid1M() {
  static const core::Mesh* mesh = new core::Mesh(testing::QuadGrid(1000, 1000));
  return *mesh;
}

core::Region Box(double x0, double y0, double x1, double y1) {
  core::Region r;
  r.lo = {x0, y0, 0};
  r.hi = {x1, y1, 0};
  return r;
}

void Report(benchmark::State& state, const core::CoarsenDiagnostics& d) {
  state.counters["region_before"] = static_cast<double>(d.region_cells_before);
  state.counters["region_after"] = static_cast<double>(d.region_cells_after);
  state.counters["drop_pct"] = 100.0 * (1.0 - static_cast<double>(d.region_cells_after) / d.region_cells_before);
  state.counters["min_sj"] = d.min_scaled_jacobian_after;
  state.counters["local_levels"] =
      static_cast<double>(std::count(d.level_methods.begin(), d.level_methods.end(), "local"));
}

// Central square of side arg cells (arg^2 region cells) in the 1M grid; the second argument is the QUAD4
// method (0 both, the default; 1 dual pass only; 2 local simplification only).
void BM_CoarsenGrid1M(benchmark::State& state) {
  const double half = static_cast<double>(state.range(0)) / 2;
  core::CoarsenOptions options;
  options.region = Box(500 - half, 500 - half, 500 + half, 500 + half);
  options.quad_method = static_cast<core::CoarsenOptions::QuadMethod>(state.range(1));
  core::CoarsenDiagnostics last;
  for (auto _ : state) {
    absl::StatusOr<core::CoarsenResult> r = core::Coarsen(Grid1M(), options);
    if (!r.ok()) {
      state.SkipWithError(std::string(r.status().message()).c_str());
      break;
    }
    last = r->diagnostics;
  }
  Report(state, last);
}
BENCHMARK(BM_CoarsenGrid1M)->ArgsProduct({{125, 250, 375, 500}, {0, 1, 2}})->Unit(benchmark::kMillisecond);

const core::Mesh& Hex1M() {
  static const core::Mesh* mesh = new core::Mesh(testing::HexGrid(100, 100, 100));
  return *mesh;
}

// Central cube of side arg hexes in the 1M-hex grid, one level (three passes).
void BM_CoarsenHex1M(benchmark::State& state) {
  const double half = static_cast<double>(state.range(0)) / 2;
  core::CoarsenOptions options;
  options.region.lo = {50 - half, 50 - half, 50 - half};
  options.region.hi = {50 + half, 50 + half, 50 + half};
  core::CoarsenDiagnostics last;
  for (auto _ : state) {
    absl::StatusOr<core::CoarsenResult> r = core::Coarsen(Hex1M(), options);
    if (!r.ok()) {
      state.SkipWithError(std::string(r.status().message()).c_str());
      break;
    }
    last = r->diagnostics;
  }
  Report(state, last);
}
BENCHMARK(BM_CoarsenHex1M)->Arg(20)->Arg(30)->Arg(40)->Arg(50)->Unit(benchmark::kMillisecond)->Iterations(1);

// Field transfer after the BM_CoarsenHex1M coarsening of a central cube of side arg (one point field, one
// conservative cell field, one categorical): the time of FieldTransfer::Build plus the three fields, against
// the coarsening's (counter coarsen_ms, measured once).
void BM_TransferHex1M(benchmark::State& state) {
  const double half = static_cast<double>(state.range(0)) / 2;
  core::CoarsenOptions options;
  options.region.lo = {50 - half, 50 - half, 50 - half};
  options.region.hi = {50 + half, 50 + half, 50 + half};
  const core::Mesh& mesh = Hex1M();
  const auto start = std::chrono::steady_clock::now();
  absl::StatusOr<core::CoarsenResult> r = core::Coarsen(mesh, options);
  const double coarsen_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  if (!r.ok()) {
    state.SkipWithError(std::string(r.status().message()).c_str());
    return;
  }
  std::vector<core::Field> fields(3);
  fields[0] = {"T", core::FieldAssociation::kPoint, 1, core::CellFieldKind::kConservative, {}};
  fields[1] = {"rho", core::FieldAssociation::kCell, 1, core::CellFieldKind::kConservative, {}};
  fields[2] = {"mat", core::FieldAssociation::kCell, 1, core::CellFieldKind::kCategorical, {}};
  for (core::Id n = 0; n < mesh.nverts(); ++n) fields[0].values.push_back(mesh.coords[3 * n] + 2 * mesh.coords[3 * n + 1]);
  for (core::Id c = 0; c < mesh.ncells(); ++c) {
    fields[1].values.push_back(1.0 + 0.001 * (c % 1000));
    fields[2].values.push_back(c % 3);
  }
  int64_t changed = 0;
  for (auto _ : state) {
    absl::StatusOr<core::FieldTransfer> t =
        core::FieldTransfer::Build(mesh, r->mesh, r->old_verts2new_verts, r->new_cells2old_cells);
    if (!t.ok()) {
      state.SkipWithError(std::string(t.status().message()).c_str());
      break;
    }
    absl::StatusOr<std::vector<core::Field>> moved = core::TransferFields(*t, fields);
    benchmark::DoNotOptimize(moved);
    changed = t->changed_output_cells();
  }
  state.counters["coarsen_ms"] = coarsen_ms;
  state.counters["changed_out_cells"] = static_cast<double>(changed);
  Report(state, r->diagnostics);
}
BENCHMARK(BM_TransferHex1M)->Arg(20)->Arg(50)->Unit(benchmark::kMillisecond)->Iterations(3);

// QUAD4 benchmarks take (levels, method): method 0 both (the default), 1 the dual pass only, 2 local
// simplification only; the counter local_levels says how many levels kept the local result.
void Figures(benchmark::State& state, const core::Mesh& mesh, const core::Region& region, int levels, int method = 0) {
  core::CoarsenOptions options;
  options.region = region;
  options.levels = levels;
  options.quad_method = static_cast<core::CoarsenOptions::QuadMethod>(method);
  core::CoarsenDiagnostics last;
  for (auto _ : state) {
    absl::StatusOr<core::CoarsenResult> r = core::Coarsen(mesh, options);
    if (!r.ok()) {
      state.SkipWithError(std::string(r.status().message()).c_str());
      break;
    }
    last = r->diagnostics;
  }
  Report(state, last);
}

core::Mesh Data(const char* name) {
  return io::ReadMeshFile(std::string(MESHADAPT_TEST_DATA) + "/coarsen/" + name).value().mesh;
}

void BM_Hex40Box20(benchmark::State& state) {
  Figures(state, testing::HexGrid(40, 40, 40), [] {
    core::Region r;
    r.lo = {10, 10, 10};
    r.hi = {30, 30, 30};
    return r;
  }(), 1);
}
BENCHMARK(BM_Hex40Box20)->Unit(benchmark::kMillisecond);

// The round region: sphere r = 0.3 in a 40^3 unit grid (7208 cells), one level.
void BM_Hex40Sphere(benchmark::State& state) {
  core::Region r;
  r.kind = core::Region::Kind::kSphere;
  r.centre = {0.5, 0.5, 0.5};
  r.radius = 0.3;
  Figures(state, testing::HexGrid(40, 40, 40, 1.0 / 40), r, 1);
}
BENCHMARK(BM_Hex40Sphere)->Unit(benchmark::kMillisecond);

void BM_Hex64Box40(benchmark::State& state) {
  static const core::Mesh mesh = testing::HexGrid(64, 64, 64);
  core::Region r;
  r.lo = {12, 12, 12};
  r.hi = {52, 52, 52};
  Figures(state, mesh, r, static_cast<int>(state.range(0)));
}
BENCHMARK(BM_Hex64Box40)->Arg(1)->Unit(benchmark::kMillisecond)->Iterations(1);

// Extruded gmsh plate with a hole (16k hexes): an interior box, one through the thickness, the whole mesh.
void BM_HexPlate(benchmark::State& state) {
  static const core::Mesh mesh = Data("plate_hole_hex.msh");
  core::Region r;
  r.lo = {2.2, 0.3, state.range(0) == 0 ? 0.04 : -1};
  r.hi = {3.7, 1.7, state.range(0) == 0 ? 0.36 : 1};
  if (state.range(0) == 2) {
    r.lo = {-9, -9, -9};
    r.hi = {9, 9, 9};
  }
  Figures(state, mesh, r, 1);
}
BENCHMARK(BM_HexPlate)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);

void BM_Grid64Box32(benchmark::State& state) {
  Figures(state, testing::QuadGrid(64, 64), Box(16, 16, 48, 48), static_cast<int>(state.range(0)),
          static_cast<int>(state.range(1)));
}
BENCHMARK(BM_Grid64Box32)->ArgsProduct({{1, 2}, {0, 1, 2}})->Unit(benchmark::kMillisecond);

void BM_PlateInterior(benchmark::State& state) {
  static const core::Mesh mesh = Data("plate_hole.msh");
  Figures(state, mesh, Box(2.2, 0.2, 3.8, 1.8), static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
}
BENCHMARK(BM_PlateInterior)->ArgsProduct({{1, 2}, {0, 1, 2}})->Unit(benchmark::kMillisecond);

void BM_DiskInterior(benchmark::State& state) {
  static const core::Mesh mesh = Data("disk_hole.msh");
  Figures(state, mesh, Box(-0.9, -0.9, 0.9, 0.9), static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
}
BENCHMARK(BM_DiskInterior)->ArgsProduct({{1, 2}, {0, 1, 2}})->Unit(benchmark::kMillisecond);

void BM_PlateAroundHole(benchmark::State& state) {
  static const core::Mesh mesh = Data("plate_hole.msh");
  Figures(state, mesh, Box(0.4, 0.4, 1.6, 1.6), static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
}
BENCHMARK(BM_PlateAroundHole)->ArgsProduct({{1, 2}, {0, 1, 2}})->Unit(benchmark::kMillisecond);

void BM_PlateBoundaryCorner(benchmark::State& state) {
  static const core::Mesh mesh = Data("plate_hole.msh");
  Figures(state, mesh, Box(2.5, 0.0, 4.0, 2.0), static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
}
BENCHMARK(BM_PlateBoundaryCorner)->ArgsProduct({{1, 2}, {0, 1, 2}})->Unit(benchmark::kMillisecond);

void BM_LBracketArm(benchmark::State& state) {
  static const core::Mesh mesh = Data("l_bracket.msh");
  Figures(state, mesh, Box(1.3, 0.0, 3.0, 1.2), static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
}
BENCHMARK(BM_LBracketArm)->ArgsProduct({{1, 2}, {0, 1, 2}})->Unit(benchmark::kMillisecond);

// Meshes as users have them (gmsh on PATH, as in tests/core/quad_simplify_test.cc): raw blossom quads and
// quasi-structured quads (Algorithm 11), regions inside, cutting holes and touching the boundary.
void BM_GmshRawPlate(benchmark::State& state) {
  const core::Mesh& mesh = testing::GmshRawPlateWithHole();
  Figures(state, mesh, Box(2.2, 0.3, 3.7, 1.7), static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
}
BENCHMARK(BM_GmshRawPlate)->ArgsProduct({{1, 2}, {0, 1, 2}})->Unit(benchmark::kMillisecond);

void BM_GmshQuasiStructured(benchmark::State& state) {
  const core::Mesh& mesh = testing::GmshQuasiStructuredPlate();
  Figures(state, mesh, Box(2.2, 0.2, 3.4, 1.8), static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
}
BENCHMARK(BM_GmshQuasiStructured)->ArgsProduct({{1, 2}, {0, 1, 2}})->Unit(benchmark::kMillisecond);

void BM_GmshPerforated(benchmark::State& state) {
  const core::Mesh& mesh = testing::GmshRawPerforatedPlate();
  Figures(state, mesh, Box(0.5, 0.3, 2.4, 1.7), static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
}
BENCHMARK(BM_GmshPerforated)->ArgsProduct({{1, 2}, {0, 1, 2}})->Unit(benchmark::kMillisecond);

void BM_GmshLBracketArm(benchmark::State& state) {
  const core::Mesh& mesh = testing::GmshRawLBracket();
  Figures(state, mesh, Box(1.6, 0.0, 3.0, 1.2), static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
}
BENCHMARK(BM_GmshLBracketArm)->ArgsProduct({{1, 2}, {0, 1, 2}})->Unit(benchmark::kMillisecond);

// Issue 17's size-field cases (tests/core/size_fit_test.cc): CoarsenToSize, 8 levels at most, until the fit
// stops improving. Counters: levels run, output cells, shares within 2x and within [0.7, 1.4] of the
// target (tests/testing/size_checks.h), min scaled Jacobian. Arg: 0 raw plate with a hole (about 10k
// quads), 1 extruded L-bracket (11304 hexes), 2 octree-template hexes.
void BM_SizeFit(benchmark::State& state) {
  using Source = core::ThresholdField::Source;
  static const core::Mesh* bracket = new core::Mesh(
      io::ReadMeshFile(std::string(MESHADAPT_TEST_DATA) + "/coarsen/l_bracket_hex.msh").value().mesh);
  static const core::Mesh* octree = new core::Mesh(testing::OctreeTransitionHex(4, 4, 2, 8));
  const core::Mesh* mesh = nullptr;
  core::SizeField field;
  switch (state.range(0)) {
    case 0:
      mesh = &testing::GmshRawPlateWithHole10k();
      field = testing::MakeThreshold(Source::kPoints, {2, 1, 0}, 0.3, 1.5, 0.04, 0.16);
      break;
    case 1:
      mesh = bracket;
      field = testing::MakeThreshold(Source::kPoints, {0.6, 2.4, 0.2}, 0.4, 1.2, 0.07, 0.16);
      break;
    default:
      mesh = octree;
      field = testing::MakeThreshold(Source::kBox, {}, 0, 1, 2.2, 1, {2, 2, 10}, {14, 14, 16});
  }
  core::CoarsenOptions options;
  options.levels = 8;
  core::CoarsenResult last;
  for (auto _ : state) {
    absl::StatusOr<core::CoarsenResult> r = core::CoarsenToSize(*mesh, field, options);
    if (!r.ok()) {
      state.SkipWithError(std::string(r.status().message()).c_str());
      break;
    }
    last = *std::move(r);
  }
  const testing::SizeShares shares =
      testing::MeasureSizeShares(*mesh, field, last.mesh, last.new_cells2old_cells);
  state.counters["levels"] = last.diagnostics.levels_run;
  state.counters["cells_before"] = static_cast<double>(mesh->ncells());
  state.counters["cells_after"] = static_cast<double>(last.mesh.ncells());
  state.counters["within_2x_pct"] = 100 * shares.within_2x;
  state.counters["within_band_pct"] = 100 * shares.within_band;
  state.counters["min_sj"] = last.diagnostics.min_scaled_jacobian_after;
}
BENCHMARK(BM_SizeFit)->DenseRange(0, 2)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace meshadapt

BENCHMARK_MAIN();
