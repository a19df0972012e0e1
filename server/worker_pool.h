// SPDX-License-Identifier: Apache-2.0
// The bounded pool the core runs on (never a gRPC thread), and admission by request count and memory.
#ifndef MESHADAPT_SERVER_WORKER_POOL_H_
#define MESHADAPT_SERVER_WORKER_POOL_H_

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace meshadapt::server {

// `threads` workers take jobs in submission order from a queue of at most `max_queued` jobs.
class WorkerPool {
 public:
  // `on_change` (may be empty) runs after every change of queued() or running(), outside the pool's lock.
  WorkerPool(int threads, int max_queued, std::function<void()> on_change = {});
  ~WorkerPool();  // Stop()
  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;

  // Queues `job`; false (and `job` dropped) when the queue is full or the pool is stopping. `then` (may be
  // empty) runs on the same worker after `job`, once the worker counts as free again: whatever a caller may
  // observe as "done" (a finished call) belongs there, so that it never sees a done job on a busy worker.
  bool TrySubmit(std::function<void()> job, std::function<void()> then = {});
  // Runs what is queued, then joins the workers. Idempotent.
  void Stop();

  int threads() const { return static_cast<int>(workers_.size()); }
  int queued() const;
  int running() const;

 private:
  void Loop();

  const int max_queued_;
  const std::function<void()> on_change_;
  mutable std::mutex mu_;
  std::condition_variable cv_;
  struct Job {
    std::function<void()> run;
    std::function<void()> then;
  };
  std::deque<Job> jobs_;
  int running_ = 0;
  bool stopping_ = false;
  std::vector<std::thread> workers_;
};

// Counts admitted requests and their estimated memory against fixed limits. A request is admitted from
// its header until it finishes, so a slow upload holds its place; its memory is reserved as its data
// arrives (Grow), so a header alone cannot claim the budget.
class Admission {
 public:
  Admission(int max_requests, int64_t max_memory_bytes) : max_requests_(max_requests), max_memory_(max_memory_bytes) {}

  // Releases its share when destroyed or moved from.
  class Ticket {
   public:
    Ticket() = default;
    Ticket(Ticket&& other) noexcept { *this = std::move(other); }
    Ticket& operator=(Ticket&& other) noexcept;
    ~Ticket() { Release(); }
    bool held() const { return owner_ != nullptr; }
    int64_t bytes() const { return bytes_; }
    void Release();
    // Raises the reservation to `memory_bytes` (never lowers it); false with `why` set (for
    // RESOURCE_EXHAUSTED) when the budget has no room, the reservation unchanged. Precondition: held().
    bool Grow(int64_t memory_bytes, std::string* why);

   private:
    friend class Admission;
    Admission* owner_ = nullptr;
    int64_t bytes_ = 0;
  };

  // On success fills `ticket`; otherwise returns false and sets `why` (for RESOURCE_EXHAUSTED).
  bool TryAdmit(int64_t memory_bytes, Ticket* ticket, std::string* why) {
    return TryAdmit(memory_bytes, memory_bytes, ticket, why);
  }
  // Reserves `memory_bytes` now for a request that will need `eventual_bytes` once all its data is in:
  // refused at once ("request too large") if that can never fit the budget.
  bool TryAdmit(int64_t memory_bytes, int64_t eventual_bytes, Ticket* ticket, std::string* why);

  int admitted() const;
  int64_t memory_in_use() const;
  int max_requests() const { return max_requests_; }
  int64_t max_memory_bytes() const { return max_memory_; }

 private:
  const int max_requests_;
  const int64_t max_memory_;
  mutable std::mutex mu_;
  int admitted_ = 0;
  int64_t memory_ = 0;
};

}  // namespace meshadapt::server

#endif  // MESHADAPT_SERVER_WORKER_POOL_H_
