// SPDX-License-Identifier: Apache-2.0
// The meshadapt-server binary as a separate process: SIGTERM with requests in flight (they complete, the
// exit status is 0, logs are JSON lines), and `meshadapt coarsen --server` giving the in-process output.
#include <signal.h>
#include <sys/wait.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "nlohmann/json.hpp"
#include "tests/server/test_util.h"
#include "tests/testing/mesh_builders.h"

namespace meshadapt::testing {
namespace {

using Serving = grpc::health::v1::HealthCheckResponse;
using ::testing::HasSubstr;

// Starts the server binary and reads its port back from --port-file.
struct ServerProcess {
  ServerProcess(const std::string& dir, std::vector<std::string> extra) : log(dir + "/server.log") {
    std::vector<std::string> argv = {MESHADAPT_SERVER_BIN, "--listen", "127.0.0.1:0", "--port-file", dir + "/port"};
    argv.insert(argv.end(), extra.begin(), extra.end());
    child = std::make_unique<ChildProcess>(argv, log);
    const std::string port_file = dir + "/port";
    WaitFor([&] { return std::filesystem::exists(port_file); }, std::chrono::seconds(15));
    std::istringstream(ReadFileOrEmpty(port_file)) >> port;
  }
  std::string address() const { return "127.0.0.1:" + std::to_string(port); }
  std::string log;
  std::unique_ptr<ChildProcess> child;
  int port = 0;
};

std::vector<nlohmann::json> JsonLines(const std::string& text) {
  std::vector<nlohmann::json> lines;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    lines.push_back(nlohmann::json::parse(line, nullptr, /*allow_exceptions=*/false));
  }
  return lines;
}

std::string MetricsText(int port);

TEST(ProcessTest, SigtermLetsRequestsInFlightCompleteAndExitsZero) {
  const std::string dir = TempDir("sigterm");
  ServerProcess server(
      dir, {"--workers", "2", "--grace-period", "20", "--log-format", "json", "--metrics-listen", "127.0.0.1:0"});
  ASSERT_GT(server.port, 0) << ReadFileOrEmpty(server.log);
  // The port can be known before the "listening" log line is written: wait for the line.
  int metrics_port = 0;
  WaitFor(
      [&] {
        for (const nlohmann::json& j : JsonLines(ReadFileOrEmpty(server.log))) {
          if (j.is_object() && j.value("event", "") == "listening") metrics_port = j.value("metrics_port", 0);
        }
        return metrics_port > 0;
      },
      std::chrono::seconds(10));
  ASSERT_GT(metrics_port, 0) << ReadFileOrEmpty(server.log);
  auto stub = v1::MeshAdaptService::NewStub(Channel(server.address()));
  const core::Mesh mesh = QuadGrid(40, 40);
  const core::Region region = Box(5, 5, 35, 35);
  const auto requests = RequestStream(mesh, &region, 2, false, 4096);
  constexpr int kCalls = 3;
  std::vector<std::unique_ptr<OpenCall>> calls;
  for (int i = 0; i < kCalls; ++i) {
    calls.push_back(std::make_unique<OpenCall>(stub.get()));
    ASSERT_TRUE(calls.back()->Send(requests[0]) && calls.back()->Send(requests[1]));
  }
  ASSERT_TRUE(
      WaitFor([&] { return MetricsText(metrics_port).find("meshadapt_in_flight_requests 3") != std::string::npos; },
              std::chrono::seconds(10)));

  ASSERT_EQ(kill(server.child->pid(), SIGTERM), 0);
  EXPECT_TRUE(WaitFor([&] { return Health(server.address()) == Serving::NOT_SERVING; }, std::chrono::seconds(10)));
  const CallResult refused = RunCall(stub.get(), requests);
  EXPECT_EQ(refused.status.error_code(), grpc::StatusCode::UNAVAILABLE) << refused.status.error_message();

  const core::Mesh expected = CoarsenInProcess(mesh, region, 2).mesh;
  for (auto& call : calls) {
    for (size_t i = 2; i < requests.size(); ++i) ASSERT_TRUE(call->Send(requests[i]));
    const CallResult result = call->Close(mesh.nverts());
    EXPECT_TRUE(result.status.ok()) << result.status.error_message();
    EXPECT_EQ(result.mesh, expected);
  }
  const int status = server.child->Wait(std::chrono::seconds(15));
  ASSERT_NE(status, -1) << "server did not exit";
  EXPECT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0);

  // One JSON object per line; one request line per call.
  int ok = 0, unavailable = 0;
  bool signal_seen = false;
  for (const nlohmann::json& j : JsonLines(ReadFileOrEmpty(server.log))) {
    ASSERT_TRUE(j.is_object()) << ReadFileOrEmpty(server.log);
    EXPECT_TRUE(j.contains("ts") && j.contains("level") && j.contains("event"));
    if (j["event"] == "signal") signal_seen = true;
    if (j["event"] != "request" || j.value("method", "") != "Coarsen") continue;
    EXPECT_TRUE(j.contains("request_id") && j.contains("peer") && j.contains("bytes_in"));
    if (j["code"] == "OK") {
      ++ok;
      EXPECT_TRUE(j.contains("coarsen_ms") && j.contains("queue_ms") && j.contains("cells_out"));
    }
    if (j["code"] == "UNAVAILABLE") ++unavailable;
  }
  EXPECT_TRUE(signal_seen);
  EXPECT_EQ(ok, kCalls);
  EXPECT_EQ(unavailable, 1);
}

std::string MetricsText(int port) { return HttpGet(port, "/metrics"); }

// Runs `meshadapt` with `args`; returns the exit code, stdout in *out, stderr in *err.
int Cli(const std::string& dir, const std::string& args, std::string* out, std::string* err) {
  const int status = RunCommand(std::string("bash -c '") + MESHADAPT_CLI + " " + args + " > " + dir + "/out.txt 2> " +
                                dir + "/err.txt'");
  *out = ReadFileOrEmpty(dir + "/out.txt");
  *err = ReadFileOrEmpty(dir + "/err.txt");
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// The report with what legitimately differs (times, paths) taken out.
nlohmann::json Comparable(const std::string& path) { return ComparableReport(path); }

// Output lines with times and paths taken out.
std::string WithoutTimes(std::string text, const std::string& path) {
  for (size_t at = text.find(path); at != std::string::npos; at = text.find(path)) text.erase(at, path.size());
  const size_t cut = text.find(", coarsening ");
  return cut == std::string::npos ? text : text.substr(0, cut);
}

TEST(ProcessTest, CliThroughTheServerMatchesInProcess) {
  const std::string dir = TempDir("cli");
  ServerProcess server(dir, {"--workers", "2"});
  ASSERT_GT(server.port, 0) << ReadFileOrEmpty(server.log);
  const std::string plate = std::string(MESHADAPT_EXAMPLES) + "/plate_with_hole.msh";
  struct Case {
    std::string region;
    std::string ext;
  };
  // --quality-field: the coarsened array comes from the provenance maps, which the server sends back.
  for (const Case& c : {Case{"--box 2.6,0.1,3.9,1.9 --levels 2 --quality-field", "vtu"},
                        Case{"--cells 100-900,1200 --levels 1", "msh"}, Case{"--block 1", "vtk"}}) {
    SCOPED_TRACE(c.region);
    std::string out_local, err_local, out_remote, err_remote;
    const std::string local = dir + "/local." + c.ext, remote = dir + "/remote." + c.ext;
    const int rc_local =
        Cli(dir, "coarsen " + plate + " " + local + " " + c.region + " --report " + dir + "/local.json", &out_local,
            &err_local);
    const int rc_remote = Cli(dir,
                              "coarsen " + plate + " " + remote + " " + c.region + " --report " + dir +
                                  "/remote.json --server " + server.address(),
                              &out_remote, &err_remote);
    EXPECT_EQ(rc_local, rc_remote) << err_remote;
    ASSERT_EQ(rc_local, 0) << err_local;
    EXPECT_EQ(ReadFileOrEmpty(local), ReadFileOrEmpty(remote)) << "output meshes differ";
    EXPECT_GT(ReadFileOrEmpty(local).size(), 1000u);
    EXPECT_EQ(Comparable(dir + "/local.json"), Comparable(dir + "/remote.json"));
    EXPECT_EQ(WithoutTimes(out_local, local), WithoutTimes(out_remote, remote));
    EXPECT_EQ(err_local, err_remote);
  }
  {
    // --transfer: the fields travel to the server and back; the output is the in-process file byte for byte.
    std::string out_local, err_local, out_remote, err_remote;
    ASSERT_EQ(Cli(dir, "convert " + plate + " " + dir + "/q.vtu --quality-field", &out_local, &err_local), 0) << err_local;
    const std::string region = " --box 2.6,0.1,3.9,1.9 --levels 2 --transfer scaled_jacobian --report ";
    ASSERT_EQ(Cli(dir, "coarsen " + dir + "/q.vtu " + dir + "/t1.vtu" + region + dir + "/t1.json", &out_local,
                  &err_local),
              0)
        << err_local;
    ASSERT_EQ(Cli(dir,
                  "coarsen " + dir + "/q.vtu " + dir + "/t2.vtu" + region + dir + "/t2.json --server " +
                      server.address(),
                  &out_remote, &err_remote),
              0)
        << err_remote;
    EXPECT_THAT(out_local, HasSubstr("fields: scaled_jacobian"));
    EXPECT_EQ(ReadFileOrEmpty(dir + "/t1.vtu"), ReadFileOrEmpty(dir + "/t2.vtu"));
    EXPECT_EQ(Comparable(dir + "/t1.json"), Comparable(dir + "/t2.json"));
  }
  {
    // A region that selects nothing: a note and exit 0 on both paths, the mesh written unchanged.
    std::string out_local, err_local, out_remote, err_remote;
    const std::string region = " --box 100,100,200,200 --report ";
    const int rc_local =
        Cli(dir, "coarsen " + plate + " " + dir + "/e1.vtu" + region + dir + "/e1.json", &out_local, &err_local);
    const int rc_remote =
        Cli(dir, "coarsen " + plate + " " + dir + "/e2.vtu" + region + dir + "/e2.json --server " + server.address(),
            &out_remote, &err_remote);
    EXPECT_EQ(rc_local, 0) << err_local;
    EXPECT_EQ(rc_remote, 0) << err_remote;
    EXPECT_THAT(out_local + err_local, HasSubstr("the region selects no cells"));
    EXPECT_THAT(out_remote + err_remote, HasSubstr("the region selects no cells"));
    EXPECT_EQ(ReadFileOrEmpty(dir + "/e1.vtu"), ReadFileOrEmpty(dir + "/e2.vtu"));
    EXPECT_EQ(Comparable(dir + "/e1.json"), Comparable(dir + "/e2.json"));
  }
  // HEX8: whatever the core says in-process, the server path says too.
  std::string out_local, err_local, out_remote, err_remote;
  const std::string bracket = std::string(MESHADAPT_EXAMPLES) + "/bracket.msh";
  const int rc_local = Cli(dir, "coarsen " + bracket + " " + dir + "/h1.vtu --block 1", &out_local, &err_local);
  const int rc_remote = Cli(dir, "coarsen " + bracket + " " + dir + "/h2.vtu --block 1 --server " + server.address(),
                            &out_remote, &err_remote);
  EXPECT_EQ(rc_local, rc_remote);
  EXPECT_EQ(err_local, err_remote);
  // No server there: exit 1 naming it.
  const int rc_down = Cli(dir, "coarsen " + plate + " " + dir + "/x.vtu --block 1 --timeout 5 --server 127.0.0.1:1",
                          &out_remote, &err_remote);
  EXPECT_EQ(rc_down, 1);
  EXPECT_THAT(err_remote, HasSubstr("server 127.0.0.1:1"));

  ASSERT_EQ(kill(server.child->pid(), SIGINT), 0);
  const int status = server.child->Wait(std::chrono::seconds(15));
  ASSERT_NE(status, -1);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0);
}

TEST(ProcessTest, HelpDocumentsTheFlags) {
  const std::string dir = TempDir("help");
  const int status = RunCommand(std::string(MESHADAPT_SERVER_BIN) + " --help > " + dir + "/help.txt");
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0);
  const std::string help = ReadFileOrEmpty(dir + "/help.txt");
  for (const char* flag : {"--listen", "--workers", "--queue", "--max-cells", "--max-request-bytes", "--metrics-listen",
                           "--tls-cert", "--tls-key", "--tls-client-ca", "--log-format", "--grace-period",
                           "--max-connection-age", "--max-connection-age-grace"}) {
    EXPECT_THAT(help, HasSubstr(flag));
  }
  // Values gRPC cannot take are refused before listening, naming the flag.
  for (const char* args : {"--max-connection-age nan", "--max-connection-age-grace -3"}) {
    const int refused = RunCommand(std::string(MESHADAPT_SERVER_BIN) + " --listen 127.0.0.1:0 " + args +
                                   " > /dev/null 2> " + dir + "/err.txt");
    EXPECT_TRUE(WIFEXITED(refused) && WEXITSTATUS(refused) == 1) << args;
    EXPECT_THAT(ReadFileOrEmpty(dir + "/err.txt"),
                HasSubstr(std::string(args).substr(0, std::string(args).find(' ')) + " "))
        << args;
  }
  const int bad = RunCommand(std::string(MESHADAPT_SERVER_BIN) + " --log-format xml > /dev/null 2>&1");
  EXPECT_TRUE(WIFEXITED(bad) && WEXITSTATUS(bad) == 2);
}

}  // namespace
}  // namespace meshadapt::testing
