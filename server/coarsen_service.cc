// SPDX-License-Identifier: Apache-2.0
#include "server/coarsen_service.h"

#include <algorithm>
#include <deque>
#include <optional>
#include <random>
#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "proto/wire/mesh_wire.h"
#include "proto/wire/refine_wire.h"
#include "server/logging.h"
#include "server/proto_convert.h"
#include "server/status_convert.h"

namespace meshadapt::server {

using Clock = std::chrono::steady_clock;

namespace {

double MsBetween(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

void AddTiming(v1::CoarsenSummary* summary, const char* stage, double ms) {
  v1::StageTiming* t = summary->add_stage_timings();
  t->set_stage(stage);
  t->set_ms(ms);
}

}  // namespace

// One Coarsen call. Reads on gRPC threads (copying each chunk into the mesh arrays is the only work done
// there), runs the job on the worker pool, and streams the outcome with at most one write in flight; the
// output mesh is cut into chunks one at a time as writes complete, so it is never held twice.
//
// Lifetime: gRPC calls OnDone once Finish has completed and no operation is outstanding; OnDone deletes
// the reactor. Finish is only called when no job is queued or running (the job holds `this`), and it is
// the last thing any path does with `this`.
class CoarsenReactor final : public grpc::ServerBidiReactor<v1::CoarsenRequest, v1::CoarsenResponse> {
 public:
  CoarsenReactor(CoarsenService* service, grpc::CallbackServerContext* context)
      : service_(service),
        context_(context),
        control_(std::make_shared<CallControl>(context->deadline())),
        start_(Clock::now()),
        assembler_(static_cast<size_t>(service->options_.max_message_bytes)),
        peer_(context->peer()),
        request_id_(service->NextRequestId()) {
    service_->CallStarted(control_);
    if (service_->draining()) {
      FinishEarly(absl::UnavailableError("server is shutting down and accepts no new work; retry on another replica"));
      return;
    }
    if (service_->options_.idle_timeout_s > 0) {
      control_->SetIdleAction([this] {
        control_->Stop(CallControl::Reason::kIdle);
        FinishEarly(control_->StopStatus());  // the read still pending completes with ok = false
      });
    }
    StartRead(&request_);
  }

  void OnReadDone(bool ok) override {
    // Copies: the lock's mutex must outlive `this` if finishing below deletes it.
    const std::shared_ptr<CallControl> control = control_;
    const auto hold = control->HoldIdleWatch();
    control->Touch();
    if (control->reason() == CallControl::Reason::kIdle) return;  // the watchdog has finished the call
    if (!ok) {
      control_->ClearIdleAction();
      // The client half-closed, or the call is gone.
      if (context_->IsCancelled() || control_->reason() != CallControl::Reason::kNone) {
        control_->Stop(CancelReason());
        FinishEarly(control_->StopStatus());
        return;
      }
      absl::StatusOr<core::Mesh> mesh = assembler_.Finish();
      if (!mesh.ok()) {
        FinishEarly(mesh.status());
        return;
      }
      input_ = *std::move(mesh);
      Submit();
      return;
    }
    bytes_in_ += request_.ByteSizeLong();
    const ServerOptions& options = service_->options_;
    if (bytes_in_ > static_cast<uint64_t>(options.max_request_bytes)) {
      FinishEarly(absl::ResourceExhaustedError(
          absl::StrCat("the request stream passed ", options.max_request_bytes, " bytes (--max-request-bytes)")));
      return;
    }
    const bool was_header = !assembler_.has_header();
    if (!was_header && request_.has_chunk()) {
      absl::Status reserved = ReserveFor(request_.chunk());
      if (!reserved.ok()) {
        FinishEarly(reserved);
        return;
      }
    }
    absl::Status added = assembler_.Add(request_);
    if (!added.ok()) {
      FinishEarly(added);
      return;
    }
    if (was_header) {
      const CoarsenSpec& spec = assembler_.spec();
      if (!spec.request_id.empty()) request_id_ = spec.request_id;
      absl::Status admitted = Admit(spec);
      if (!admitted.ok()) {
        FinishEarly(admitted);
        return;
      }
    }
    StartRead(&request_);
  }

  void OnWriteDone(bool ok) override {
    std::unique_lock<std::mutex> lock(mu_);
    writing_ = false;
    if (!ok) {
      // The client is gone: stop the job, drop what was left to send.
      control_->Stop(CancelReason());
      pending_.clear();
      chunker_.reset();
      final_status_ = ToGrpcStatus(control_->StopStatus());
    }
    ContinueLocked(std::move(lock));
  }

  void OnCancel() override { control_->Stop(CancelReason()); }

  void OnDone() override {
    control_->ClearIdleAction();  // the watchdog may not touch `this` from here on
    const double total_s = std::chrono::duration<double>(Clock::now() - start_).count();
    {
      // Nothing else runs now, but what the job and the writes left was written under mu_ on other
      // threads; gRPC orders OnDone after them inside its own (for TSan, uninstrumented) code. Taking
      // mu_ makes that order explicit.
      std::lock_guard<std::mutex> lock(mu_);
      Metrics* metrics = service_->metrics_;
      metrics->RequestDone("Coarsen", logged_status_.error_code(), total_s);
      metrics->AddBytes(bytes_in_, bytes_out_);
      if (logged_status_.ok()) {
        metrics->AddCells(assembler_.has_header() ? assembler_.spec().cell_count : 0, cells_out_);
      }
      Log(total_s);
    }
    service_->CallDone(control_.get());
    delete this;
  }

 private:
  // Why a call the transport cancelled ended. A client's own deadline timer cancels the stream a little
  // before the server's copy of the deadline (computed on arrival) passes: both count as the deadline.
  CallControl::Reason CancelReason() const {
    const bool deadline = std::chrono::system_clock::now() + std::chrono::milliseconds(100) >= context_->deadline();
    return deadline ? CallControl::Reason::kDeadline : CallControl::Reason::kClient;
  }

  absl::Status Admit(const CoarsenSpec& spec) {
    const ServerOptions& options = service_->options_;
    if (spec.cell_count > static_cast<uint64_t>(options.max_cells)) {
      return absl::ResourceExhaustedError(absl::StrCat("the mesh has ", spec.cell_count,
                                                       " cells; this server accepts at most ", options.max_cells,
                                                       " per request (--max-cells)"));
    }
    // Every value takes at least a byte on the wire, coordinates eight.
    const uint64_t min_wire = spec.node_count * 24 + spec.cell_count * (core::VertsPerCell(spec.cell_type) + 1) +
                              (spec.target_size_count + spec.field_value_count) * sizeof(double);
    if (min_wire > static_cast<uint64_t>(options.max_request_bytes)) {
      return absl::ResourceExhaustedError(
          absl::StrCat("the mesh needs at least ", min_wire, " bytes on the wire; this server accepts at most ",
                       options.max_request_bytes, " per request (--max-request-bytes)"));
    }
    array_bytes_total_ = wire::MeshArrayBytes(spec.cell_type, spec.node_count, spec.cell_count) +
                         (spec.target_size_count + spec.field_value_count) * sizeof(double);
    // The header alone reserves what its first message of data may bring: the rest is reserved as the
    // data arrives (ReserveFor), so a stalled upload that declares a huge mesh holds almost nothing.
    std::string why;
    if (!service_->admission_.TryAdmit(
            ReservationFor(0), kMemoryPerArrayByte * static_cast<int64_t>(array_bytes_total_), &ticket_, &why)) {
      return absl::ResourceExhaustedError(why);
    }
    return absl::OkStatus();
  }

  // The memory to hold once `array_bytes` of the mesh arrays are in: their estimate, plus the most that
  // the next message may add (a value takes at least a byte on the wire, at most 4 per wire byte in the
  // arrays), capped by the whole mesh's estimate.
  int64_t ReservationFor(uint64_t array_bytes) const {
    const uint64_t next = 4 * static_cast<uint64_t>(service_->options_.max_message_bytes);
    return kMemoryPerArrayByte * static_cast<int64_t>(std::min(array_bytes_total_, array_bytes + next));
  }

  // Grows the reservation for `chunk` before it is copied in; RESOURCE_EXHAUSTED naming --max-memory when
  // the budget has no room left for it.
  absl::Status ReserveFor(const v1::MeshChunk& chunk) {
    array_bytes_in_ += chunk.coordinates_size() * sizeof(double) + chunk.connectivity_size() * sizeof(uint32_t) +
                       chunk.block_ids_size() * sizeof(int32_t) + chunk.target_sizes_size() * sizeof(double);
    for (const v1::FieldSlice& slice : chunk.field_values()) array_bytes_in_ += slice.values_size() * sizeof(double);
    std::string why;
    if (!ticket_.Grow(ReservationFor(array_bytes_in_), &why)) return absl::ResourceExhaustedError(why);
    return absl::OkStatus();
  }

  void Submit() {
    received_at_ = Clock::now();
    {
      std::lock_guard<std::mutex> lock(mu_);
      job_active_ = true;
    }
    Progress(v1::STAGE_QUEUED, 0);
    const bool queued = service_->pool_.TrySubmit([this] { RunJob(); }, [this] { JobDone(); });
    // Once queued, the job may finish the call and free `this`: only the refusal path goes on here.
    if (!queued) {
      std::unique_lock<std::mutex> lock(mu_);
      job_active_ = false;
      pending_.clear();
      final_status_ = ToGrpcStatus(absl::UnavailableError("server is shutting down; no worker took the job"));
      ContinueLocked(std::move(lock));
    }
  }

  // On a worker. The call cannot finish while job_active_ holds, so `this` stays alive.
  void RunJob() {
    started_at_ = Clock::now();
    JobOutcome outcome = RunCoarsenJob(
        assembler_.spec(), std::move(input_), control_.get(),
        [this](v1::Stage stage, double fraction) { Progress(stage, fraction); }, service_->options_.threads_per_request,
        service_->options_.max_cells);
    input_ = core::Mesh{};
    finished_at_ = Clock::now();
    if (outcome.status.code() == absl::StatusCode::kInternal) {
      LogEvent(spdlog::level::err, "internal_error",
               {{"request_id", request_id_}, {"message", std::string(outcome.status.message())}});
    }
    std::lock_guard<std::mutex> lock(mu_);
    outcome_ = std::make_unique<JobOutcome>(std::move(outcome));
  }

  // On the same worker once the pool counts it free: from here the call may finish, and a client that sees
  // it finished finds the worker free (pool().running(), the workers_busy gauge).
  void JobDone() {
    std::unique_lock<std::mutex> lock(mu_);
    job_active_ = false;
    if (!outcome_->status.ok()) {
      final_status_ = ToGrpcStatus(outcome_->status);
    } else {
      v1::CoarsenResponse diagnostics;
      for (const std::string& w : outcome_->warnings) diagnostics.mutable_diagnostics()->add_warnings(w);
      wire::DiagnosticsToProto(outcome_->diagnostics, diagnostics.mutable_diagnostics()->mutable_coarsen());
      wire::FieldReportsToProto(outcome_->fields, outcome_->field_reports,
                                diagnostics.mutable_diagnostics()->mutable_coarsen());
      v1::CoarsenDiagnostics* core_diagnostics = diagnostics.mutable_diagnostics()->mutable_coarsen();
      if (outcome_->refine) wire::RefineDiagnosticsToProto(*outcome_->refine, core_diagnostics->mutable_refine());
      if (outcome_->adapt) wire::AdaptDiagnosticsToProto(*outcome_->adapt, core_diagnostics->mutable_adapt());
      pending_.push_back(std::move(diagnostics));
      v1::CoarsenResponse sending;
      sending.mutable_progress()->set_stage(v1::STAGE_SENDING);
      pending_.push_back(std::move(sending));
      v1::CoarsenResponse header;
      *header.mutable_output_mesh() = wire::MakeMeshHeader(outcome_->output);
      header.mutable_output_mesh()->set_provenance(!outcome_->unchanged);
      if (assembler_.spec().piece) {
        header.mutable_output_mesh()->set_kept_cells(static_cast<uint64_t>(outcome_->kept_cells));
        header.mutable_output_mesh()->set_kept_nodes(static_cast<uint64_t>(outcome_->kept_nodes));
      }
      wire::SetsToProto(outcome_->sets, header.mutable_output_mesh()->mutable_sets());
      wire::FieldsToHeader(outcome_->fields, header.mutable_output_mesh());
      pending_.push_back(std::move(header));
      chunker_.emplace(&outcome_->output, assembler_.spec().max_chunk_bytes,
                       outcome_->unchanged ? nullptr : &outcome_->provenance, nullptr, &outcome_->fields);
      cells_out_ = static_cast<uint64_t>(outcome_->output.ncells());
    }
    ContinueLocked(std::move(lock));  // may free `this`
  }

  // Thread-safe. A progress event still waiting to be written is replaced, so slow readers see the latest.
  void Progress(v1::Stage stage, double fraction) {
    std::unique_lock<std::mutex> lock(mu_);
    if (final_status_ || finish_called_) return;
    if (!pending_.empty() && pending_.back().has_progress()) pending_.pop_back();
    v1::CoarsenResponse event;
    event.mutable_progress()->set_stage(stage);
    event.mutable_progress()->set_fraction(fraction);
    pending_.push_back(std::move(event));
    ContinueLocked(std::move(lock));
  }

  // Starts the next write, or finishes the call once everything is written and no job holds `this`.
  void ContinueLocked(std::unique_lock<std::mutex> lock) {
    if (writing_ || finish_called_) return;
    if (!pending_.empty()) {
      current_ = std::move(pending_.front());
      pending_.pop_front();
      WriteCurrentLocked();
      return;
    }
    if (chunker_ && !chunker_->Done()) {
      if (!send_started_) {
        send_started_ = true;
        send_start_ = Clock::now();
      }
      current_.Clear();
      chunker_->Next(current_.mutable_output_chunk());
      WriteCurrentLocked();
      return;
    }
    if (chunker_ && !final_status_) {
      chunker_.reset();
      current_.Clear();
      FillSummary(current_.mutable_summary());
      final_status_ = grpc::Status::OK;
      WriteCurrentLocked();
      return;
    }
    if (!final_status_ || job_active_) return;
    finish_called_ = true;
    const grpc::Status status = *final_status_;
    logged_status_ = status;
    // The admission slot frees before the status leaves: a client that has its answer and sends the next
    // request at once is admitted (gRPC calls OnDone a little after the client sees the status).
    ticket_.Release();
    lock.unlock();
    Finish(status);  // may lead to OnDone on another thread: nothing may touch `this` after it
  }

  void WriteCurrentLocked() {
    writing_ = true;
    bytes_out_ += current_.ByteSizeLong();
    StartWrite(&current_);
  }

  void FillSummary(v1::CoarsenSummary* summary) {
    const JobOutcome& o = *outcome_;
    const CoarsenSpec& spec = assembler_.spec();
    summary->set_request_id(request_id_);
    summary->set_input_cells(spec.cell_count);
    summary->set_input_nodes(spec.node_count);
    summary->set_output_cells(static_cast<uint64_t>(o.output.ncells()));
    summary->set_output_nodes(static_cast<uint64_t>(o.output.nverts()));
    summary->mutable_input_quality()->set_min_scaled_jacobian(o.diagnostics.min_scaled_jacobian_before);
    summary->mutable_input_quality()->set_mean_scaled_jacobian(o.diagnostics.mean_scaled_jacobian_before);
    summary->mutable_output_quality()->set_min_scaled_jacobian(o.diagnostics.min_scaled_jacobian_after);
    summary->mutable_output_quality()->set_mean_scaled_jacobian(o.diagnostics.mean_scaled_jacobian_after);
    summary->set_unchanged(o.unchanged);
    summary->set_dry_run(spec.dry_run);
    const Clock::time_point now = Clock::now();
    AddTiming(summary, "receive", MsBetween(start_, received_at_));
    AddTiming(summary, "queue", MsBetween(received_at_, started_at_));
    AddTiming(summary, "validate", o.validate_ms);
    AddTiming(summary, "coarsen", o.coarsen_ms);
    AddTiming(summary, "checksum", o.checksum_ms);
    AddTiming(summary, "send", send_started_ ? MsBetween(send_start_, now) : 0.0);
    summary->set_output_sha256(std::string(o.sha256.begin(), o.sha256.end()));
    summary->set_bytes_received(bytes_in_);
    summary->set_bytes_sent(bytes_out_);
  }

  // For errors found before any job ran: nothing is being written then.
  void FinishEarly(const absl::Status& status) {
    std::unique_lock<std::mutex> lock(mu_);
    if (!final_status_) final_status_ = ToGrpcStatus(status);
    ContinueLocked(std::move(lock));
  }

  void Log(double total_s) {
    LogFields fields = {{"method", std::string("Coarsen")},
                        {"request_id", request_id_},
                        {"peer", peer_},
                        {"code", std::string(GrpcCodeName(logged_status_.error_code()))},
                        {"bytes_in", static_cast<int64_t>(bytes_in_)},
                        {"bytes_out", static_cast<int64_t>(bytes_out_)}};
    if (assembler_.has_header()) {
      const CoarsenSpec& spec = assembler_.spec();
      fields.push_back({"cell_type", std::string(core::CellTypeName(spec.cell_type))});
      fields.push_back({"cells_in", static_cast<int64_t>(spec.cell_count)});
      fields.push_back({"dry_run", spec.dry_run});
      fields.push_back({"operation", std::string(v1::Operation_Name(spec.operation))});
    }
    if (logged_status_.ok()) fields.push_back({"cells_out", static_cast<int64_t>(cells_out_)});
    if (received_at_ != Clock::time_point{}) fields.push_back({"receive_ms", MsBetween(start_, received_at_)});
    if (started_at_ != Clock::time_point{}) {
      fields.push_back({"queue_ms", MsBetween(received_at_, started_at_)});
      fields.push_back({"job_ms", MsBetween(started_at_, finished_at_)});
    }
    if (outcome_ != nullptr && outcome_->status.ok()) {
      fields.push_back({"validate_ms", outcome_->validate_ms});
      fields.push_back({"coarsen_ms", outcome_->coarsen_ms});
      fields.push_back({"checksum_ms", outcome_->checksum_ms});
    }
    fields.push_back({"total_ms", 1000 * total_s});
    if (!logged_status_.ok()) fields.push_back({"message", logged_status_.error_message()});
    const auto code = logged_status_.error_code();
    LogEvent(code == grpc::StatusCode::INTERNAL ? spdlog::level::err
             : code == grpc::StatusCode::OK     ? spdlog::level::info
                                                : spdlog::level::warn,
             "request", fields);
  }

  CoarsenService* const service_;
  grpc::CallbackServerContext* const context_;
  const std::shared_ptr<CallControl> control_;
  const Clock::time_point start_;
  v1::CoarsenRequest request_;
  RequestAssembler assembler_;
  Admission::Ticket ticket_;
  core::Mesh input_;
  const std::string peer_;
  std::string request_id_;
  uint64_t bytes_in_ = 0;                                // touched by reads only, which are serialized
  uint64_t array_bytes_total_ = 0, array_bytes_in_ = 0;  // the mesh arrays' bytes: announced, received
  Clock::time_point received_at_{}, started_at_{}, finished_at_{};

  std::mutex mu_;  // guards what follows; the writes, the job's end and Finish
  std::deque<v1::CoarsenResponse> pending_;
  v1::CoarsenResponse current_;
  bool writing_ = false;
  bool job_active_ = false;
  std::unique_ptr<JobOutcome> outcome_;
  std::optional<wire::MeshChunker> chunker_;
  bool send_started_ = false;
  Clock::time_point send_start_{};
  std::optional<grpc::Status> final_status_;
  bool finish_called_ = false;
  uint64_t bytes_out_ = 0;
  uint64_t cells_out_ = 0;
  grpc::Status logged_status_;
};

CoarsenService::CoarsenService(const ServerOptions& options, Metrics* metrics)
    : options_(options),
      metrics_(metrics),
      pool_(options.workers, options.workers + options.queue, [this] { UpdatePoolGauges(); }),
      admission_(options.workers + options.queue, options.max_memory_bytes) {
  std::random_device random;
  id_prefix_ = absl::StrFormat("%08x", random());
  if (options_.idle_timeout_s > 0) watchdog_ = std::thread([this] { WatchIdle(); });
}

CoarsenService::~CoarsenService() {
  {
    std::lock_guard<std::mutex> lock(calls_mu_);
    stopping_ = true;
  }
  calls_cv_.notify_all();
  if (watchdog_.joinable()) watchdog_.join();
  pool_.Stop();
}

void CoarsenService::WatchIdle() {
  const auto timeout =
      std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(options_.idle_timeout_s));
  const auto tick = std::clamp<Clock::duration>(timeout / 4, std::chrono::milliseconds(10), std::chrono::seconds(1));
  std::unique_lock<std::mutex> lock(calls_mu_);
  while (!stopping_) {
    calls_cv_.wait_for(lock, tick, [this] { return stopping_; });
    if (stopping_) break;
    const auto now = Clock::now();
    std::vector<std::shared_ptr<CallControl>> idle;
    for (const auto& [key, control] : calls_) {
      if (now - control->last_message() >= timeout && control->watching_idle()) idle.push_back(control);
    }
    // Outside calls_mu_: ending a call runs CallDone, which takes it.
    lock.unlock();
    for (const auto& control : idle) {
      LogEvent(spdlog::level::warn, "idle_upload", {{"idle_timeout_s", options_.idle_timeout_s}});
      control->FireIdle(timeout);
    }
    lock.lock();
  }
}

grpc::ServerBidiReactor<v1::CoarsenRequest, v1::CoarsenResponse>* CoarsenService::Coarsen(
    grpc::CallbackServerContext* context) {
  return new CoarsenReactor(this, context);  // deleted by its OnDone
}

grpc::ServerUnaryReactor* CoarsenService::GetServerInfo(grpc::CallbackServerContext* context,
                                                        const v1::GetServerInfoRequest* /*request*/,
                                                        v1::GetServerInfoResponse* response) {
  const auto start = Clock::now();
  response->set_version(MESHADAPT_VERSION);
  response->set_api("meshadapt.v1");
  response->add_supported_cell_types(v1::CELL_TYPE_QUAD4);
  response->add_supported_cell_types(v1::CELL_TYPE_HEX8);
  response->set_max_cells(static_cast<uint64_t>(options_.max_cells));
  response->set_max_request_bytes(static_cast<uint64_t>(options_.max_request_bytes));
  response->set_max_message_bytes(static_cast<uint64_t>(options_.max_message_bytes));
  response->set_workers(static_cast<uint32_t>(options_.workers));
  response->set_queue(static_cast<uint32_t>(options_.queue));
  response->set_max_levels(kMaxLevels);
  const std::string peer = context->peer();
  grpc::ServerUnaryReactor* reactor = context->DefaultReactor();
  reactor->Finish(grpc::Status::OK);
  const double seconds = std::chrono::duration<double>(Clock::now() - start).count();
  metrics_->RequestDone("GetServerInfo", grpc::StatusCode::OK, seconds);
  LogEvent(spdlog::level::info, "request",
           {{"method", std::string("GetServerInfo")},
            {"peer", peer},
            {"code", std::string("OK")},
            {"total_ms", 1000 * seconds}});
  return reactor;
}

bool CoarsenService::WaitIdle(std::chrono::steady_clock::time_point until) {
  std::unique_lock<std::mutex> lock(calls_mu_);
  return calls_cv_.wait_until(lock, until, [this] { return calls_.empty(); });
}

void CoarsenService::StopAll(CallControl::Reason reason) {
  std::lock_guard<std::mutex> lock(calls_mu_);
  for (auto& [key, control] : calls_) control->Stop(reason);
}

int CoarsenService::open_calls() const {
  std::lock_guard<std::mutex> lock(calls_mu_);
  return static_cast<int>(calls_.size());
}

void CoarsenService::CallStarted(const std::shared_ptr<CallControl>& control) {
  {
    std::lock_guard<std::mutex> lock(calls_mu_);
    calls_[control.get()] = control;
  }
  metrics_->in_flight().Increment();
}

void CoarsenService::CallDone(const CallControl* control) {
  metrics_->in_flight().Decrement();
  std::lock_guard<std::mutex> lock(calls_mu_);
  calls_.erase(control);
  calls_cv_.notify_all();
}

std::string CoarsenService::NextRequestId() { return absl::StrCat(id_prefix_, "-", next_id_++); }

void CoarsenService::UpdatePoolGauges() {
  metrics_->queue_depth().Set(pool_.queued());
  metrics_->workers_busy().Set(pool_.running());
}

}  // namespace meshadapt::server
