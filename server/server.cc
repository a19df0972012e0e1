// SPDX-License-Identifier: Apache-2.0
#include "server/server.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <mutex>
#include <sstream>
#include <thread>
#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"
#include "core/status_macros.h"
#include "grpc/health/v1/health.pb.h"
#include "grpcpp/ext/proto_server_reflection_plugin.h"
#include "grpcpp/health_check_service_interface.h"
#include "proto/tls/pem_files.h"
#include "server/logging.h"

namespace meshadapt::server {
namespace {

absl::StatusOr<std::shared_ptr<grpc::ServerCredentials>> Credentials(const TlsOptions& tls) {
  if (!tls.enabled()) {
    if (!tls.key_file.empty() || !tls.client_ca_file.empty()) {
      return absl::InvalidArgumentError("--tls-key and --tls-client-ca need --tls-cert");
    }
    return grpc::InsecureServerCredentials();
  }
  if (tls.key_file.empty()) return absl::InvalidArgumentError("--tls-cert needs --tls-key (its private key)");
  // Checked here, file by file: gRPC reports any of these as "cannot listen on ...".
  absl::StatusOr<std::string> cert = tls::ReadPemFile("--tls-cert", tls.cert_file);
  if (!cert.ok()) return cert.status();
  RETURN_IF_ERROR(tls::CheckCertificates("--tls-cert", tls.cert_file, *cert));
  absl::StatusOr<std::string> key = tls::ReadPemFile("--tls-key", tls.key_file);
  if (!key.ok()) return key.status();
  RETURN_IF_ERROR(tls::CheckPrivateKey("--tls-key", tls.key_file, *key));
  RETURN_IF_ERROR(tls::CheckKeyMatchesCertificate(tls.cert_file, *cert, tls.key_file, *key));
  grpc::SslServerCredentialsOptions ssl(GRPC_SSL_DONT_REQUEST_CLIENT_CERTIFICATE);
  ssl.pem_key_cert_pairs.push_back({*key, *cert});
  if (!tls.client_ca_file.empty()) {
    absl::StatusOr<std::string> ca = tls::ReadPemFile("--tls-client-ca", tls.client_ca_file);
    if (!ca.ok()) return ca.status();
    RETURN_IF_ERROR(tls::CheckCertificates("--tls-client-ca", tls.client_ca_file, *ca));
    ssl.pem_root_certs = *ca;
    ssl.client_certificate_request = GRPC_SSL_REQUEST_AND_REQUIRE_CLIENT_CERTIFICATE_AND_VERIFY;
  }
  return grpc::SslServerCredentials(ssl);
}

// Seconds (checked by ResolveOptions) -> gRPC's int milliseconds, at least 1.
int Milliseconds(double seconds) { return static_cast<int>(std::max<long long>(1, std::llround(seconds * 1000))); }

}  // namespace

absl::StatusOr<ServerOptions> ResolveOptions(ServerOptions options) {
  const int cpus = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  if (options.threads_per_request < 1 || options.threads_per_request > 1024) {
    return absl::InvalidArgumentError(
        absl::StrCat("--threads-per-request ", options.threads_per_request, ": give 1 to 1024"));
  }
  // The pool's budget: every worker may run a request on threads_per_request threads at once.
  if (options.workers == 0) options.workers = std::max(1, cpus / options.threads_per_request);
  // (With one thread per request, --workers above the CPU count stays allowed, as before.)
  if (!options.oversubscribe && options.threads_per_request > 1 &&
      static_cast<int64_t>(options.workers) * options.threads_per_request > cpus) {
    return absl::InvalidArgumentError(absl::StrCat("--workers ", options.workers, " x --threads-per-request ",
                                                   options.threads_per_request, " is more than the ", cpus,
                                                   " CPUs; lower one, or pass --oversubscribe"));
  }
  if (options.max_memory_bytes == 0) {
    const long pages = sysconf(_SC_PHYS_PAGES);
    const long page_size = sysconf(_SC_PAGE_SIZE);
    options.max_memory_bytes =
        pages > 0 && page_size > 0 ? static_cast<int64_t>(pages) * page_size / 2 : int64_t{4} << 30;
  }
  if (options.workers < 1 || options.workers > 1024) {
    return absl::InvalidArgumentError(absl::StrCat("--workers ", options.workers, ": give 1 to 1024 (0: one per CPU)"));
  }
  if (options.queue < 0 || options.queue > 100000) {
    return absl::InvalidArgumentError(absl::StrCat("--queue ", options.queue, ": give 0 to 100000"));
  }
  if (options.max_cells < 1) return absl::InvalidArgumentError("--max-cells must be positive");
  if (options.max_request_bytes < 1) return absl::InvalidArgumentError("--max-request-bytes must be positive");
  if (options.max_message_bytes < 64 * 1024 || options.max_message_bytes > (int64_t{1} << 30)) {
    return absl::InvalidArgumentError("--max-message-bytes must be 64 KiB to 1 GiB");
  }
  if (options.max_memory_bytes < 1) return absl::InvalidArgumentError("--max-memory must be positive");
  // NaN and infinity too: a NaN would pass every comparison below, an infinite wait never ends.
  if (!std::isfinite(options.grace_period_s) || options.grace_period_s < 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("--grace-period ", options.grace_period_s, ": give a finite number of seconds >= 0"));
  }
  if (!std::isfinite(options.idle_timeout_s) || options.idle_timeout_s < 0) {
    return absl::InvalidArgumentError(absl::StrCat("--idle-timeout ", options.idle_timeout_s,
                                                   ": give a finite number of seconds >= 0 (0: wait for ever)"));
  }
  // gRPC takes milliseconds as an int.
  constexpr int64_t kMaxAgeS = 2'000'000;  // 23 days
  if (!(options.max_connection_age_s >= 0 && options.max_connection_age_s <= static_cast<double>(kMaxAgeS))) {
    return absl::InvalidArgumentError(absl::StrCat("--max-connection-age ", options.max_connection_age_s,
                                                   ": give 0 (never) to ", kMaxAgeS, " seconds"));
  }
  if (!(options.max_connection_age_grace_s >= 0 &&
        options.max_connection_age_grace_s <= static_cast<double>(kMaxAgeS))) {
    return absl::InvalidArgumentError(absl::StrCat("--max-connection-age-grace ", options.max_connection_age_grace_s,
                                                   ": give 0 (no limit) to ", kMaxAgeS, " seconds"));
  }
  return options;
}

absl::StatusOr<std::unique_ptr<MeshAdaptServer>> MeshAdaptServer::Start(const ServerOptions& requested) {
  absl::StatusOr<ServerOptions> options = ResolveOptions(requested);
  if (!options.ok()) return options.status();
  absl::StatusOr<std::shared_ptr<grpc::ServerCredentials>> credentials = Credentials(options->tls);
  if (!credentials.ok()) return credentials.status();

  static std::once_flag global_init;
  std::call_once(global_init, [] {
    grpc::EnableDefaultHealthCheckService(true);
    grpc::reflection::InitProtoReflectionServerBuilderPlugin();
    // gRPC's default health service is not built from generated code, so reflection lists
    // grpc.health.v1.Health without being able to describe it (and tools that load every listed service,
    // such as `buf curl --list-methods`, fail). Touching the generated descriptor links it into the pool.
    (void)grpc::health::v1::HealthCheckRequest::descriptor();
  });

  std::unique_ptr<MeshAdaptServer> server(new MeshAdaptServer());
  server->options_ = *options;
  server->metrics_ = std::make_unique<Metrics>();
  if (!options->metrics_listen.empty()) {
    absl::StatusOr<int> port = server->metrics_->Expose(options->metrics_listen);
    if (!port.ok()) return port.status();
    server->metrics_port_ = *port;
  }
  server->service_ = std::make_unique<CoarsenService>(*options, server->metrics_.get());

  grpc::ServerBuilder builder;
  builder.AddListeningPort(options->listen, *credentials, &server->port_);
  builder.RegisterService(server->service_.get());
  std::vector<std::unique_ptr<grpc::experimental::ServerInterceptorFactoryInterface>> interceptors;
  interceptors.push_back(server->metrics_->MakeInterceptorFactory());
  builder.experimental().SetInterceptorCreators(std::move(interceptors));
  builder.SetMaxReceiveMessageSize(static_cast<int>(options->max_message_bytes));
  builder.SetMaxSendMessageSize(static_cast<int>(options->max_message_bytes));
  // Unset, gRPC never ages connections out and gives aged ones unlimited grace.
  if (options->max_connection_age_s > 0) {
    builder.AddChannelArgument(GRPC_ARG_MAX_CONNECTION_AGE_MS, Milliseconds(options->max_connection_age_s));
    if (options->max_connection_age_grace_s > 0) {
      builder.AddChannelArgument(GRPC_ARG_MAX_CONNECTION_AGE_GRACE_MS,
                                 Milliseconds(options->max_connection_age_grace_s));
    }
  }
  server->server_ = builder.BuildAndStart();
  if (server->server_ == nullptr || server->port_ == 0) {
    server->service_->StopWorkers();
    return absl::UnavailableError(absl::StrCat("cannot listen on ", options->listen));
  }
  grpc::HealthCheckServiceInterface* health = server->server_->GetHealthCheckService();
  health->SetServingStatus("", true);
  health->SetServingStatus(v1::MeshAdaptService::service_full_name(), true);
  // Logged before the port file is written: whoever waits for the file finds the line.
  LogEvent(spdlog::level::info, "listening",
           {{"address", options->listen},
            {"port", static_cast<int64_t>(server->port_)},
            {"tls", options->tls.enabled()},
            {"mtls", !options->tls.client_ca_file.empty()},
            {"metrics_port", static_cast<int64_t>(server->metrics_port_)},
            {"workers", static_cast<int64_t>(options->workers)},
            {"threads_per_request", static_cast<int64_t>(options->threads_per_request)},
            {"queue", static_cast<int64_t>(options->queue)},
            {"max_cells", options->max_cells},
            {"max_request_bytes", options->max_request_bytes},
            {"max_memory_bytes", options->max_memory_bytes},
            {"max_connection_age_s", options->max_connection_age_s},
            {"max_connection_age_grace_s", options->max_connection_age_grace_s}});
  if (!options->port_file.empty()) {
    const std::string tmp = options->port_file + ".tmp";
    {
      std::ofstream out(tmp, std::ios::trunc);
      out << server->port_ << "\n";
    }
    // Renamed into place so a reader never sees a half-written file.
    if (std::rename(tmp.c_str(), options->port_file.c_str()) != 0) {
      return absl::InvalidArgumentError(absl::StrCat("--port-file: cannot write ", options->port_file));
    }
  }
  return server;
}

MeshAdaptServer::~MeshAdaptServer() { Shutdown(std::chrono::milliseconds(0)); }

void MeshAdaptServer::Shutdown(std::chrono::milliseconds grace) {
  std::lock_guard<std::mutex> lock(shutdown_mu_);
  if (shut_down_ || server_ == nullptr) return;
  shut_down_ = true;
  const auto start = std::chrono::steady_clock::now();
  service_->StartDraining();
  server_->GetHealthCheckService()->SetServingStatus(false);
  LogEvent(spdlog::level::info, "draining",
           {{"open_calls", static_cast<int64_t>(service_->open_calls())},
            {"grace_ms", static_cast<int64_t>(grace.count())}});
  const bool idle = service_->WaitIdle(start + grace);
  // Closing the connections (GOAWAY) cancels calls that are on their way to us at that moment, and a
  // cancelled call is not retried elsewhere. Clients that watch health (the balanced ones) stop sending once
  // they see NOT_SERVING, so give them kDrainNotice (within the grace period) before closing; a call that
  // still comes meanwhile is refused with UNAVAILABLE.
  if (idle) std::this_thread::sleep_until(std::min(start + kDrainNotice, start + grace));
  if (!idle) {
    LogEvent(spdlog::level::warn, "grace_period_over", {{"open_calls", static_cast<int64_t>(service_->open_calls())}});
    service_->StopAll(CallControl::Reason::kShutdown);
  }
  // Calls still open (a client that never finishes its upload) are cancelled by gRPC here; their jobs, if
  // any, have been told to stop.
  server_->Shutdown(std::chrono::system_clock::now() + std::chrono::milliseconds(idle ? 1000 : 100));
  service_->StopWorkers();
  server_->Wait();
  LogEvent(spdlog::level::info, "stopped",
           {{"drain_ms", std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count()},
            {"clean", idle}});
}

}  // namespace meshadapt::server
