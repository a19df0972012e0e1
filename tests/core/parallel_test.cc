// SPDX-License-Identifier: Apache-2.0
// The deterministic parallel-for (core/parallel.h) and what it promises the pipeline: output byte-identical
// for any thread count.
#include "core/parallel.h"

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <numeric>
#include <random>
#include <string>
#include <vector>

#include "core/coarsen.h"
#include "core/coincident.h"
#include "core/io/mesh_file.h"
#include "core/mesh.h"
#include "core/quality.h"
#include "core/region.h"
#include "core/validate.h"
#include "gtest/gtest.h"
#include "tests/testing/coarsen_checks.h"
#include "tests/testing/mesh_builders.h"

namespace meshadapt::core {
namespace {

TEST(ParallelForTest, EmptyAndNegativeRangesRunNothing) {
  std::atomic<int> calls{0};
  for (int threads : {1, 2, 8}) {
    ParallelForChunks(0, threads, [&](int64_t, int64_t, int64_t) { ++calls; });
    ParallelForChunks(-5, threads, [&](int64_t, int64_t, int64_t) { ++calls; });
    ParallelFor(0, threads, [&](int64_t) { ++calls; });
  }
  EXPECT_EQ(calls.load(), 0);
  EXPECT_EQ(NumChunks(0), 0);
  EXPECT_EQ(NumChunks(-1), 0);
}

// Chunks depend on n and the chunk size only; each item is visited exactly once, whatever the thread count
// (more threads than items and than chunks included).
TEST(ParallelForTest, EveryItemOnceAndFixedChunks) {
  for (int64_t n : {int64_t{1}, int64_t{3}, int64_t{7}, int64_t{1000}, int64_t{16385}}) {
    for (int64_t chunk : {int64_t{1}, int64_t{4}, int64_t{1000}, kParallelChunk}) {
      const int64_t expected_chunks = (n + chunk - 1) / chunk;
      ASSERT_EQ(NumChunks(n, chunk), expected_chunks);
      for (int threads : {1, 2, 3, 64}) {
        std::vector<int> seen(static_cast<size_t>(n), 0);
        std::vector<std::pair<int64_t, int64_t>> bounds(static_cast<size_t>(expected_chunks), {-1, -1});
        ParallelForChunks(
            n, threads,
            [&](int64_t k, int64_t begin, int64_t end) {
              bounds[static_cast<size_t>(k)] = {begin, end};
              for (int64_t i = begin; i < end; ++i) ++seen[static_cast<size_t>(i)];
            },
            chunk);
        EXPECT_TRUE(std::all_of(seen.begin(), seen.end(), [](int s) { return s == 1; }))
            << "n " << n << " chunk " << chunk << " threads " << threads;
        for (int64_t k = 0; k < expected_chunks; ++k) {
          EXPECT_EQ(bounds[static_cast<size_t>(k)].first, k * chunk);
          EXPECT_EQ(bounds[static_cast<size_t>(k)].second, std::min(n, (k + 1) * chunk));
        }
      }
    }
  }
}

// A floating-point sum merged in chunk order is the same bits for any thread count.
TEST(ParallelForTest, ChunkOrderReductionIsThreadIndependent) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1e6, 1e6);
  std::vector<double> x(100000);
  for (double& v : x) v = u(rng);
  auto sum = [&](int threads) {
    std::vector<double> part(static_cast<size_t>(NumChunks(static_cast<int64_t>(x.size()), 999)), 0.0);
    ParallelForChunks(
        static_cast<int64_t>(x.size()), threads,
        [&](int64_t k, int64_t begin, int64_t end) {
          for (int64_t i = begin; i < end; ++i) part[static_cast<size_t>(k)] += x[static_cast<size_t>(i)];
        },
        999);
    return std::accumulate(part.begin(), part.end(), 0.0);
  };
  const double one = sum(1);
  for (int threads : {2, 3, 7}) EXPECT_EQ(sum(threads), one);
}

TEST(ParallelForTest, SortMatchesStdSort) {
  std::mt19937_64 rng(11);
  for (size_t n : {size_t{0}, size_t{5}, size_t{16384}, size_t{16385}, size_t{100003}}) {
    std::vector<std::pair<uint64_t, int>> v(n);
    for (size_t i = 0; i < n; ++i) v[i] = {rng() % 1000, static_cast<int>(i)};
    std::vector<std::pair<uint64_t, int>> expected = v;
    std::sort(expected.begin(), expected.end());
    for (int threads : {1, 2, 3}) {
      std::vector<std::pair<uint64_t, int>> got = v;
      ParallelSort(&got, threads);
      EXPECT_EQ(got, expected) << "n " << n << " threads " << threads;
    }
  }
}

TEST(ParallelForTest, ResolveThreads) {
  EXPECT_GE(ResolveThreads(0), 1);
  EXPECT_EQ(ResolveThreads(-3), 1);
  EXPECT_EQ(ResolveThreads(5), 5);
}

// Everything a report shows but the timings: the service's fields and the core-only ones.
void ExpectSameCoreDiagnostics(const CoarsenDiagnostics& a, const CoarsenDiagnostics& b) {
  testing::ExpectSameDiagnostics(a, b);
  EXPECT_EQ(a.level_methods, b.level_methods);
  EXPECT_EQ(a.boundary.max_deviation, b.boundary.max_deviation);
  EXPECT_EQ(a.boundary.measure_before, b.boundary.measure_before);
  EXPECT_EQ(a.boundary.measure_after, b.boundary.measure_after);
  EXPECT_EQ(a.boundary.corners_kept, b.boundary.corners_kept);
  EXPECT_EQ(a.boundary.feature_nodes_kept, b.boundary.feature_nodes_kept);
}

void ExpectSameResult(const CoarsenResult& a, const CoarsenResult& b) {
  EXPECT_EQ(a.mesh.cell_type, b.mesh.cell_type);
  EXPECT_EQ(a.mesh.coords, b.mesh.coords);  // bit-identical doubles
  EXPECT_EQ(a.mesh.cell2verts, b.mesh.cell2verts);
  EXPECT_EQ(a.mesh.cell_blocks, b.mesh.cell_blocks);
  EXPECT_EQ(a.old_verts2new_verts, b.old_verts2new_verts);
  EXPECT_EQ(a.new_cells2old_cells, b.new_cells2old_cells);
  ExpectSameCoreDiagnostics(a.diagnostics, b.diagnostics);
}

// Threads 1, 2 and 3 on one mesh (`quick`: 1 and 3), with the caller's validation (as the CLI passes it)
// and without.
void ExpectThreadIndependent(const Mesh& input, const CoarsenOptions& base, bool quick = false) {
  Mesh mesh = input;
  auto report = std::make_shared<ValidationReport>();
  report->keep_quality = true;
  ASSERT_TRUE(Validate(&mesh, report.get()).ok());
  CoarsenOptions options = base;
  options.threads = 1;
  const absl::StatusOr<CoarsenResult> one = Coarsen(mesh, options);
  ASSERT_TRUE(one.ok()) << one.status();
  EXPECT_GT(one->diagnostics.passes_run, 0);
  EXPECT_LT(one->mesh.ncells(), mesh.ncells());
  for (int threads : {2, 3}) {
    if (quick && threads == 2) continue;
    SCOPED_TRACE(::testing::Message() << threads << " threads");
    options.threads = threads;
    const absl::StatusOr<CoarsenResult> r = Coarsen(mesh, options);
    ASSERT_TRUE(r.ok()) << r.status();
    ExpectSameResult(*one, *r);
  }
  if (quick) return;
  // The validation's quality and coincident nodes in place of Coarsen's own.
  options.input_validated = true;
  options.validation = report;
  SCOPED_TRACE("2 threads, validated input");
  options.threads = 2;
  const absl::StatusOr<CoarsenResult> r = Coarsen(mesh, options);
  ASSERT_TRUE(r.ok()) << r.status();
  ExpectSameResult(*one, *r);
}

// More cells than one chunk (16384), so the whole-mesh stages split, and a jittered interior so the
// smoother's Laplacian sweeps move nodes and back moves out.
TEST(ParallelCoarsenTest, QuadGridDualAndLocalSameForAnyThreadCount) {
  const Mesh mesh = testing::Perturb(testing::QuadGrid(170, 110), 0.15, 3);
  CoarsenOptions options;
  options.region = testing::QuadBox(60, 30, 110, 80);
  ExpectThreadIndependent(mesh, options);
  options.quad_method = CoarsenOptions::QuadMethod::kLocal;
  ExpectThreadIndependent(mesh, options);
}

TEST(ParallelCoarsenTest, HexGridSameForAnyThreadCount) {
  const Mesh mesh = testing::Perturb(testing::HexGrid(34, 32, 32), 0.1, 5);
  CoarsenOptions options;
  options.region.lo = {11, 10, 10};
  options.region.hi = {23, 22, 22};
  ExpectThreadIndependent(mesh, options);
}

// A curved boundary (the boundary model projects and the smoother slides) and a gmsh mesh's numbering
// (16k cells: one chunk for the whole-mesh stages, 16 for the smoother's).
TEST(ParallelCoarsenTest, GmshPlateHoleHexSameForAnyThreadCount) {
  const Mesh mesh =
      io::ReadMeshFile(std::string(MESHADAPT_TEST_DATA) + "/coarsen/plate_hole_hex.msh").value().mesh;
  CoarsenOptions options;
  options.region.lo = {2.2, 0.3, -1};  // through the plate, beside the hole (hex_coarsen_test: -57%)
  options.region.hi = {3.7, 1.7, 1};
  ExpectThreadIndependent(mesh, options, /*quick=*/true);
}

// Validation: the same report (and the first error) for any thread count.
TEST(ParallelValidateTest, SameReportAndFirstError) {
  Mesh mesh = testing::HexGrid(30, 30, 30);
  ValidationReport one;
  one.keep_quality = true;
  ASSERT_TRUE(Validate(&mesh, &one).ok());
  ValidationReport two;
  two.keep_quality = true;
  two.threads = 2;
  ASSERT_TRUE(Validate(&mesh, &two).ok());
  EXPECT_EQ(one.cell_quality, two.cell_quality);
  EXPECT_EQ(one.cell_quality, ScaledJacobians(mesh, 3));
  // Two bad cells in different chunks: the lower one is named.
  std::swap(mesh.cell2verts[8 * 20000], mesh.cell2verts[8 * 20000 + 6]);
  std::swap(mesh.cell2verts[8 * 3], mesh.cell2verts[8 * 3 + 6]);
  ValidationReport bad;
  bad.threads = 3;
  const absl::Status serial = Validate(&mesh);
  const absl::Status parallel = Validate(&mesh, &bad);
  EXPECT_FALSE(serial.ok());
  EXPECT_EQ(serial, parallel);
  EXPECT_NE(std::string(serial.message()).find("cell 3 "), std::string::npos) << serial;
}

TEST(ParallelValidateTest, CoincidentNodesSameForAnyThreadCount) {
  // Two grids side by side, not merged: the seam's nodes are coincident; more nodes than one chunk.
  Mesh a = testing::HexGrid(20, 30, 30);
  const Mesh b = testing::HexGrid(20, 30, 30);
  const Id offset = a.nverts();
  for (Id v = 0; v < b.nverts(); ++v) {
    a.coords.push_back(b.coords[3 * v] + 20);
    a.coords.push_back(b.coords[3 * v + 1]);
    a.coords.push_back(b.coords[3 * v + 2]);
  }
  for (Id id : b.cell2verts) a.cell2verts.push_back(id + offset);
  a.cell_blocks.insert(a.cell_blocks.end(), b.cell_blocks.begin(), b.cell_blocks.end());
  const CoincidentNodes one = FindCoincidentNodes(a, 1);
  EXPECT_EQ(one.pairs, 31 * 31);
  for (int threads : {2, 3}) {
    const CoincidentNodes r = FindCoincidentNodes(a, threads);
    EXPECT_EQ(r.pairs, one.pairs);
    EXPECT_EQ(r.nodes, one.nodes);
    EXPECT_EQ(r.first, one.first);
    EXPECT_EQ(r.vert_is_coincident, one.vert_is_coincident);
  }
}

}  // namespace
}  // namespace meshadapt::core
