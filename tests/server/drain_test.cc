// SPDX-License-Identifier: Apache-2.0
// Draining an in-process server: health goes NOT_SERVING, new work is refused, open calls finish within the
// grace period, and calls still open after it are stopped.
#include <chrono>
#include <future>
#include <thread>

#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "tests/server/test_util.h"
#include "tests/testing/mesh_builders.h"

namespace meshadapt::testing {
namespace {

using Clock = std::chrono::steady_clock;
using Serving = grpc::health::v1::HealthCheckResponse;

TEST(DrainTest, HealthGoesNotServingAndOpenCallsFinish) {
  TestServer server;
  auto stub = server.Stub();
  const std::string address = server.address();
  const core::Mesh mesh = QuadGrid(30, 30);
  const core::Region region = Box(5, 5, 25, 25);
  const auto requests = RequestStream(mesh, &region, 1, false, 4096);
  ASSERT_EQ(Health(address), Serving::SERVING);

  OpenCall open(stub.get());
  ASSERT_TRUE(open.Send(requests[0]) && open.Send(requests[1]));
  ASSERT_TRUE(WaitFor([&] { return server.server().service().open_calls() == 1; }, std::chrono::seconds(5)));

  const auto start = Clock::now();
  std::future<void> drained =
      std::async(std::launch::async, [&] { server.server().Shutdown(std::chrono::milliseconds(10000)); });
  EXPECT_TRUE(WaitFor([&] { return Health(address) == Serving::NOT_SERVING; }, std::chrono::seconds(5)));
  EXPECT_EQ(Health(address, "meshadapt.v1.MeshAdaptService"), Serving::NOT_SERVING);
  // New work is refused while the open call goes on.
  const CallResult refused = RunCall(stub.get(), requests);
  EXPECT_EQ(refused.status.error_code(), grpc::StatusCode::UNAVAILABLE) << refused.status.error_message();
  EXPECT_THAT(refused.status.error_message(), ::testing::HasSubstr("shutting down"));
  EXPECT_EQ(drained.wait_for(std::chrono::milliseconds(0)), std::future_status::timeout);

  for (size_t i = 2; i < requests.size(); ++i) ASSERT_TRUE(open.Send(requests[i]));
  const CallResult finished = open.Close(mesh.nverts());
  EXPECT_TRUE(finished.status.ok()) << finished.status.error_message();
  EXPECT_EQ(finished.mesh, CoarsenInProcess(mesh, region, 1).mesh);
  ASSERT_EQ(drained.wait_for(std::chrono::seconds(10)), std::future_status::ready);
  EXPECT_LT(std::chrono::duration<double>(Clock::now() - start).count(), 9.0);  // did not wait out the grace
}

TEST(DrainTest, CallsStillOpenAfterTheGracePeriodAreStopped) {
  server::ServerOptions options = TestOptions();
  TestServer server(options);
  auto stub = server.Stub();
  const core::Mesh mesh = QuadGrid(20, 20);
  const core::Region region = Box(2, 2, 18, 18);
  const auto requests = RequestStream(mesh, &region, 1, false, 2048);
  OpenCall open(stub.get());
  ASSERT_TRUE(open.Send(requests[0]));
  ASSERT_TRUE(WaitFor([&] { return server.server().service().open_calls() == 1; }, std::chrono::seconds(5)));
  const auto start = Clock::now();
  server.server().Shutdown(std::chrono::milliseconds(300));
  const double ms = std::chrono::duration<double, std::milli>(Clock::now() - start).count();
  EXPECT_GE(ms, 250);
  EXPECT_LT(ms, 3000);
  const CallResult result = open.Close(mesh.nverts());
  EXPECT_FALSE(result.status.ok());
  EXPECT_EQ(server.server().service().open_calls(), 0);
}

}  // namespace
}  // namespace meshadapt::testing
