// SPDX-License-Identifier: Apache-2.0
// --max-connection-age / --max-connection-age-grace: connections are closed with GOAWAY once they reach the
// age, a client's channel reconnects without failing a call (so it re-resolves and can reach replicas added
// since: tests/deploy/scale_out_test.sh shows that part), an open call keeps its connection for the grace,
// and bad values are refused naming the flag.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <mutex>
#include <set>
#include <sstream>
#include <string>
#include <thread>

#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "server/logging.h"
#include "spdlog/sinks/ostream_sink.h"
#include "tests/server/test_util.h"
#include "tests/testing/mesh_builders.h"

namespace meshadapt::testing {
namespace {

using ::testing::HasSubstr;

// The server's log lines (text format) while it lives; restores stderr logging when destroyed.
class CapturedLog {
 public:
  CapturedLog() {
    server::InitLogging(server::LogFormat::kText);
    auto logger = std::make_shared<spdlog::logger>("captured", std::make_shared<spdlog::sinks::ostream_sink_mt>(out_));
    logger->set_pattern("%v");
    spdlog::set_default_logger(std::move(logger));
  }
  ~CapturedLog() { server::InitLogging(server::LogFormat::kText); }
  std::string Text() {
    spdlog::default_logger()->flush();
    return out_.str();  // the sink writes under its own mutex; requests are done by the time this is read
  }

 private:
  std::ostringstream out_;
};

// The client addresses (ip:port, one per connection) of the GetServerInfo calls logged.
std::set<std::string> InfoPeers(const std::string& log) {
  // A plain search, not std::regex: gcc 12's <regex> trips -Wmaybe-uninitialized under ASan with -Werror.
  std::set<std::string> peers;
  const std::string key = "request method=GetServerInfo peer=";
  for (size_t at = log.find(key); at != std::string::npos; at = log.find(key, at)) {
    at += key.size();
    const size_t end = log.find_first_of(" \t\r\n", at);
    peers.insert(log.substr(at, end == std::string::npos ? std::string::npos : end - at));
  }
  return peers;
}

TEST(ConnectionAgeTest, BadValuesAreRefusedNamingTheFlag) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  for (double bad : {-1.0, nan, inf, 3e6}) {
    server::ServerOptions options = TestOptions();
    options.max_connection_age_s = bad;
    absl::StatusOr<server::ServerOptions> resolved = server::ResolveOptions(options);
    EXPECT_EQ(resolved.status().code(), absl::StatusCode::kInvalidArgument) << bad;
    EXPECT_THAT(resolved.status().message(), HasSubstr("--max-connection-age ")) << bad;
    options = TestOptions();
    options.max_connection_age_grace_s = bad;
    resolved = server::ResolveOptions(options);
    EXPECT_EQ(resolved.status().code(), absl::StatusCode::kInvalidArgument) << bad;
    EXPECT_THAT(resolved.status().message(), HasSubstr("--max-connection-age-grace")) << bad;
  }
  server::ServerOptions options = TestOptions();
  options.max_connection_age_s = 300;
  options.max_connection_age_grace_s = 30;
  EXPECT_TRUE(server::ResolveOptions(options).ok());
}

// One channel, calls every 20 ms for 2 s (and 40 calls) against a server aging connections out after 0.3 s: every call
// succeeds, and they arrive over several connections (the client reconnected after each GOAWAY). Without
// the age (control) they all come over one.
TEST(ConnectionAgeTest, ClientsReconnectAfterTheAgeWithoutFailingCalls) {
  for (const double age_s : {0.3, 0.0}) {
    SCOPED_TRACE(age_s);
    CapturedLog log;
    server::ServerOptions options = TestOptions();
    options.max_connection_age_s = age_s;
    std::set<std::string> peers;
    int calls = 0;
    {
      TestServer server(options);
      auto stub = server.Stub();
      // At least 2 s (about 6 ages) and 40 calls, at most 10 s (a slow machine, or TSan).
      const auto start = std::chrono::steady_clock::now();
      while (std::chrono::steady_clock::now() < start + std::chrono::seconds(calls < 40 ? 10 : 2)) {
        grpc::ClientContext context;
        context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(5));
        v1::GetServerInfoResponse info;
        const grpc::Status status = stub->GetServerInfo(&context, v1::GetServerInfoRequest(), &info);
        ASSERT_TRUE(status.ok()) << "call " << calls << ": " << status.error_message();
        ++calls;
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
      }
    }
    peers = InfoPeers(log.Text());
    std::printf("[ figures ] max connection age %.1f s: %d calls over %zu connections\n", age_s, calls, peers.size());
    EXPECT_GE(calls, 40);
    if (age_s > 0) {
      // 2 s / (0.3 s +-10% jitter): 7 connections measured; at least 5 on a loaded machine.
      EXPECT_GE(peers.size(), 5u) << calls << " calls";
    } else {
      EXPECT_EQ(peers.size(), 1u);
    }
  }
}

// A Coarsen call open across several ages completes (grace unlimited); with a short grace it is cut.
TEST(ConnectionAgeTest, OpenCallsGetTheGrace) {
  const core::Mesh mesh = QuadGrid(20, 20);
  const core::Region region = Box(4, 4, 16, 16);
  const auto requests = RequestStream(mesh, &region, 1, false, 4096);
  ASSERT_GE(requests.size(), 2u);
  for (const double grace_s : {0.0, 0.3}) {
    SCOPED_TRACE(grace_s);
    server::ServerOptions options = TestOptions();
    options.max_connection_age_s = 0.3;
    options.max_connection_age_grace_s = grace_s;
    TestServer server(options);
    auto stub = server.Stub();
    OpenCall call(stub.get());
    ASSERT_TRUE(call.Send(requests[0]));
    // Past the age (GOAWAY at 0.27-0.33 s) and, for the short grace, past age + grace.
    std::this_thread::sleep_for(std::chrono::milliseconds(1200));
    bool sent = true;
    for (size_t i = 1; i < requests.size() && sent; ++i) sent = call.Send(requests[i]);
    const CallResult result = call.Close(mesh.nverts());
    if (grace_s == 0) {
      ASSERT_TRUE(sent);
      ASSERT_TRUE(result.status.ok()) << result.status.error_message();
      EXPECT_EQ(result.mesh, CoarsenInProcess(mesh, region, 1).mesh);
    } else {
      EXPECT_EQ(result.status.error_code(), grpc::StatusCode::UNAVAILABLE) << result.status.error_message();
    }
    // New calls go on over a new connection either way.
    EXPECT_TRUE(RunCall(stub.get(), requests).status.ok());
  }
}

}  // namespace
}  // namespace meshadapt::testing
