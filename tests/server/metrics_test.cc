// SPDX-License-Identifier: Apache-2.0
// The conventional metrics next to meshadapt_*: grpc_server_* (go-grpc-prometheus names and labels) for
// every RPC, health included; process_* read at scrape time; meshadapt_build_info.
#include <fcntl.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <ctime>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "tests/server/test_util.h"
#include "tests/testing/mesh_builders.h"

namespace meshadapt::testing {
namespace {

// "name{labels}" (as the text format writes it, labels sorted) -> value.
std::map<std::string, double> Samples(const std::string& text) {
  std::map<std::string, double> samples;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) {
    if (line.empty() || line[0] == '#') continue;
    const size_t space = line.rfind(' ');
    if (space == std::string::npos) continue;
    samples[line.substr(0, space)] = std::strtod(line.c_str() + space + 1, nullptr);
  }
  return samples;
}

// -1 when absent.
double Value(const std::map<std::string, double>& samples, const std::string& key) {
  const auto it = samples.find(key);
  return it == samples.end() ? -1 : it->second;
}

std::string Labels(const std::string& type, const std::string& service, const std::string& method) {
  return "grpc_method=\"" + method + "\",grpc_service=\"" + service + "\",grpc_type=\"" + type + "\"";
}

TEST(MetricsTest, GrpcServerMetricsCountEachCallAndItsMessages) {
  server::ServerOptions options = TestOptions();
  options.metrics_listen = "127.0.0.1:0";
  TestServer server(options);
  auto stub = server.Stub();
  const core::Mesh mesh = QuadGrid(12, 12);
  const core::Region region = Box(2, 2, 10, 10);
  const auto requests = RequestStream(mesh, &region, 1, false, 2048);
  ASSERT_GE(requests.size(), 3u);
  const CallResult result = RunCall(stub.get(), requests);
  ASSERT_TRUE(result.status.ok()) << result.status.error_message();
  ASSERT_EQ(Health(server.address()), grpc::health::v1::HealthCheckResponse::SERVING);

  const std::string coarsen = Labels("bidi_stream", "meshadapt.v1.MeshAdaptService", "Coarsen");
  const std::string check = Labels("unary", "grpc.health.v1.Health", "Check");
  std::map<std::string, double> samples;
  // The server counts a message once its write completes, and a call once it is done (meshadapt_requests_total
  // as well), which can be just after the client has it.
  WaitFor(
      [&] {
        samples = Samples(HttpGet(server.server().metrics_port(), "/metrics"));
        return Value(samples, "grpc_server_msg_sent_total{" + coarsen + "}") ==
                   static_cast<double>(result.responses.size()) &&
               Value(samples, "grpc_server_handled_total{grpc_code=\"OK\"," + check + "}") == 1 &&
               Value(samples, R"(meshadapt_requests_total{code="OK",method="Coarsen"})") == 1;
      },
      std::chrono::seconds(5));
  EXPECT_EQ(Value(samples, "grpc_server_started_total{" + coarsen + "}"), 1);
  EXPECT_EQ(Value(samples, "grpc_server_handled_total{grpc_code=\"OK\"," + coarsen + "}"), 1);
  EXPECT_EQ(Value(samples, "grpc_server_msg_received_total{" + coarsen + "}"), static_cast<double>(requests.size()));
  EXPECT_EQ(Value(samples, "grpc_server_msg_sent_total{" + coarsen + "}"),
            static_cast<double>(result.responses.size()));
  EXPECT_EQ(Value(samples, "grpc_server_handling_seconds_count{" + coarsen + "}"), 1);
  EXPECT_GT(Value(samples, "grpc_server_handling_seconds_sum{" + coarsen + "}"), 0);
  EXPECT_EQ(Value(samples, "grpc_server_handling_seconds_bucket{" + coarsen + ",le=\"+Inf\"}"), 1);
  // Health goes through the same interceptor: one unary call, one message each way.
  EXPECT_EQ(Value(samples, "grpc_server_started_total{" + check + "}"), 1);
  EXPECT_EQ(Value(samples, "grpc_server_handled_total{grpc_code=\"OK\"," + check + "}"), 1);
  EXPECT_EQ(Value(samples, "grpc_server_msg_received_total{" + check + "}"), 1);
  EXPECT_EQ(Value(samples, "grpc_server_msg_sent_total{" + check + "}"), 1);
  // The service's own metrics are still there.
  EXPECT_EQ(Value(samples, R"(meshadapt_requests_total{code="OK",method="Coarsen"})"), 1);
  EXPECT_EQ(Value(samples, R"(meshadapt_cells_total{direction="in"})"), 144);

  // A refused call (a header, then no data): handled with its code.
  EXPECT_EQ(RunCall(stub.get(), {requests[0]}).status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  grpc::ClientContext context;
  v1::GetServerInfoResponse info;
  ASSERT_TRUE(stub->GetServerInfo(&context, v1::GetServerInfoRequest(), &info).ok());
  const std::string info_labels = Labels("unary", "meshadapt.v1.MeshAdaptService", "GetServerInfo");
  WaitFor(
      [&] {
        samples = Samples(HttpGet(server.server().metrics_port(), "/metrics"));
        return Value(samples, "grpc_server_handled_total{grpc_code=\"OK\"," + info_labels + "}") == 1;
      },
      std::chrono::seconds(5));
  EXPECT_EQ(Value(samples, "grpc_server_started_total{" + coarsen + "}"), 2);
  EXPECT_EQ(Value(samples, "grpc_server_handled_total{grpc_code=\"INVALID_ARGUMENT\"," + coarsen + "}"), 1);
  EXPECT_EQ(Value(samples, "grpc_server_handled_total{grpc_code=\"OK\"," + coarsen + "}"), 1);
  EXPECT_EQ(Value(samples, "grpc_server_handled_total{grpc_code=\"OK\"," + info_labels + "}"), 1);
  EXPECT_EQ(Value(samples, "grpc_server_msg_received_total{" + info_labels + "}"), 1);
}

TEST(MetricsTest, ProcessMetricsAndBuildInfo) {
  server::ServerOptions options = TestOptions();
  options.metrics_listen = "127.0.0.1:0";
  TestServer server(options);
  const int port = server.server().metrics_port();
  const std::map<std::string, double> before = Samples(HttpGet(port, "/metrics"));
  EXPECT_EQ(Value(before, "meshadapt_build_info{grpc_version=\"" + grpc::Version() + "\",version=\"" +
                              std::string(MESHADAPT_VERSION) + "\"}"),
            1);
  const double now = static_cast<double>(std::time(nullptr));
  const double started = Value(before, "process_start_time_seconds");
  EXPECT_LE(started, now + 1);
  EXPECT_GT(started, now - 3600);  // this test binary has not run for an hour

  // 20 more open files, 64 MiB more resident, 0.3 s more CPU: the next scrape shows each.
  std::vector<int> fds;
  for (int i = 0; i < 20; ++i) fds.push_back(open("/dev/null", O_RDONLY | O_CLOEXEC));
  constexpr size_t kBytes = size_t{64} << 20;
  std::vector<char> memory(kBytes);
  for (size_t i = 0; i < kBytes; i += 4096) memory[i] = static_cast<char>(i);
  const std::clock_t cpu_start = std::clock();
  volatile double sink = 0;
  while (std::clock() - cpu_start < CLOCKS_PER_SEC * 3 / 10) sink = sink + 1.0;
  const std::map<std::string, double> after = Samples(HttpGet(port, "/metrics"));
  for (int fd : fds) close(fd);

  const double fds_added = Value(after, "process_open_fds") - Value(before, "process_open_fds");
  EXPECT_GE(fds_added, 18) << "the scrapes' own sockets may differ by one or two";
  EXPECT_LE(fds_added, 22);
  EXPECT_GE(Value(after, "process_resident_memory_bytes") - Value(before, "process_resident_memory_bytes"),
            60.0 * (1 << 20));
  EXPECT_GE(Value(after, "process_cpu_seconds_total") - Value(before, "process_cpu_seconds_total"), 0.28);
  EXPECT_GT(Value(after, "process_max_fds"), Value(after, "process_open_fds"));
  EXPECT_GE(Value(after, "process_virtual_memory_bytes"), Value(after, "process_resident_memory_bytes"));
  EXPECT_EQ(memory[4096], static_cast<char>(4096));
}

}  // namespace
}  // namespace meshadapt::testing
