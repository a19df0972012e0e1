// SPDX-License-Identifier: Apache-2.0
// Round trips through an in-process server on 127.0.0.1 with the C++ client: dry_run (validate and send
// back) against a real coarsening, for 10k / 100k / 1M-cell quad grids (central box, a quarter of the area)
// and hex grids (central box, an eighth of the volume), and the same coarsening in process for the ratio;
// BM_Region: region sizes x mesh sizes in process, whole mesh and region-only through the service.
#include <memory>

#include "benchmark/benchmark.h"
#include "clients/coarsen_client.h"
#include "core/coarsen.h"
#include "server/logging.h"
#include "server/server.h"
#include "tests/testing/mesh_builders.h"

namespace meshadapt {
namespace {

server::MeshAdaptServer& Server() {
  static server::MeshAdaptServer* server = [] {
    server::InitLogging(server::LogFormat::kText);
    spdlog::set_level(spdlog::level::warn);
    server::ServerOptions options;
    options.listen = "127.0.0.1:0";
    options.workers = 1;
    return server::MeshAdaptServer::Start(options).value().release();
  }();
  return *server;
}

// Arg: cells per side; arg2 0 = quads, 1 = hexes.
core::Mesh Grid(const benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  return state.range(1) ? testing::HexGrid(n, n, n) : testing::QuadGrid(n, n);
}

core::CoarsenOptions CentralBox(const benchmark::State& state) {
  const double n = static_cast<double>(state.range(0));
  core::CoarsenOptions coarsen;
  coarsen.region.kind = core::Region::Kind::kBox;
  coarsen.region.lo = {0.25 * n, 0.25 * n, state.range(1) ? 0.25 * n : 0};
  coarsen.region.hi = {0.75 * n, 0.75 * n, state.range(1) ? 0.75 * n : 0};
  return coarsen;
}

void RoundTrip(benchmark::State& state, bool dry_run) {
  const core::Mesh mesh = Grid(state);
  client::ClientOptions options;
  options.target = "127.0.0.1:" + std::to_string(Server().port());
  auto client = client::CoarsenClient::Create(options).value();
  const core::CoarsenOptions coarsen = CentralBox(state);
  client::CallOptions call;
  call.dry_run = dry_run;
  uint64_t bytes = 0;
  core::Id cells_out = 0;
  for (auto _ : state) {
    absl::StatusOr<client::CoarsenReply> reply = client->Coarsen(mesh, coarsen, call);
    if (!reply.ok()) {
      state.SkipWithError(std::string(reply.status().message()).c_str());
      break;
    }
    bytes += reply->bytes_sent + reply->bytes_received;
    cells_out = reply->mesh.ncells();
  }
  state.counters["cells_in"] = mesh.ncells();
  state.counters["cells_out"] = cells_out;
  state.counters["wire_MB"] = benchmark::Counter(static_cast<double>(bytes) / 1e6, benchmark::Counter::kAvgIterations);
}

void BM_DryRun(benchmark::State& state) { RoundTrip(state, true); }
void BM_Coarsen(benchmark::State& state) { RoundTrip(state, false); }

// The same job with no transport: the baseline for "within 1.5x of in-process".
void BM_CoarsenInProcess(benchmark::State& state) {
  const core::Mesh mesh = Grid(state);
  const core::CoarsenOptions coarsen = CentralBox(state);
  for (auto _ : state) {
    absl::StatusOr<core::CoarsenResult> r = core::Coarsen(mesh, coarsen);
    if (!r.ok()) {
      state.SkipWithError(std::string(r.status().message()).c_str());
      break;
    }
    benchmark::DoNotOptimize(r);
  }
}

// Issue 14: a cube region of r^3 cells in an n^3 hex grid, three ways in the same run: in process (path 0),
// the whole mesh through the service (1), the region-only request (2: the piece travels, the client cuts
// and stitches). Args: n, r, path. Counters: wire_MB (both ways), server_ms (the server's stage times).
void BM_Region(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0)), r = static_cast<int>(state.range(1));
  const int path = static_cast<int>(state.range(2));
  const core::Mesh mesh = testing::HexGrid(n, n, n);
  core::CoarsenOptions coarsen;
  coarsen.region.kind = core::Region::Kind::kBox;
  const double lo = 0.5 * (n - r), hi = 0.5 * (n + r);
  coarsen.region.lo = {lo, lo, lo};
  coarsen.region.hi = {hi, hi, hi};
  client::ClientOptions options;
  options.target = "127.0.0.1:" + std::to_string(Server().port());
  auto client = client::CoarsenClient::Create(options).value();
  uint64_t bytes = 0;
  double server_ms = 0;
  for (auto _ : state) {
    if (path == 0) {
      absl::StatusOr<core::CoarsenResult> result = core::Coarsen(mesh, coarsen);
      if (!result.ok()) {
        state.SkipWithError(std::string(result.status().message()).c_str());
        break;
      }
      benchmark::DoNotOptimize(result);
      continue;
    }
    absl::StatusOr<client::CoarsenReply> reply =
        path == 1 ? client->Coarsen(mesh, coarsen) : client->CoarsenRegionOnly(mesh, coarsen);
    if (!reply.ok()) {
      state.SkipWithError(std::string(reply.status().message()).c_str());
      break;
    }
    bytes += reply->bytes_sent + reply->bytes_received;
    for (const core::StageTime& t : reply->server_timing) server_ms += t.ms;
  }
  state.counters["cells_in"] = mesh.ncells();
  state.counters["region_cells"] = static_cast<double>(r) * r * r;
  state.counters["wire_MB"] = benchmark::Counter(static_cast<double>(bytes) / 1e6, benchmark::Counter::kAvgIterations);
  state.counters["server_ms"] = benchmark::Counter(server_ms, benchmark::Counter::kAvgIterations);
}

void RegionSizes(benchmark::internal::Benchmark* b) {
  for (int n : {46, 100}) {           // 97k, 1M hexes
    for (int r : {10, 20, 30, 50}) {  // 1k, 8k, 27k, 125k region cells
      for (int path : {0, 1, 2}) b->Args({n, r, path});
    }
  }
}

void Sizes(benchmark::internal::Benchmark* b) {
  for (int n : {100, 316, 1000}) b->Args({n, 0});  // 10k, 100k, 1M quads
  for (int n : {22, 46, 100}) b->Args({n, 1});     // 10.6k, 97k, 1M hexes
}

BENCHMARK(BM_DryRun)->Apply(Sizes)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_Coarsen)->Apply(Sizes)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_CoarsenInProcess)->Apply(Sizes)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_Region)->Apply(RegionSizes)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(1);

}  // namespace
}  // namespace meshadapt

BENCHMARK_MAIN();
