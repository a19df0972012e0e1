// SPDX-License-Identifier: Apache-2.0
// The bounded pool and admission, without gRPC.
#include "server/worker_pool.h"

#include <atomic>
#include <chrono>
#include <future>
#include <string>
#include <thread>

#include "gmock/gmock.h"
#include "gtest/gtest.h"

namespace meshadapt::server {
namespace {

TEST(WorkerPoolTest, QueueIsBoundedAndStopRunsWhatIsQueued) {
  WorkerPool pool(1, 2);
  std::promise<void> release;
  std::shared_future<void> gate = release.get_future().share();
  std::atomic<int> ran{0};
  ASSERT_TRUE(pool.TrySubmit([&] {
    gate.wait();
    ++ran;
  }));
  // The worker holds the first job; two more fit in the queue, a fourth does not.
  for (int i = 0; i < 100 && pool.running() == 0; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  EXPECT_EQ(pool.running(), 1);
  EXPECT_TRUE(pool.TrySubmit([&] { ++ran; }));
  EXPECT_TRUE(pool.TrySubmit([&] { ++ran; }));
  EXPECT_FALSE(pool.TrySubmit([&] { ++ran; }));
  EXPECT_EQ(pool.queued(), 2);
  release.set_value();
  pool.Stop();
  EXPECT_EQ(ran.load(), 3);
  EXPECT_FALSE(pool.TrySubmit([] {}));
}

TEST(AdmissionTest, CountsRequestsAndMemoryAndReleasesThem) {
  Admission admission(2, 1000);
  Admission::Ticket a, b, c;
  std::string why;
  EXPECT_TRUE(admission.TryAdmit(600, &a, &why));
  EXPECT_FALSE(admission.TryAdmit(500, &b, &why));
  EXPECT_THAT(why, ::testing::HasSubstr("budget (--max-memory) are in use"));
  EXPECT_FALSE(admission.TryAdmit(5000, &b, &why));
  EXPECT_THAT(why, ::testing::HasSubstr("request too large"));
  EXPECT_TRUE(admission.TryAdmit(400, &b, &why));
  EXPECT_FALSE(admission.TryAdmit(0, &c, &why));
  EXPECT_THAT(why, ::testing::HasSubstr("2 requests in flight"));
  EXPECT_EQ(admission.admitted(), 2);
  EXPECT_EQ(admission.memory_in_use(), 1000);
  {
    Admission::Ticket moved = std::move(a);
    EXPECT_FALSE(a.held());
    EXPECT_TRUE(moved.held());
  }
  EXPECT_EQ(admission.admitted(), 1);
  EXPECT_EQ(admission.memory_in_use(), 400);
  b.Release();
  EXPECT_EQ(admission.admitted(), 0);
  EXPECT_EQ(admission.memory_in_use(), 0);
}

}  // namespace
}  // namespace meshadapt::server
