// SPDX-License-Identifier: Apache-2.0
// Benchmarks of the foundation on a 1M-hex mesh: MSH 4.1 binary read, validation, adjacency (with a plain
// std::sort of face keys as the in-run baseline), and peak scratch memory of adjacency per hex.
// Run: build/bin/meshadapt_bench [--benchmark_repetitions=5 --benchmark_report_aggregates_only=true]
#include <malloc.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cstdlib>
#include <filesystem>
#include <new>

#include "benchmark/benchmark.h"
#include "core/adjacency.h"
#include "core/io/mesh_file.h"
#include "core/reference_cell.h"
#include "core/validate.h"
#include "tests/testing/mesh_builders.h"

// Heap accounting for the peak-memory counter: every allocation in this binary goes through here.
namespace {
std::atomic<int64_t> g_live_bytes{0};
std::atomic<int64_t> g_peak_bytes{0};
void* CountedAlloc(size_t n) {
  void* p = std::malloc(n == 0 ? 1 : n);
  if (!p) throw std::bad_alloc();
  const int64_t live = g_live_bytes += static_cast<int64_t>(malloc_usable_size(p));
  int64_t peak = g_peak_bytes.load();
  while (live > peak && !g_peak_bytes.compare_exchange_weak(peak, live)) {
  }
  return p;
}
void CountedFree(void* p) {
  if (!p) return;
  g_live_bytes -= static_cast<int64_t>(malloc_usable_size(p));
  std::free(p);
}
}  // namespace
void* operator new(size_t n) { return CountedAlloc(n); }
void* operator new[](size_t n) { return CountedAlloc(n); }
void operator delete(void* p) noexcept { CountedFree(p); }
void operator delete[](void* p) noexcept { CountedFree(p); }
void operator delete(void* p, size_t) noexcept { CountedFree(p); }
void operator delete[](void* p, size_t) noexcept { CountedFree(p); }

namespace meshadapt {
namespace {

constexpr int kN = 100;  // 100^3 = 1M hexes

const core::Mesh& Hexes() {
  static const core::Mesh* mesh = new core::Mesh(testing::HexGrid(kN, kN, kN));
  return *mesh;
}

// A renumbered copy: neighbours far apart in memory, the worst case for locality.
const core::Mesh& ShuffledHexes() {
  static const core::Mesh* mesh = new core::Mesh(testing::Permute(Hexes(), 7));
  return *mesh;
}

const std::string& MshPath() {
  static const std::string* path = [] {
    auto* p = new std::string((std::filesystem::temp_directory_path() / "meshadapt_bench_1m_hex.msh").string());
    io::MeshFile file;
    file.mesh = Hexes();
    const absl::Status s = io::WriteMeshFile(*p, file, {.encoding = io::Encoding::kBinary, .gmsh_version = "4.1"});
    if (!s.ok()) std::abort();
    return p;
  }();
  return *path;
}

void BM_ReadMsh41Binary(benchmark::State& state) {
  const std::string& path = MshPath();
  const int64_t bytes = static_cast<int64_t>(std::filesystem::file_size(path));
  for (auto _ : state) {
    absl::StatusOr<io::MeshFile> file = io::ReadMeshFile(path);
    if (!file.ok()) state.SkipWithError(std::string(file.status().message()).c_str());
    benchmark::DoNotOptimize(file);
  }
  state.SetBytesProcessed(bytes * state.iterations());
  state.counters["file_MB"] = static_cast<double>(bytes) / 1e6;
}

void BM_Validate(benchmark::State& state) {
  core::Mesh mesh = Hexes();
  for (auto _ : state) {
    const absl::Status s = core::Validate(&mesh);
    if (!s.ok()) state.SkipWithError(std::string(s.message()).c_str());
  }
  state.SetItemsProcessed(mesh.ncells() * state.iterations());
}

void FacetAdjacency(benchmark::State& state, const core::Mesh& mesh) {
  int64_t peak_extra = 0;
  for (auto _ : state) {
    const int64_t before = g_live_bytes.load();
    g_peak_bytes = before;
    absl::StatusOr<std::vector<core::Id>> facet2opp = core::BuildFacetAdjacency(mesh);
    peak_extra = g_peak_bytes.load() - before;
    benchmark::DoNotOptimize(facet2opp);
  }
  state.SetItemsProcessed(mesh.ncells() * state.iterations());
  state.counters["peak_bytes_per_hex"] = static_cast<double>(peak_extra) / mesh.ncells();
}
void BM_FacetAdjacency(benchmark::State& state) { FacetAdjacency(state, Hexes()); }
void BM_FacetAdjacencyShuffled(benchmark::State& state) { FacetAdjacency(state, ShuffledHexes()); }

// The baseline the bucketed build is measured against: sort (sorted key, facet) records of all faces.
void BM_FacetKeysStdSortBaseline(benchmark::State& state) {
  const core::Mesh& mesh = Hexes();
  using Record = std::pair<std::array<core::Id, 4>, core::Id>;
  std::vector<Record> records(static_cast<size_t>(mesh.ncells()) * 6);
  for (auto _ : state) {
    for (core::Id c = 0; c < mesh.ncells(); ++c) {
      for (int lf = 0; lf < 6; ++lf) {
        Record& r = records[6 * c + lf];
        for (int i = 0; i < 4; ++i) r.first[i] = mesh.cell(c)[core::Hex8::kFacet2Verts[lf][i]];
        std::sort(r.first.begin(), r.first.end());
        r.second = 6 * c + lf;
      }
    }
    std::sort(records.begin(), records.end());
    benchmark::DoNotOptimize(records.data());
  }
  state.SetItemsProcessed(mesh.ncells() * state.iterations());
}

void BM_EdgeTable(benchmark::State& state) {
  const core::Mesh& mesh = Hexes();
  for (auto _ : state) benchmark::DoNotOptimize(core::BuildEdgeTable(mesh));
  state.SetItemsProcessed(mesh.ncells() * state.iterations());
}

void BM_VertexToCells(benchmark::State& state) {
  const core::Mesh& mesh = Hexes();
  for (auto _ : state) benchmark::DoNotOptimize(core::BuildVertexToCells(mesh));
  state.SetItemsProcessed(mesh.ncells() * state.iterations());
}

BENCHMARK(BM_ReadMsh41Binary)->Unit(benchmark::kMillisecond)->MinTime(2);
BENCHMARK(BM_Validate)->Unit(benchmark::kMillisecond)->MinTime(2);
BENCHMARK(BM_FacetAdjacency)->Unit(benchmark::kMillisecond)->MinTime(2);
BENCHMARK(BM_FacetAdjacencyShuffled)->Unit(benchmark::kMillisecond)->MinTime(2);
BENCHMARK(BM_FacetKeysStdSortBaseline)->Unit(benchmark::kMillisecond)->MinTime(2);
BENCHMARK(BM_EdgeTable)->Unit(benchmark::kMillisecond)->MinTime(2);
BENCHMARK(BM_VertexToCells)->Unit(benchmark::kMillisecond)->MinTime(2);

}  // namespace
}  // namespace meshadapt

BENCHMARK_MAIN();
