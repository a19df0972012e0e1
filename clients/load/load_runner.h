// SPDX-License-Identifier: Apache-2.0
// The load generator behind meshadapt-load: C workers sending the same Coarsen request over one channel,
// closed loop (each worker sends its next request when the last one ends) or open loop (a fixed rate of
// start times), bounded by a request count and a hard time cap, every call under its own deadline.
#ifndef MESHADAPT_CLIENTS_LOAD_LOAD_RUNNER_H_
#define MESHADAPT_CLIENTS_LOAD_LOAD_RUNNER_H_

#include <atomic>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "clients/coarsen_client.h"
#include "core/coarsen.h"
#include "core/mesh.h"
#include "grpcpp/support/status.h"

namespace meshadapt::load {

struct LoadOptions {
  client::ClientOptions client;  // target (comma lists and dns:/// balanced round-robin), TLS, chunk size
  double timeout_s = 20;         // deadline of each call; 0: none (ghz's -t 0)
  int concurrency = 1;           // calls in flight at most (one worker thread each)
  int64_t requests = 0;          // calls to make; 0: until duration_s
  double duration_s = 600;       // hard cap on the run: calls still open then are cancelled and not counted
  double rps = 0;                // open loop: call i starts at i / rps seconds (or when a worker frees up); 0: closed
  core::Region region;
  int levels = 1;
  bool dry_run = false;
  double connect_timeout_s = 10;  // to wait for a first ready connection before the clock starts
};

// One finished call.
struct CallRecord {
  int64_t latency_ns = 0;    // from the call's start to its status
  int64_t timestamp_ns = 0;  // the call's start, Unix time (ghz's details[].timestamp)
  grpc::StatusCode code = grpc::StatusCode::OK;
  std::string error;            // the status message of a failed call
  uint64_t bytes_sent = 0;      // serialized request messages
  uint64_t bytes_received = 0;  // serialized response messages
  uint64_t cells_out = 0;       // from the summary (OK calls)
};

struct LoadResult {
  std::vector<CallRecord> calls;  // by start time
  // Tallied as the calls finish, so a long run's records stay small.
  std::map<std::string, int64_t> errors;  // "CODE: message" -> calls
  std::map<std::string, int64_t> peers;   // the server address that took the call -> calls
  int64_t total_ns = 0;                   // first start to last finish (or the cap)
  std::string end_reason;                 // "normal" (count reached), "timeout" (duration reached), "cancel" (SIGINT)
  int64_t unfinished = 0;                 // calls cancelled at the end of the run, not in `calls`
  int64_t late = 0;                       // open loop: calls that started over one interval after their slot
  uint64_t cells_in = 0;                  // cells of the mesh each call sends
};

// Runs the load. UNAVAILABLE if no connection is ready within connect_timeout_s; INVALID_ARGUMENT for bad
// options. `interrupted` (may be null; a signal handler may set it) is polled: when it turns true the run
// ends as "cancel".
absl::StatusOr<LoadResult> RunLoad(const core::Mesh& mesh, const LoadOptions& options,
                                   const std::atomic<bool>* interrupted = nullptr);

// The gRPC code's canonical name: "OK", "RESOURCE_EXHAUSTED", ...
std::string CodeName(grpc::StatusCode code);

}  // namespace meshadapt::load

#endif  // MESHADAPT_CLIENTS_LOAD_LOAD_RUNNER_H_
