// SPDX-License-Identifier: Apache-2.0
// meshadapt-server: flags -> ServerOptions, logging, serve until SIGTERM / SIGINT, then drain and exit 0.
#include <pthread.h>
#include <signal.h>

#include <cctype>
#include <chrono>
#include <cmath>
#include <iostream>
#include <string>

#include "CLI/CLI.hpp"
#include "server/logging.h"
#include "server/server.h"
#include "server/server_options.h"

int main(int argc, char** argv) {
  using namespace meshadapt::server;  // NOLINT
  ServerOptions options;
  std::string log_format = "text";
  CLI::App app{
      "meshadapt-server: the meshadapt.v1 gRPC service (MeshAdaptService, grpc.health.v1.Health, server "
      "reflection).\nSIGTERM / SIGINT drain it: health NOT_SERVING, new work refused with UNAVAILABLE, open "
      "requests given --grace-period to finish, then cancelled; exit 0."};
  app.set_version_flag("--version", "meshadapt-server " MESHADAPT_VERSION);
  app.add_option("--listen", options.listen, "HOST:PORT to serve gRPC on; port 0 picks a free one")
      ->capture_default_str();
  app.add_option("--workers", options.workers,
                 "Requests running the core at once, each on its own worker thread (0: CPUs / --threads-per-request)")
      ->capture_default_str();
  app.add_option("--threads-per-request", options.threads_per_request,
                 "Threads one request's validation and coarsening may use (the result is the same for any "
                 "number); --workers x this must not exceed the CPUs unless --oversubscribe")
      ->capture_default_str();
  app.add_flag("--oversubscribe", options.oversubscribe,
               "Allow --workers x --threads-per-request above the CPU count");
  app.add_option("--queue", options.queue,
                 "Requests admitted beyond --workers (receiving or waiting for a worker); more get "
                 "RESOURCE_EXHAUSTED")
      ->capture_default_str();
  app.add_option("--max-cells", options.max_cells, "Most cells per request (RESOURCE_EXHAUSTED beyond)")
      ->capture_default_str();
  app.add_option("--max-request-bytes", options.max_request_bytes,
                 "Most bytes per request stream, all messages together, e.g. 4GiB (RESOURCE_EXHAUSTED beyond)")
      ->transform(CLI::AsSizeValue(false))
      ->capture_default_str();
  app.add_option("--max-message-bytes", options.max_message_bytes,
                 "Largest single message received or sent, e.g. 4MiB (clients send 1 MiB chunks by default)")
      ->transform(CLI::AsSizeValue(false))
      ->capture_default_str();
  app.add_option("--max-memory", options.max_memory_bytes,
                 "Estimated memory of all admitted requests together (6x each mesh's arrays), e.g. 8GiB; 0: half "
                 "the RAM (RESOURCE_EXHAUSTED beyond)")
      ->transform(CLI::AsSizeValue(false))
      ->capture_default_str();
  app.add_option("--metrics-listen", options.metrics_listen,
                 "HOST:PORT serving Prometheus metrics at /metrics (empty: no metrics endpoint)");
  app.add_option("--tls-cert", options.tls.cert_file, "PEM server certificate chain (turns TLS on)");
  app.add_option("--tls-key", options.tls.key_file, "PEM private key of --tls-cert");
  app.add_option("--tls-client-ca", options.tls.client_ca_file,
                 "PEM CA bundle: require and verify client certificates (mutual TLS)");
  app.add_option("--log-format", log_format, "Log lines as text (key=value) or json (one object per line)")
      ->check(CLI::IsMember({"text", "json"}))
      ->capture_default_str();
  app.add_option("--grace-period", options.grace_period_s,
                 "Seconds a drain lets open requests finish before cancelling them")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_option("--idle-timeout", options.idle_timeout_s,
                 "Seconds a Coarsen request stream may send nothing before its last message; it then ends with "
                 "UNAVAILABLE and frees its admission slot (0: wait for ever)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_option("--max-connection-age", options.max_connection_age_s,
                 "Seconds after which a client connection is closed with GOAWAY (+-10% jitter), so long-lived "
                 "clients reconnect and re-resolve DNS and find replicas added since (0: never)")
      ->capture_default_str();
  app.add_option("--max-connection-age-grace", options.max_connection_age_grace_s,
                 "Seconds calls open on a connection past --max-connection-age get to finish before it is cut "
                 "(0: no limit)")
      ->capture_default_str();
  app.add_option("--port-file", options.port_file, "Write the bound gRPC port to this file once listening");
  // Every flag can also come from the environment (MESHADAPT_LISTEN, MESHADAPT_GRACE_PERIOD, ...), which is
  // how the container image and the Kubernetes ConfigMap set them; a flag given on the command line wins.
  for (CLI::Option* option : app.get_options()) {
    if (option->get_lnames().empty() || option->get_lnames()[0] == "help" || option->get_lnames()[0] == "version") {
      continue;
    }
    std::string env = "MESHADAPT_" + option->get_lnames()[0];
    for (char& c : env) c = c == '-' ? '_' : static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
    option->envname(env);
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  options.log_format = log_format == "json" ? LogFormat::kJson : LogFormat::kText;
  InitLogging(options.log_format);

  // Blocked before any thread starts, so every thread inherits the mask and only sigwait below sees them.
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGTERM);
  sigaddset(&signals, SIGINT);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);

  absl::StatusOr<std::unique_ptr<MeshAdaptServer>> server = MeshAdaptServer::Start(options);
  if (!server.ok()) {
    LogEvent(spdlog::level::critical, "startup_failed", {{"message", std::string(server.status().message())}});
    std::cerr << "meshadapt-server: " << server.status().message() << "\n";
    return 1;
  }
  int signal_number = 0;
  sigwait(&signals, &signal_number);
  LogEvent(spdlog::level::info, "signal", {{"signal", std::string(signal_number == SIGTERM ? "SIGTERM" : "SIGINT")}});
  (*server)->Shutdown(std::chrono::milliseconds(std::llround(options.grace_period_s * 1000)));
  server->reset();
  return 0;
}
