// SPDX-License-Identifier: Apache-2.0
#include "clients/load/load_runner.h"

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <iterator>
#include <memory>
#include <mutex>
#include <set>
#include <thread>
#include <utility>

#include "absl/strings/str_cat.h"
#include "grpcpp/grpcpp.h"
#include "meshadapt/v1/meshadapt.grpc.pb.h"
#include "proto/wire/mesh_wire.h"

namespace meshadapt::load {
namespace {

namespace v1 = ::meshadapt::v1;
using Clock = std::chrono::steady_clock;

std::chrono::system_clock::time_point DeadlineIn(double seconds) {
  return std::chrono::system_clock::now() + std::chrono::microseconds(static_cast<int64_t>(seconds * 1e6));
}

// What the workers share.
struct Shared {
  const LoadOptions* options = nullptr;
  v1::MeshAdaptService::Stub* stub = nullptr;
  const std::vector<v1::CoarsenRequest>* requests = nullptr;  // header, then chunks: built once
  std::vector<uint64_t> request_bytes;
  Clock::time_point start;
  Clock::time_point cap;  // the run's end: no call starts at or after it
  std::atomic<int64_t> next{0};  // the next call's index
  std::atomic<bool> stop{false};
  std::atomic<bool> capped{false};  // a worker stopped at the end before the controller saw it
  std::mutex mu;  // guards active and stop_cv's waits
  std::condition_variable stop_cv;
  std::set<grpc::ClientContext*> active;
  std::atomic<int64_t> unfinished{0}, late{0};
};

// One worker: claims call indices until the count or the stop flag ends it.
void Work(Shared* shared, LoadResult* tally) {
  const LoadOptions& options = *shared->options;
  const auto interval =
      options.rps > 0 ? std::chrono::duration<double>(1.0 / options.rps) : std::chrono::duration<double>(0);
  while (!shared->stop.load()) {
    const int64_t index = shared->next.fetch_add(1);
    if (options.requests > 0 && index >= options.requests) return;
    if (options.rps > 0) {
      const auto slot =
          shared->start + std::chrono::duration_cast<Clock::duration>(interval * static_cast<double>(index));
      if (slot >= shared->cap) {
        shared->capped.store(true);
        return;
      }
      {
        std::unique_lock<std::mutex> lock(shared->mu);
        if (shared->stop_cv.wait_until(lock, slot, [shared] { return shared->stop.load(); })) return;
      }
      if (Clock::now() - slot > interval) shared->late.fetch_add(1);
    }

    CallRecord record;
    grpc::ClientContext context;
    if (options.timeout_s > 0) context.set_deadline(DeadlineIn(options.timeout_s));
    {
      // The workers check the end themselves: on a busy machine the controller's 5 ms naps oversleep, and
      // calls started after the end ran a 1 s, 40 rps run to 47 calls.
      std::lock_guard<std::mutex> lock(shared->mu);
      if (shared->stop.load()) return;
      if (Clock::now() >= shared->cap) {
        shared->capped.store(true);
        return;
      }
      shared->active.insert(&context);
    }
    const auto call_start = Clock::now();
    record.timestamp_ns =
        std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch())
            .count();
    std::unique_ptr<grpc::ClientReaderWriter<v1::CoarsenRequest, v1::CoarsenResponse>> stream =
        shared->stub->Coarsen(&context);
    bool writing = true;
    for (size_t i = 0; i < shared->requests->size() && writing; ++i) {
      writing = stream->Write((*shared->requests)[i]);
      if (writing) record.bytes_sent += shared->request_bytes[i];
    }
    // A failed write means the server has ended the call (e.g. refused it): its status says why.
    if (writing) stream->WritesDone();
    v1::CoarsenResponse response;
    while (stream->Read(&response)) {
      record.bytes_received += response.ByteSizeLong();
      if (response.has_summary()) record.cells_out = response.summary().output_cells();
    }
    const grpc::Status status = stream->Finish();
    record.latency_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now() - call_start).count();
    {
      std::lock_guard<std::mutex> lock(shared->mu);
      shared->active.erase(&context);
    }
    // Calls the end of the run cancelled say nothing about the server.
    if (shared->stop.load() && status.error_code() == grpc::StatusCode::CANCELLED) {
      shared->unfinished.fetch_add(1);
      return;
    }
    record.code = status.error_code();
    if (!status.ok()) {
      record.error = CodeName(record.code) + ": " + status.error_message();
      ++tally->errors[record.error];
    }
    if (const std::string peer = context.peer(); !peer.empty()) ++tally->peers[peer];
    tally->calls.push_back(std::move(record));
  }
}

}  // namespace

std::string CodeName(grpc::StatusCode code) {
  static constexpr const char* kNames[] = {
      "OK",        "CANCELLED",      "UNKNOWN",           "INVALID_ARGUMENT",   "DEADLINE_EXCEEDED",
      "NOT_FOUND", "ALREADY_EXISTS", "PERMISSION_DENIED", "RESOURCE_EXHAUSTED", "FAILED_PRECONDITION",
      "ABORTED",   "OUT_OF_RANGE",   "UNIMPLEMENTED",     "INTERNAL",           "UNAVAILABLE",
      "DATA_LOSS", "UNAUTHENTICATED"};
  const int i = static_cast<int>(code);
  if (i >= 0 && i < static_cast<int>(std::size(kNames))) return kNames[i];
  return absl::StrCat("CODE_", i);
}

absl::StatusOr<LoadResult> RunLoad(const core::Mesh& mesh, const LoadOptions& options,
                                   const std::atomic<bool>* interrupted) {
  if (options.concurrency < 1) return absl::InvalidArgumentError("--concurrency must be at least 1");
  if (options.requests < 0) return absl::InvalidArgumentError("--requests must not be negative");
  if (!(options.duration_s > 0)) return absl::InvalidArgumentError("--duration must be positive");
  if (!(options.timeout_s >= 0)) return absl::InvalidArgumentError("--timeout must not be negative");
  if (options.rps < 0) return absl::InvalidArgumentError("--rps must not be negative");

  grpc::ChannelArguments args;
  // Responses come in chunks of at most what the header asks for, plus the server's small messages.
  args.SetMaxReceiveMessageSize(
      static_cast<int>(std::max(options.client.chunk_bytes, wire::kMinChunkBytes) + (size_t{1} << 20)));
  args.SetMaxSendMessageSize(-1);
  absl::StatusOr<std::shared_ptr<grpc::Channel>> channel = client::MakeChannel(options.client, args);
  if (!channel.ok()) return channel.status();
  if (!(*channel)->WaitForConnected(DeadlineIn(options.connect_timeout_s))) {
    return absl::UnavailableError(
        absl::StrCat("no connection to ", options.client.target, " within ", options.connect_timeout_s, " s"));
  }
  std::unique_ptr<v1::MeshAdaptService::Stub> stub = v1::MeshAdaptService::NewStub(*channel);

  std::vector<v1::CoarsenRequest> requests(1);
  v1::CoarsenHeader* header = requests[0].mutable_header();
  *header->mutable_mesh() = wire::MakeMeshHeader(mesh);
  wire::RegionToProto(options.region, header->mutable_region());
  header->mutable_options()->set_levels(options.levels);
  header->mutable_options()->set_dry_run(options.dry_run);
  header->mutable_options()->set_max_chunk_bytes(static_cast<uint32_t>(options.client.chunk_bytes));
  wire::MeshChunker chunker(&mesh, options.client.chunk_bytes);
  while (!chunker.Done()) chunker.Next(requests.emplace_back().mutable_chunk());

  Shared shared;
  shared.options = &options;
  shared.stub = stub.get();
  shared.requests = &requests;
  for (const v1::CoarsenRequest& r : requests) shared.request_bytes.push_back(r.ByteSizeLong());
  std::vector<LoadResult> tallies(options.concurrency);
  std::vector<std::thread> workers;
  shared.start = Clock::now();
  const auto cap = shared.start + std::chrono::microseconds(static_cast<int64_t>(options.duration_s * 1e6));
  shared.cap = cap;
  std::atomic<int> running{options.concurrency};
  for (int w = 0; w < options.concurrency; ++w) {
    workers.emplace_back([&shared, &tallies, &running, w] {
      Work(&shared, &tallies[w]);
      running.fetch_sub(1);
    });
  }
  LoadResult result;
  result.end_reason = "normal";
  // The controller: ends the run at the cap or on SIGINT by cancelling what is open.
  while (running.load() > 0) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
    const bool cancel = interrupted != nullptr && interrupted->load();
    if (!cancel && Clock::now() < cap) continue;
    result.end_reason = cancel ? "cancel" : "timeout";
    {
      std::lock_guard<std::mutex> lock(shared.mu);
      shared.stop.store(true);
      for (grpc::ClientContext* context : shared.active) context->TryCancel();
    }
    shared.stop_cv.notify_all();
    break;
  }
  for (std::thread& t : workers) t.join();
  if (result.end_reason == "normal" && shared.capped.load()) result.end_reason = "timeout";
  const auto end = Clock::now();
  result.total_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(std::min(end, cap) - shared.start).count();
  for (const LoadResult& t : tallies) {
    result.calls.insert(result.calls.end(), t.calls.begin(), t.calls.end());
  }
  // One order for the details (and CSV rows): by start time.
  std::stable_sort(result.calls.begin(), result.calls.end(),
                   [](const CallRecord& a, const CallRecord& b) { return a.timestamp_ns < b.timestamp_ns; });
  for (const LoadResult& t : tallies) {
    for (const auto& [error, n] : t.errors) result.errors[error] += n;
    for (const auto& [peer, n] : t.peers) result.peers[peer] += n;
  }
  result.unfinished = shared.unfinished.load();
  result.late = shared.late.load();
  result.cells_in = mesh.ncells();
  return result;
}

}  // namespace meshadapt::load
