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
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "core/coarsen.h"
#include "core/mesh.h"
#include "proto/wire/mesh_wire.h"
#include "server/proto_convert.h"

namespace meshadapt::server {

// Why a call should stop. Shared by the reactor (client cancel), the server (drain past the grace period)
// and the worker that polls it; the first reason set wins.
class CallControl {
 public:
  enum class Reason : int { kNone = 0, kClient, kDeadline, kShutdown };

  explicit CallControl(std::chrono::system_clock::time_point deadline) : deadline_(deadline) {}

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
  // CANCELLED (client), DEADLINE_EXCEEDED, UNAVAILABLE (shutdown); OK if not stopped.
  absl::Status StopStatus() const;

 private:
  const std::chrono::system_clock::time_point deadline_;
  std::atomic<int> reason_{0};
};

// Stage and fraction for progress events (the v1::Stage numbers).
using ProgressFn = std::function<void(v1::Stage stage, double fraction)>;

struct JobOutcome {
  absl::Status status;
  core::Mesh output;
  std::vector<std::string> warnings;     // validation warnings
  core::CoarsenDiagnostics diagnostics;  // the core's; for a dry run, counts, region and quality
  wire::Provenance provenance;           // the core's maps (empty when unchanged: the identity)
  core::MeshSets sets;                   // the request's sets on `output`
  bool unchanged = false;
  std::array<uint8_t, 32> sha256{};
  double validate_ms = 0, coarsen_ms = 0, checksum_ms = 0;
};

// Runs the job. The status is INVALID_ARGUMENT for an invalid mesh (core::Validate's message), a region the
// core refuses (core::SelectRegion's) or one that selects no cell, a size field that does not fit the mesh
// (core::CheckSizeField's, prefixed "header.") or a side set it names that is out of range; the core's own
// status otherwise
// (UNIMPLEMENTED for HEX8, INTERNAL for a bug); control->StopStatus() when stopped. Exceptions (bad_alloc)
// become INTERNAL.
JobOutcome RunCoarsenJob(const CoarsenSpec& spec, core::Mesh mesh, CallControl* control, const ProgressFn& progress);

}  // namespace meshadapt::server

#endif  // MESHADAPT_SERVER_COARSEN_JOB_H_
