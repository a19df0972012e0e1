// SPDX-License-Identifier: Apache-2.0
// MeshAdaptService on gRPC's callback API: one reactor per Coarsen call, the core on the worker pool.
#ifndef MESHADAPT_SERVER_COARSEN_SERVICE_H_
#define MESHADAPT_SERVER_COARSEN_SERVICE_H_

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <unordered_map>

#include "grpcpp/grpcpp.h"
#include "meshadapt/v1/meshadapt.grpc.pb.h"
#include "server/coarsen_job.h"
#include "server/metrics.h"
#include "server/server_options.h"
#include "server/worker_pool.h"

namespace meshadapt::server {

namespace v1 = ::meshadapt::v1;

class CoarsenReactor;

class CoarsenService final : public v1::MeshAdaptService::CallbackService {
 public:
  // `options` resolved (workers and max_memory_bytes set); `metrics` outlives the service.
  CoarsenService(const ServerOptions& options, Metrics* metrics);
  ~CoarsenService() override;

  grpc::ServerBidiReactor<v1::CoarsenRequest, v1::CoarsenResponse>* Coarsen(
      grpc::CallbackServerContext* context) override;
  grpc::ServerUnaryReactor* GetServerInfo(grpc::CallbackServerContext* context, const v1::GetServerInfoRequest* request,
                                          v1::GetServerInfoResponse* response) override;

  // Drain: from now on new Coarsen calls get UNAVAILABLE; the open ones go on.
  void StartDraining() { draining_ = true; }
  bool draining() const { return draining_; }
  // Waits until no Coarsen call is open or `until`; true if none is.
  bool WaitIdle(std::chrono::steady_clock::time_point until);
  // Asks every open call's job to stop (their status follows `reason`).
  void StopAll(CallControl::Reason reason);
  // Runs the queued jobs and joins the workers (after the gRPC server has shut down).
  void StopWorkers() { pool_.Stop(); }

  int open_calls() const;
  const WorkerPool& pool() const { return pool_; }
  const Admission& admission() const { return admission_; }
  const ServerOptions& options() const { return options_; }

 private:
  friend class CoarsenReactor;
  void CallStarted(const std::shared_ptr<CallControl>& control);
  void CallDone(const CallControl* control);
  std::string NextRequestId();
  void UpdatePoolGauges();
  void WatchIdle();  // the watchdog thread's loop (--idle-timeout)

  const ServerOptions options_;
  Metrics* metrics_;
  WorkerPool pool_;
  Admission admission_;
  std::atomic<bool> draining_{false};
  std::atomic<uint64_t> next_id_{1};
  std::string id_prefix_;

  mutable std::mutex calls_mu_;
  std::condition_variable calls_cv_;
  std::unordered_map<const CallControl*, std::shared_ptr<CallControl>> calls_;
  bool stopping_ = false;  // guarded by calls_mu_; ends the watchdog
  std::thread watchdog_;
};

}  // namespace meshadapt::server

#endif  // MESHADAPT_SERVER_COARSEN_SERVICE_H_
