// SPDX-License-Identifier: Apache-2.0
// The client tools against in-process servers on 127.0.0.1:0: `meshadapt health`, the progress bar of
// `meshadapt coarsen --server`, and `meshadapt-load` (report fields and counts, round-robin, saturation).
// Every run is bounded in count and time.
#include <sys/wait.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <future>
#include <string>
#include <vector>

#include "absl/strings/str_split.h"

#include "clients/coarsen_client.h"
#include "clients/load/go_duration.h"
#include "core/grid.h"
#include "core/io/mesh_file.h"
#include "core/validate.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "nlohmann/json.hpp"
#include "server/coarsen_job.h"
#include "tests/server/test_util.h"
#include "tests/testing/coarsen_checks.h"

namespace meshadapt::testing {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;
using Clock = std::chrono::steady_clock;
using Serving = grpc::health::v1::HealthCheckResponse;
namespace v1 = ::meshadapt::v1;

struct ToolRun {
  int code;
  std::string output;  // stdout and stderr together
  double seconds;
};

ToolRun Command(const std::string& command) {
  const auto start = Clock::now();
  FILE* pipe = popen((command + " 2>&1").c_str(), "r");
  std::string output;
  char buf[4096];
  size_t n;
  while ((n = fread(buf, 1, sizeof buf, pipe)) > 0) output.append(buf, n);
  const int status = pclose(pipe);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, output,
          std::chrono::duration<double>(Clock::now() - start).count()};
}

ToolRun Cli(const std::string& args) { return Command(std::string(MESHADAPT_CLI) + " " + args); }
ToolRun Load(const std::string& args) { return Command(std::string(MESHADAPT_LOAD) + " " + args); }

nlohmann::json ReadJson(const std::string& path) {
  std::ifstream in(path);
  return nlohmann::json::parse(in);
}

// A port nothing listens on: one a server had, after it stopped.
std::string DeadAddress() {
  TestServer server;
  const std::string address = server.address();
  server.server().Shutdown(std::chrono::milliseconds(0));
  return address;
}

TEST(HealthTest, ServingExitsZero) {
  TestServer server;
  ToolRun run = Cli("health --server " + server.address());
  EXPECT_EQ(run.code, 0) << run.output;
  EXPECT_THAT(run.output, HasSubstr(server.address() + ": SERVING"));
  run = Cli("health --server " + server.address() + " --service meshadapt.v1.MeshAdaptService --timeout 2");
  EXPECT_EQ(run.code, 0) << run.output;
}

TEST(HealthTest, NothingListeningFailsQuickly) {
  const ToolRun run = Cli("health --server " + DeadAddress() + " --timeout 10");
  EXPECT_EQ(run.code, 1) << run.output;
  EXPECT_THAT(run.output, HasSubstr("UNAVAILABLE"));
  EXPECT_LT(run.seconds, 5.0);  // refused at once, not the --timeout
}

TEST(HealthTest, UnknownServiceAndUsage) {
  TestServer server;
  ToolRun run = Cli("health --server " + server.address() + " --service no.such.Service");
  EXPECT_EQ(run.code, 1) << run.output;
  EXPECT_THAT(run.output, HasSubstr("NOT_FOUND"));
  EXPECT_EQ(Cli("health").code, 2);  // --server is required
}

TEST(HealthTest, DrainingIsNotServing) {
  TestServer server;
  auto stub = server.Stub();
  const core::Mesh mesh = *core::StructuredQuadGrid(20, 20);
  const core::Region region = Box(2, 2, 18, 18);
  const auto requests = RequestStream(mesh, &region, 1, false, 2048);
  OpenCall open(stub.get());  // holds the drain open
  ASSERT_TRUE(open.Send(requests[0]));
  ASSERT_TRUE(WaitFor([&] { return server.server().service().open_calls() == 1; }, std::chrono::seconds(5)));
  std::future<void> drained =
      std::async(std::launch::async, [&] { server.server().Shutdown(std::chrono::milliseconds(10000)); });
  ASSERT_TRUE(WaitFor([&] { return Health(server.address()) == Serving::NOT_SERVING; }, std::chrono::seconds(5)));
  const ToolRun run = Cli("health --server " + server.address());
  EXPECT_EQ(run.code, 1) << run.output;
  EXPECT_THAT(run.output, HasSubstr("NOT_SERVING"));
  open.Cancel();
  EXPECT_EQ(drained.wait_for(std::chrono::seconds(10)), std::future_status::ready);
}

// The bar needs a terminal on stderr: script(1) gives the command one.
TEST(ProgressTest, BarOnATerminalOnlyAndNotWithQuiet) {
  if (Command("script -qefc true /dev/null").code != 0) GTEST_SKIP() << "no script(1) or no pseudo-terminal here";
  TestServer server;
  const std::string dir = TempDir("progress");
  const std::string in = dir + "/in.msh";
  io::MeshFile file;
  file.mesh = *core::StructuredQuadGrid(60, 60);
  ASSERT_TRUE(io::WriteMeshFile(in, file).ok());
  const std::string coarsen = std::string(MESHADAPT_CLI) + " coarsen " + in + " " + dir +
                              "/out.msh --box 10,10,50,50 --server " + server.address();
  ToolRun run = Command("script -qefc '" + coarsen + "' /dev/null");
  ASSERT_EQ(run.code, 0) << run.output;
  EXPECT_THAT(run.output, HasSubstr("meshadapt: ["));
  EXPECT_THAT(run.output, HasSubstr("% coarsening"));
  EXPECT_THAT(run.output, HasSubstr("% sending"));
  // Client side: the upload and the output's arrival drawn as they happen, both to the end.
  EXPECT_THAT(run.output, HasSubstr("100% uploading"));
  EXPECT_THAT(run.output, HasSubstr("100% sending"));
  EXPECT_THAT(run.output, HasSubstr("100% coarsening"));
  EXPECT_THAT(run.output, HasSubstr("\033[K"));  // erased before the summary
  EXPECT_THAT(run.output, HasSubstr("cells 3600 ->"));
  run = Command("script -qefc '" + coarsen + " --quiet' /dev/null");
  ASSERT_EQ(run.code, 0) << run.output;
  EXPECT_THAT(run.output, Not(HasSubstr("meshadapt: [")));
  run = Command(coarsen);  // not a terminal: no bar
  ASSERT_EQ(run.code, 0) << run.output;
  EXPECT_THAT(run.output, Not(HasSubstr("\033[K")));
  std::filesystem::remove_all(dir);
}

// The job's coarsening progress by work done (core/level_progress.h): it starts at 0, never decreases,
// reaches 1 only in its last event, once core::Coarsen has returned, and moves in between. Passes started
// used to reach 100% at 42% of the job's time.
TEST(ProgressTest, CoarseningProgressIsWorkDoneAndEndsAtTheEnd) {
  struct Event {
    v1::Stage stage;
    double fraction;
    Clock::time_point at;
  };
  for (const core::CellType type : {core::CellType::kQuad4, core::CellType::kHex8}) {
    const bool hex = type == core::CellType::kHex8;
    server::CoarsenSpec spec;
    spec.cell_type = type;
    spec.levels = 3;
    spec.region = hex ? BoxRegion(2, 2, 2, 10, 10, 10) : Box(8, 8, 72, 72);
    core::Mesh mesh = hex ? *core::StructuredHexGrid(12, 12, 12) : *core::StructuredQuadGrid(80, 80);
    spec.node_count = static_cast<uint64_t>(mesh.nverts());
    spec.cell_count = static_cast<uint64_t>(mesh.ncells());
    server::CallControl control(std::chrono::system_clock::now() + std::chrono::minutes(5));
    std::vector<Event> events;
    const server::JobOutcome outcome = server::RunCoarsenJob(
        spec, std::move(mesh), &control,
        [&events](v1::Stage stage, double fraction) { events.push_back({stage, fraction, Clock::now()}); });
    const Clock::time_point end = Clock::now();
    ASSERT_TRUE(outcome.status.ok()) << outcome.status;
    ASSERT_GT(outcome.diagnostics.levels_run, 1);
    std::vector<Event> coarsening;
    for (const Event& e : events) {
      if (e.stage == v1::STAGE_COARSENING) coarsening.push_back(e);
    }
    ASSERT_GE(coarsening.size(), 4u);
    EXPECT_EQ(coarsening.front().fraction, 0.0);
    EXPECT_EQ(coarsening.back().fraction, 1.0);
    int moving = 0;
    for (size_t i = 1; i < coarsening.size(); ++i) {
      EXPECT_GE(coarsening[i].fraction, coarsening[i - 1].fraction) << i;
      if (i + 1 < coarsening.size()) {
        EXPECT_LT(coarsening[i].fraction, 1.0) << "100% before the end, event " << i;
        moving += coarsening[i].fraction > 0;
      }
    }
    EXPECT_GE(moving, hex ? 4 : 6);  // one per family and level, at least
    // 90% is not claimed before half the coarsening time has passed.
    const auto start = coarsening.front().at;
    const double total = std::chrono::duration<double>(coarsening.back().at - start).count();
    for (const Event& e : coarsening) {
      if (e.fraction < 0.9) continue;
      EXPECT_GE(std::chrono::duration<double>(e.at - start).count(), 0.5 * total)
          << (hex ? "HEX8" : "QUAD4") << " at " << e.fraction;
      break;
    }
    EXPECT_LE(std::chrono::duration<double>(end - coarsening.back().at).count(), 0.5 * total + 0.05);
  }
}

TEST(GridTest, StructuredGridsAreValid) {
  absl::StatusOr<core::Mesh> quad = core::StructuredQuadGrid(3, 2);
  ASSERT_TRUE(quad.ok());
  EXPECT_EQ(quad->ncells(), 6);
  EXPECT_EQ(quad->nverts(), 12);
  EXPECT_TRUE(core::Validate(&*quad).ok());
  absl::StatusOr<core::Mesh> hex = core::StructuredHexGrid(2, 3, 4);
  ASSERT_TRUE(hex.ok());
  EXPECT_EQ(hex->ncells(), 24);
  EXPECT_EQ(hex->nverts(), 60);
  EXPECT_TRUE(core::Validate(&*hex).ok());
  EXPECT_FALSE(core::StructuredQuadGrid(0, 4).ok());
  EXPECT_FALSE(core::StructuredHexGrid(100000, 100000, 100000).ok());  // past 32-bit ids, refused
}

TEST(ChannelTargetTest, ListsBecomeOneTarget) {
  EXPECT_EQ(*client::ChannelTarget("127.0.0.1:5000"), "127.0.0.1:5000");
  EXPECT_EQ(*client::ChannelTarget("dns:///meshadapt:50051"), "dns:///meshadapt:50051");
  EXPECT_EQ(*client::ChannelTarget("127.0.0.1:1,127.0.0.1:2, 127.0.0.2:3"), "ipv4:127.0.0.1:1,127.0.0.1:2,127.0.0.2:3");
  EXPECT_EQ(*client::ChannelTarget("[::1]:1,[::1]:2"), "ipv6:[::1]:1,[::1]:2");
  EXPECT_EQ(*client::ChannelTarget("localhost:7,127.0.0.1:8"), "ipv4:127.0.0.1:7,127.0.0.1:8");
  EXPECT_FALSE(client::ChannelTarget("127.0.0.1:1,,127.0.0.1:2").ok());
  EXPECT_FALSE(client::ChannelTarget("127.0.0.1:1,nohostport").ok());
}

TEST(LoadTest, ReportCarriesGhzFieldsAndCounts) {
  TestServer server;
  const std::string dir = TempDir("load_report");
  const ToolRun run = Load("--server " + server.address() + " --generate quad:30x30 --box 5,5,25,25 --requests 24 " +
                           "--concurrency 3 --timeout 10 --report " + dir + "/r.json");
  ASSERT_EQ(run.code, 0) << run.output;
  EXPECT_THAT(run.output, HasSubstr("Requests/sec:"));
  EXPECT_THAT(run.output, HasSubstr("[OK]   24 responses"));
  const nlohmann::json r = ReadJson(dir + "/r.json");
  EXPECT_EQ(r["count"], 24);
  EXPECT_EQ(r["statusCodeDistribution"], nlohmann::json({{"OK", 24}}));
  EXPECT_TRUE(r["errorDistribution"].empty());
  EXPECT_EQ(r["endReason"], "normal");
  const int64_t fastest = r["fastest"], slowest = r["slowest"], average = r["average"], total = r["total"];
  EXPECT_GT(fastest, 0);
  EXPECT_LE(fastest, average);
  EXPECT_LE(average, slowest);
  EXPECT_LE(slowest, total);
  EXPECT_NEAR(r["rps"].get<double>(), 24 / (total / 1e9), 1e-6);
  ASSERT_EQ(r["latencyDistribution"].size(), 7u);
  int64_t previous = 0;
  for (const auto& l : r["latencyDistribution"]) {
    EXPECT_GE(l["latency"].get<int64_t>(), previous);
    previous = l["latency"];
  }
  EXPECT_EQ(r["latencyDistribution"][2]["percentage"], 50);
  ASSERT_EQ(r["histogram"].size(), 11u);
  int64_t histogram_count = 0;
  for (const auto& h : r["histogram"]) histogram_count += h["count"].get<int64_t>();
  EXPECT_EQ(histogram_count, 24);
  EXPECT_EQ(r["cellsPerRequest"], 900);
  EXPECT_EQ(r["cellsIn"], 24 * 900);
  EXPECT_NEAR(r["cellsPerSecond"].get<double>(), 24 * 900 / (total / 1e9), 1e-3);
  EXPECT_GT(r["bytesPerSecond"].get<double>(), r["cellsPerSecond"].get<double>() * 4 * 4);  // ids alone
  EXPECT_LT(r["cellsOut"].get<int64_t>(), 24 * 900);                                        // it did coarsen
  EXPECT_EQ(r["options"]["concurrency"], 3);
  std::filesystem::remove_all(dir);
}

TEST(LoadTest, CommaListIsBalancedRoundRobin) {
  TestServer a, b;
  const std::string dir = TempDir("load_rr");
  const ToolRun run = Load("--server " + a.address() + "," + b.address() +
                           " --generate hex:4x4x4 --dry-run --requests 40 --concurrency 2 --report " + dir + "/r.json");
  ASSERT_EQ(run.code, 0) << run.output;
  const nlohmann::json r = ReadJson(dir + "/r.json");
  EXPECT_EQ(r["statusCodeDistribution"]["OK"], 40);
  ASSERT_EQ(r["peerDistribution"].size(), 2u) << r["peerDistribution"];
  for (const auto& [peer, n] : r["peerDistribution"].items()) EXPECT_GE(n.get<int>(), 5) << peer;
  std::filesystem::remove_all(dir);
}

TEST(LoadTest, DurationAndRateBoundTheRun) {
  TestServer server;
  const std::string dir = TempDir("load_rate");
  const ToolRun run = Load("--server " + server.address() + " --generate quad:10x10 --duration 1 --rps 40 " +
                           "--concurrency 8 --report " + dir + "/r.json");
  ASSERT_EQ(run.code, 0) << run.output;
  EXPECT_LT(run.seconds, 5.0);
  const nlohmann::json r = ReadJson(dir + "/r.json");
  EXPECT_EQ(r["endReason"], "timeout");
  // 40 slots in [0, 1 s), one more at 1 s exactly that may or may not start. Eight workers keep up with the
  // rate even on a busy machine (two fell behind when a call took over 50 ms), so only the rate bounds it.
  EXPECT_GE(r["count"].get<int>() + r["unfinished"].get<int>(), 38);
  EXPECT_LE(r["count"].get<int>() + r["unfinished"].get<int>(), 41);
  std::filesystem::remove_all(dir);
}

TEST(LoadTest, NothingListeningIsAnErrorNotAHang) {
  const ToolRun run = Load("--server " + DeadAddress() + " --generate quad:4x4 --connect-timeout 1 --requests 5");
  EXPECT_EQ(run.code, 1) << run.output;
  EXPECT_THAT(run.output, HasSubstr("no connection"));
  EXPECT_LT(run.seconds, 5.0);
  EXPECT_EQ(Load("--generate quad:4x4").code, 2);                      // no --server
  EXPECT_EQ(Load("--server 127.0.0.1:1 --generate tri:4x4").code, 2);  // bad --generate
}

// One worker and no queue: with 8 calls in flight most are refused at once, and the run still ends.
TEST(LoadTest, SaturatedServerShowsResourceExhausted) {
  server::ServerOptions options = TestOptions();
  options.workers = 1;
  options.queue = 0;
  TestServer server(options);
  const std::string dir = TempDir("load_saturated");
  const ToolRun run = Load("--server " + server.address() + " --generate quad:200x200 --requests 60 --concurrency 8 " +
                           "--max-duration 15s --timeout 10s --report " + dir + "/r.json");
  ASSERT_EQ(run.code, 0) << run.output;
  EXPECT_LT(run.seconds, 20.0);
  const nlohmann::json r = ReadJson(dir + "/r.json");
  EXPECT_EQ(r["count"].get<int>() + r["unfinished"].get<int>(), 60);
  EXPECT_GT(r["statusCodeDistribution"].value("RESOURCE_EXHAUSTED", 0), 0) << r["statusCodeDistribution"];
  EXPECT_GT(r["statusCodeDistribution"].value("OK", 0), 0) << r["statusCodeDistribution"];
  bool busy_message = false;
  for (const auto& [error, n] : r["errorDistribution"].items())
    busy_message |= error.find("server busy") != std::string::npos;
  EXPECT_TRUE(busy_message) << r["errorDistribution"];
  EXPECT_THAT(run.output, HasSubstr("[RESOURCE_EXHAUSTED]"));
  std::filesystem::remove_all(dir);
}

TEST(GoDurationTest, GhzFormsAndClearErrors) {
  auto seconds = [](const char* text) { return *load::ParseGoDuration("-z", text); };
  EXPECT_DOUBLE_EQ(seconds("10s"), 10);
  EXPECT_DOUBLE_EQ(seconds("1m"), 60);
  EXPECT_DOUBLE_EQ(seconds("1m30s"), 90);
  EXPECT_DOUBLE_EQ(seconds("500ms"), 0.5);
  EXPECT_DOUBLE_EQ(seconds("1.5h"), 5400);
  EXPECT_DOUBLE_EQ(seconds("2h45m0.5s"), 9900.5);
  EXPECT_DOUBLE_EQ(seconds("250us"), 250e-6);
  EXPECT_DOUBLE_EQ(seconds("300ns"), 300e-9);
  EXPECT_DOUBLE_EQ(seconds("0"), 0);
  EXPECT_DOUBLE_EQ(seconds("7"), 7);  // the older bare seconds
  for (const char* bad : {"", "10x", "-1s", "1m30", "s", "ms10", "1..2s", "10 s", "1e3s", "200000000h"}) {
    const absl::StatusOr<double> parsed = load::ParseGoDuration("-z", bad);
    ASSERT_FALSE(parsed.ok()) << "'" << bad << "' parsed as " << *parsed;
    EXPECT_THAT(parsed.status().message(), HasSubstr("-z: '" + std::string(bad) + "' is not a duration"));
  }
  EXPECT_EQ(load::FormatGoDuration(90), "1m30s");
  EXPECT_EQ(load::FormatGoDuration(0.5), "500ms");
  EXPECT_EQ(load::FormatGoDuration(3600), "1h0m0s");
}

// -z 10s used to print a 300-digit range: now a Go duration, and a bad one a one-line error.
TEST(LoadTest, GhzFlagsAndBadDurations) {
  TestServer server;
  const std::string base = "--host " + server.address() + " --generate quad:8x8 ";
  ToolRun run = Load(base + "-z 10x");
  EXPECT_EQ(run.code, 2) << run.output;
  EXPECT_THAT(run.output, HasSubstr("-z/--duration: '10x' is not a duration"));
  EXPECT_LT(run.output.size(), 200u) << run.output;
  run = Load(base + "-n 3 -t 1m30");
  EXPECT_EQ(run.code, 2) << run.output;
  EXPECT_THAT(run.output, HasSubstr("-t/--timeout: '1m30' is not a duration (missing unit"));
  EXPECT_EQ(Load(base + "-n 3 -O yaml").code, 2);
  EXPECT_EQ(Load(base + "-z 1s -x 2s").code, 2);  // one of the two
  run = Load(base + "-c 2 -n 6 -x 1m -t 10s -r 200 -O pretty");
  ASSERT_EQ(run.code, 0) << run.output;
  const nlohmann::json r = nlohmann::json::parse(run.output.substr(run.output.find('{')));
  EXPECT_EQ(r["count"], 6);
  EXPECT_EQ(r["options"]["total"], 6);
  EXPECT_EQ(r["options"]["rps"], 200.0);
  EXPECT_EQ(r["options"]["timeout"], 10000000000);
  EXPECT_EQ(r["options"]["max-duration"], 60000000000);
}

// The command, with a shorter -z: as in ghz, -z runs that long and -n is ignored; -x stops at -n.
TEST(LoadTest, JsonReportHasGhzKeysAndDetails) {
  TestServer server;
  const std::string dir = TempDir("load_json");
  ToolRun run = Load("--server " + server.address() + " --generate quad:10x10 -c 2 -n 10 -z 1500ms -O json -o " +
                     dir + "/z.json");
  ASSERT_EQ(run.code, 0) << run.output;
  nlohmann::json r = ReadJson(dir + "/z.json");
  EXPECT_EQ(r["endReason"], "timeout");
  EXPECT_GT(r["count"].get<int>(), 10);  // about 100 calls a second here, even under load
  EXPECT_EQ(r["options"]["duration"], 1500000000);
  EXPECT_EQ(r["options"]["total"], 0);

  run = Load("--server " + server.address() + " --generate quad:10x10 -c 2 -n 10 -x 20s -O json -o " + dir +
             "/x.json");
  ASSERT_EQ(run.code, 0) << run.output;
  EXPECT_THAT(run.output, Not(HasSubstr("Summary:")));  // the report went to -o
  r = ReadJson(dir + "/x.json");
  EXPECT_EQ(r["endReason"], "normal");
  EXPECT_EQ(r["count"], 10);
  for (const char* key : {"date", "endReason", "options", "count", "total", "average", "fastest", "slowest", "rps",
                          "errorDistribution", "statusCodeDistribution", "latencyDistribution", "histogram",
                          "details"}) {
    EXPECT_TRUE(r.contains(key)) << key;
  }
  const nlohmann::json& o = r["options"];
  EXPECT_EQ(o["host"], server.address());
  EXPECT_EQ(o["call"], "meshadapt.v1.MeshAdaptService.Coarsen");
  EXPECT_EQ(o["total"], 10);
  EXPECT_EQ(o["concurrency"], 2);
  EXPECT_EQ(o["timeout"], 20000000000);
  EXPECT_EQ(o["insecure"], true);
  ASSERT_EQ(r["details"].size(), 10u);
  int64_t slowest = 0;
  for (const auto& d : r["details"]) {
    EXPECT_EQ(d["status"], "OK");
    EXPECT_EQ(d["error"], "");
    EXPECT_THAT(d["timestamp"].get<std::string>(), ::testing::MatchesRegex("20[0-9-]+T[0-9:]+\\.[0-9]{9}Z"));
    slowest = std::max(slowest, d["latency"].get<int64_t>());
  }
  EXPECT_EQ(slowest, r["slowest"].get<int64_t>());
  std::filesystem::remove_all(dir);
}

TEST(LoadTest, CsvIsOneRowPerCall) {
  TestServer server;
  const ToolRun run = Load("--server " + server.address() + " --generate quad:10x10 -c 3 -n 13 -O csv");
  ASSERT_EQ(run.code, 0) << run.output;
  const std::string csv = run.output.substr(run.output.find("duration (ms),status,error\n"));
  std::vector<std::string> rows = absl::StrSplit(csv, '\n', absl::SkipEmpty());
  ASSERT_EQ(rows.size(), 14u) << csv;
  for (size_t i = 1; i < rows.size(); ++i) EXPECT_THAT(rows[i], ::testing::MatchesRegex("[0-9]+\\.[0-9]{2},OK,"));
}

// The page draws: one SVG bar per histogram bucket and one per status code, every count shown, nothing
// loaded from elsewhere.
TEST(LoadTest, HtmlDrawsHistogramAndStatusBars) {
  server::ServerOptions options = TestOptions();
  options.workers = 1;
  options.queue = 0;
  TestServer server(options);  // some calls refused: two status codes
  const std::string dir = TempDir("load_html");
  const ToolRun run = Load("--server " + server.address() + " --generate quad:120x120 -c 4 -n 16 -O html -o " +
                           dir + "/r.html --report " + dir + "/r.json");
  ASSERT_EQ(run.code, 0) << run.output;
  const nlohmann::json r = ReadJson(dir + "/r.json");
  std::ifstream in(dir + "/r.html");
  const std::string html((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  auto count = [&html](const std::string& needle) {
    int n = 0;
    for (size_t at = html.find(needle); at != std::string::npos; at = html.find(needle, at + 1)) ++n;
    return n;
  };
  EXPECT_EQ(count("<svg"), 2);
  ASSERT_EQ(r["histogram"].size(), 11u);
  EXPECT_EQ(count("<rect class=\"hist-bar\""), 11);
  EXPECT_EQ(count("<rect class=\"status-bar"), static_cast<int>(r["statusCodeDistribution"].size()));
  for (const auto& [code, n] : r["statusCodeDistribution"].items()) {
    EXPECT_THAT(html, HasSubstr("<title>" + code + ": " + std::to_string(n.get<int>()) + "</title>"));
  }
  // The tallest histogram bar is the full height; an empty bucket has none.
  EXPECT_THAT(html, HasSubstr("height=\"220.0\""));
  EXPECT_EQ(count("<script"), 0);
  EXPECT_EQ(count("src="), 0);
  EXPECT_EQ(count("href="), 0);
  EXPECT_THAT(html, HasSubstr("</html>"));
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace meshadapt::testing
