// SPDX-License-Identifier: Apache-2.0
#include "server/worker_pool.h"

#include <algorithm>
#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"

namespace meshadapt::server {

WorkerPool::WorkerPool(int threads, int max_queued, std::function<void()> on_change)
    : max_queued_(max_queued), on_change_(std::move(on_change)) {
  workers_.reserve(static_cast<size_t>(threads));
  for (int i = 0; i < threads; ++i) workers_.emplace_back([this] { Loop(); });
}

WorkerPool::~WorkerPool() { Stop(); }

bool WorkerPool::TrySubmit(std::function<void()> job, std::function<void()> then) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (stopping_ || static_cast<int>(jobs_.size()) >= max_queued_) return false;
    jobs_.push_back(Job{std::move(job), std::move(then)});
  }
  cv_.notify_one();
  if (on_change_) on_change_();
  return true;
}

void WorkerPool::Stop() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (stopping_ && workers_.empty()) return;
    stopping_ = true;
  }
  cv_.notify_all();
  for (std::thread& t : workers_) {
    if (t.joinable()) t.join();
  }
  std::lock_guard<std::mutex> lock(mu_);
  workers_.clear();
}

int WorkerPool::queued() const {
  std::lock_guard<std::mutex> lock(mu_);
  return static_cast<int>(jobs_.size());
}

int WorkerPool::running() const {
  std::lock_guard<std::mutex> lock(mu_);
  return running_;
}

void WorkerPool::Loop() {
  for (;;) {
    Job job;
    {
      std::unique_lock<std::mutex> lock(mu_);
      cv_.wait(lock, [this] { return stopping_ || !jobs_.empty(); });
      // Queued jobs still run when stopping: each one owns a call that must be finished.
      if (jobs_.empty()) return;
      job = std::move(jobs_.front());
      jobs_.pop_front();
      ++running_;
    }
    if (on_change_) on_change_();
    job.run();
    {
      std::lock_guard<std::mutex> lock(mu_);
      --running_;
    }
    if (on_change_) on_change_();
    if (job.then) job.then();
  }
}

Admission::Ticket& Admission::Ticket::operator=(Ticket&& other) noexcept {
  if (this != &other) {
    Release();
    owner_ = std::exchange(other.owner_, nullptr);
    bytes_ = std::exchange(other.bytes_, 0);
  }
  return *this;
}

void Admission::Ticket::Release() {
  if (owner_ == nullptr) return;
  std::lock_guard<std::mutex> lock(owner_->mu_);
  --owner_->admitted_;
  owner_->memory_ -= bytes_;
  owner_ = nullptr;
  bytes_ = 0;
}

namespace {

std::string Mib(int64_t bytes) { return absl::StrFormat("%.1f MiB", static_cast<double>(bytes) / (1 << 20)); }

}  // namespace

bool Admission::Ticket::Grow(int64_t memory_bytes, std::string* why) {
  std::lock_guard<std::mutex> lock(owner_->mu_);
  const int64_t more = memory_bytes - bytes_;
  if (more <= 0) return true;
  if (more > owner_->max_memory_ - owner_->memory_) {
    *why = absl::StrCat("server busy: the data received so far needs about ", Mib(memory_bytes), " of memory; ",
                        Mib(owner_->memory_), " of the ", Mib(owner_->max_memory_),
                        " budget (--max-memory) are in use; retry later");
    return false;
  }
  owner_->memory_ += more;
  bytes_ = memory_bytes;
  return true;
}

bool Admission::TryAdmit(int64_t memory_bytes, int64_t eventual_bytes, Ticket* ticket, std::string* why) {
  std::lock_guard<std::mutex> lock(mu_);
  if (admitted_ >= max_requests_) {
    *why = absl::StrCat("server busy: ", admitted_, " requests in flight, the limit is ", max_requests_,
                        " (--workers + --queue); retry later");
    return false;
  }
  if (std::max(memory_bytes, eventual_bytes) > max_memory_) {
    *why = absl::StrCat("request too large: it needs about ", Mib(std::max(memory_bytes, eventual_bytes)),
                        " of memory, over the server's ", Mib(max_memory_), " budget (--max-memory)");
    return false;
  }
  if (memory_bytes > max_memory_ - memory_) {
    *why = absl::StrCat("server busy: this request needs about ", Mib(memory_bytes), " of memory; ", Mib(memory_),
                        " of the ", Mib(max_memory_), " budget (--max-memory) are in use; retry later");
    return false;
  }
  ++admitted_;
  memory_ += memory_bytes;
  ticket->Release();
  ticket->owner_ = this;
  ticket->bytes_ = memory_bytes;
  return true;
}

int Admission::admitted() const {
  std::lock_guard<std::mutex> lock(mu_);
  return admitted_;
}

int64_t Admission::memory_in_use() const {
  std::lock_guard<std::mutex> lock(mu_);
  return memory_;
}

}  // namespace meshadapt::server
