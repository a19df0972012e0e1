// SPDX-License-Identifier: Apache-2.0
// One Coarsen job as a worker runs it: validate, select, coarsen (or not, for a dry run), measure, checksum.
// No gRPC here; the reactor in coarsen_service.cc feeds it and streams its outcome.
#ifndef MESHADAPT_SERVER_COARSEN_JOB_H_
#define MESHADAPT_SERVER_COARSEN_JOB_H_

#include <array>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <limits>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "core/adapt.h"
#include "core/coarsen.h"
#include "core/refine.h"
#include "core/field_transfer.h"
#include "core/mesh.h"
#include "proto/wire/mesh_wire.h"
#include "server/proto_convert.h"

namespace meshadapt::server {

// Why a call should stop. Shared by the reactor (client cancel), the server (drain past the grace period)
// and the worker that polls it; the first reason set wins.
class CallControl {
 public:
  enum class Reason : int { kNone = 0, kClient, kDeadline, kShutdown, kIdle };

  explicit CallControl(std::chrono::system_clock::time_point deadline) : deadline_(deadline) { Touch(); }

  void Stop(Reason reason) {
    int none = 0;
    reason_.compare_exchange_strong(none, static_cast<int>(reason));
  }
  // Also notices a deadline that passed before gRPC's own timer fired.
  bool ShouldStop() {
    if (reason_.load() == 0 && std::chrono::system_clock::now() >= deadline_) Stop(Reason::kDeadline);
    return reason_.load() != 0;
  }
  Reason reason() const { return static_cast<Reason>(reason_.load()); }
  // CANCELLED (client), DEADLINE_EXCEEDED, UNAVAILABLE (shutdown, idle upload); OK if not stopped.
  absl::Status StopStatus() const;

  // The idle watch (--idle-timeout): while the server waits for request messages, the reactor touches the
  // control on every message and holds an action that ends the call; the service's watchdog runs it once a
  // call has been silent too long. ClearIdleAction (all data in, or the call done) ends the watch.
  void Touch() { last_message_ns_ = std::chrono::steady_clock::now().time_since_epoch().count(); }
  std::chrono::steady_clock::time_point last_message() const {
    return std::chrono::steady_clock::time_point(std::chrono::steady_clock::duration(last_message_ns_.load()));
  }
  void SetIdleAction(std::function<void()> action) {
    std::lock_guard<std::recursive_mutex> lock(idle_mu_);
    idle_action_ = std::move(action);
  }
  void ClearIdleAction() { SetIdleAction({}); }
  bool watching_idle() {
    std::lock_guard<std::recursive_mutex> lock(idle_mu_);
    return static_cast<bool>(idle_action_);
  }
  // Runs the action at most once, if the call is still silent after `timeout`. The lock keeps the reactor
  // alive (OnDone clears the action first) and excludes a message being handled (HoldIdleWatch); it is
  // recursive because the action's Finish may run OnDone on this thread.
  void FireIdle(std::chrono::steady_clock::duration timeout) {
    std::lock_guard<std::recursive_mutex> lock(idle_mu_);
    if (std::chrono::steady_clock::now() - last_message() < timeout) return;
    std::function<void()> action = std::move(idle_action_);
    idle_action_ = nullptr;
    if (action) action();
  }
  // Held while a message is handled, so the watchdog never ends a call in the middle of it.
  std::unique_lock<std::recursive_mutex> HoldIdleWatch() { return std::unique_lock<std::recursive_mutex>(idle_mu_); }

 private:
  const std::chrono::system_clock::time_point deadline_;
  std::atomic<int> reason_{0};
  std::atomic<std::chrono::steady_clock::rep> last_message_ns_{0};
  std::recursive_mutex idle_mu_;
  std::function<void()> idle_action_;
};

// Stage and fraction for progress events (the v1::Stage numbers).
using ProgressFn = std::function<void(v1::Stage stage, double fraction)>;

struct JobOutcome {
  absl::Status status;
  core::Mesh output;
  std::vector<std::string> warnings;     // validation warnings
  core::CoarsenDiagnostics diagnostics;  // the core's; for a dry run, counts, region and quality
  // OPERATION_REFINE / OPERATION_ADAPT: the core's own diagnostics (`diagnostics` holds their common part).
  std::optional<core::RefineDiagnostics> refine;
  std::optional<core::AdaptDiagnostics> adapt;
  wire::Provenance provenance;           // the core's maps (empty when unchanged: the identity)
  core::MeshSets sets;                   // the request's sets on `output`
  std::vector<core::Field> fields;       // the request's fields on `output`
  std::vector<core::FieldTransferReport> field_reports;
  bool unchanged = false;
  core::Id kept_cells = 0, kept_nodes = 0;  // core::CoarsenResult's (a piece's stitch needs them)
  std::array<uint8_t, 32> sha256{};
  double validate_ms = 0, coarsen_ms = 0, checksum_ms = 0;
};

// Runs the job. The status is INVALID_ARGUMENT for an invalid mesh (core::Validate's message), a region the
// core refuses (core::SelectRegion's) or one that selects no cell, a size field that does not fit the mesh
// (core::CheckSizeField's, prefixed "header.") or a side set it names that is out of range; the core's own
// status otherwise
// (UNIMPLEMENTED for HEX8, INTERNAL for a bug); control->StopStatus() when stopped. Exceptions (bad_alloc)
// become INTERNAL. threads: the request's budget (ServerOptions::threads_per_request) for validation and
// the core (core::CoarsenOptions::threads); the result does not depend on it. spec.operation picks
// core::Coarsen, core::Refine or core::Adapt (their errors pass through the same way); a refined or adapted
// mesh over max_output_cells (the server's --max-cells) is RESOURCE_EXHAUSTED.
JobOutcome RunCoarsenJob(const CoarsenSpec& spec, core::Mesh mesh, CallControl* control, const ProgressFn& progress,
                         int threads = 1, int64_t max_output_cells = std::numeric_limits<int64_t>::max());

}  // namespace meshadapt::server

#endif  // MESHADAPT_SERVER_COARSEN_JOB_H_
