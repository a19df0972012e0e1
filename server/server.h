// SPDX-License-Identifier: Apache-2.0
// The whole server: gRPC (MeshAdaptService, health, reflection), metrics endpoint, drain and shutdown.
#ifndef MESHADAPT_SERVER_SERVER_H_
#define MESHADAPT_SERVER_SERVER_H_

#include <chrono>
#include <memory>
#include <mutex>

#include "absl/status/statusor.h"
#include "grpcpp/grpcpp.h"
#include "server/coarsen_service.h"
#include "server/metrics.h"
#include "server/server_options.h"

namespace meshadapt::server {

// Fills the defaults that depend on the machine (workers: one per CPU; max_memory_bytes: half the RAM)
// and checks the rest; INVALID_ARGUMENT naming the flag.
absl::StatusOr<ServerOptions> ResolveOptions(ServerOptions options);

// How long a drain stays up after health goes NOT_SERVING, even when idle (capped by the grace period).
inline constexpr std::chrono::milliseconds kDrainNotice{500};

class MeshAdaptServer {
 public:
  // Resolves `options`, listens and starts serving (health SERVING). INVALID_ARGUMENT for bad options or
  // unreadable TLS files, UNAVAILABLE if an address cannot be bound.
  static absl::StatusOr<std::unique_ptr<MeshAdaptServer>> Start(const ServerOptions& options);
  ~MeshAdaptServer();  // Shutdown(0) unless done

  int port() const { return port_; }
  int metrics_port() const { return metrics_port_; }  // 0 without --metrics-listen
  const ServerOptions& options() const { return options_; }

  // Drains: health NOT_SERVING, new Coarsen calls refused with UNAVAILABLE, open calls given `grace` to
  // finish (and at least kDrainNotice within it passes); then the rest are stopped (UNAVAILABLE), gRPC shuts
  // down and the workers are joined.
  // Idempotent; blocks until done.
  void Shutdown(std::chrono::milliseconds grace);

  Metrics& metrics() { return *metrics_; }
  CoarsenService& service() { return *service_; }

 private:
  MeshAdaptServer() = default;

  ServerOptions options_;
  std::unique_ptr<Metrics> metrics_;
  std::unique_ptr<CoarsenService> service_;
  std::unique_ptr<grpc::Server> server_;
  int port_ = 0;
  int metrics_port_ = 0;
  std::mutex shutdown_mu_;
  bool shut_down_ = false;
};

}  // namespace meshadapt::server

#endif  // MESHADAPT_SERVER_SERVER_H_
