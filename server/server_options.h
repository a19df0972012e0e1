// SPDX-License-Identifier: Apache-2.0
// Everything meshadapt-server can be told, with the defaults main.cc documents in --help.
#ifndef MESHADAPT_SERVER_SERVER_OPTIONS_H_
#define MESHADAPT_SERVER_SERVER_OPTIONS_H_

#include <cstdint>
#include <string>

namespace meshadapt::server {

enum class LogFormat { kText, kJson };

// PEM files. cert + key turn TLS on; client_ca also requires and verifies client certificates (mTLS).
struct TlsOptions {
  std::string cert_file;
  std::string key_file;
  std::string client_ca_file;
  bool enabled() const { return !cert_file.empty(); }
};

struct ServerOptions {
  std::string listen = "0.0.0.0:50051";          // HOST:PORT; port 0 picks a free one (see MeshAdaptServer::port)
  int workers = 0;                               // requests running the core at once; 0: CPUs / threads_per_request
  int threads_per_request = 1;                   // threads one request's core run may use (core/parallel.h)
  bool oversubscribe = false;                    // allow workers * threads_per_request above the CPU count
  int queue = 8;                                 // admitted requests beyond the running ones (receiving or waiting)
  int64_t max_cells = 20'000'000;                // per request
  int64_t max_request_bytes = int64_t{4} << 30;  // per request stream, all messages together
  int64_t max_message_bytes = int64_t{4} << 20;  // any single message, either direction
  int64_t max_memory_bytes = 0;                  // estimated memory of all admitted requests together; 0: half the RAM
  std::string metrics_listen;                    // HOST:PORT of the Prometheus /metrics endpoint; empty: none
  TlsOptions tls;
  LogFormat log_format = LogFormat::kText;
  double grace_period_s = 30;  // how long a drain lets in-flight requests finish before cancelling them
  double idle_timeout_s = 30;  // a request stream silent this long before its last message ends; 0: never
  // A connection older than this gets GOAWAY, so the client reconnects and re-resolves (and finds replicas
  // added since); 0: never. Calls open on it then get max_connection_age_grace_s to finish; 0: no limit.
  double max_connection_age_s = 0;
  double max_connection_age_grace_s = 0;
  std::string port_file;  // if set, the bound port is written there once listening (for scripts)
};

// A request's estimated peak memory is this many times its mesh arrays (input, validation and adjacency
// scratch, the core's working copy and the output).
inline constexpr int64_t kMemoryPerArrayByte = 6;

// Highest CoarsenOptions.levels (the CLI's --levels range).
inline constexpr int kMaxLevels = 64;

}  // namespace meshadapt::server

#endif  // MESHADAPT_SERVER_SERVER_OPTIONS_H_
