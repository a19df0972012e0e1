// SPDX-License-Identifier: Apache-2.0
// Round trips through an in-process server on 127.0.0.1 with the C++ client: dry_run (validate and send
// back) against a real coarsening, for 10k / 100k / 1M-cell quad grids (central box, a quarter of the area)
// and hex grids (central box, an eighth of the volume), and the same coarsening in process for the ratio.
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

void Sizes(benchmark::internal::Benchmark* b) {
  for (int n : {100, 316, 1000}) b->Args({n, 0});  // 10k, 100k, 1M quads
  for (int n : {22, 46, 100}) b->Args({n, 1});     // 10.6k, 97k, 1M hexes
}

BENCHMARK(BM_DryRun)->Apply(Sizes)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_Coarsen)->Apply(Sizes)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_CoarsenInProcess)->Apply(Sizes)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace meshadapt

BENCHMARK_MAIN();
