// SPDX-License-Identifier: Apache-2.0
// Round trips through an in-process server on 127.0.0.1 with the C++ client: dry_run (validate and send
// back) against a real coarsening, for 10k / 100k / 1M-cell quad grids (central box, a quarter of the area).
#include <memory>

#include "benchmark/benchmark.h"
#include "clients/coarsen_client.h"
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

void RoundTrip(benchmark::State& state, bool dry_run) {
  const int n = static_cast<int>(state.range(0));
  const core::Mesh mesh = testing::QuadGrid(n, n);
  client::ClientOptions options;
  options.target = "127.0.0.1:" + std::to_string(Server().port());
  auto client = client::CoarsenClient::Create(options).value();
  core::CoarsenOptions coarsen;
  coarsen.region.kind = core::Region::Kind::kBox;
  coarsen.region.lo = {0.25 * n, 0.25 * n, 0};
  coarsen.region.hi = {0.75 * n, 0.75 * n, 0};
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

BENCHMARK(BM_DryRun)->Arg(100)->Arg(316)->Arg(1000)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_Coarsen)->Arg(100)->Arg(316)->Arg(1000)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace meshadapt

BENCHMARK_MAIN();
