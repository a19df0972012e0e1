// SPDX-License-Identifier: Apache-2.0
// Prometheus metrics of the server (names in docs/service.md, "Metrics and logs"), and the optional HTTP
// endpoint serving them: meshadapt_* (the service's own), the grpc-ecosystem (go-grpc-prometheus)
// grpc_server_* ones for every RPC the server handles, process_* read from /proc at scrape time, and
// meshadapt_build_info.
#ifndef MESHADAPT_SERVER_METRICS_H_
#define MESHADAPT_SERVER_METRICS_H_

#include <cstdint>
#include <memory>
#include <string>

#include "absl/status/statusor.h"
#include "grpcpp/support/server_interceptor.h"
#include "grpcpp/support/status.h"
#include "prometheus/counter.h"
#include "prometheus/exposer.h"
#include "prometheus/family.h"
#include "prometheus/gauge.h"
#include "prometheus/histogram.h"
#include "prometheus/registry.h"

namespace meshadapt::server {

class Metrics {
 public:
  Metrics();

  // A finished call: meshadapt_requests_total{method, code} and meshadapt_request_duration_seconds{method}.
  void RequestDone(const std::string& method, grpc::StatusCode code, double seconds);
  void AddCells(uint64_t in, uint64_t out);
  void AddBytes(uint64_t in, uint64_t out);
  prometheus::Gauge& in_flight() { return *in_flight_; }
  prometheus::Gauge& queue_depth() { return *queue_depth_; }
  prometheus::Gauge& workers_busy() { return *workers_busy_; }

  // For ServerBuilder::experimental().SetInterceptorCreators: counts every RPC in grpc_server_* (health and
  // reflection included). The factory and its interceptors use this Metrics, which must outlive the server.
  std::unique_ptr<grpc::experimental::ServerInterceptorFactoryInterface> MakeInterceptorFactory();

  // Serves /metrics on `address` (HOST:PORT, port 0 picks one); returns the bound port.
  absl::StatusOr<int> Expose(const std::string& address);
  // The text exposition format, as /metrics serves it.
  std::string Text() const;

 private:
  std::shared_ptr<prometheus::Registry> registry_;
  prometheus::Family<prometheus::Counter>* requests_;
  prometheus::Family<prometheus::Histogram>* latency_;
  prometheus::Gauge* in_flight_;
  prometheus::Gauge* queue_depth_;
  prometheus::Gauge* workers_busy_;
  prometheus::Counter* cells_in_;
  prometheus::Counter* cells_out_;
  prometheus::Counter* bytes_in_;
  prometheus::Counter* bytes_out_;
  std::shared_ptr<prometheus::Collectable> process_;  // process_* families, read at each scrape
  std::unique_ptr<prometheus::Exposer> exposer_;

 public:
  // grpc_server_* families (labels grpc_type, grpc_service, grpc_method, and grpc_code on handled_total).
  struct Grpc {
    prometheus::Family<prometheus::Counter>* started;
    prometheus::Family<prometheus::Counter>* handled;
    prometheus::Family<prometheus::Counter>* msg_received;
    prometheus::Family<prometheus::Counter>* msg_sent;
    prometheus::Family<prometheus::Histogram>* handling_seconds;
  };
  const Grpc& grpc() const { return grpc_; }

 private:
  Grpc grpc_;
};

// gRPC's name for a code, e.g. "RESOURCE_EXHAUSTED".
const char* GrpcCodeName(grpc::StatusCode code);

}  // namespace meshadapt::server

#endif  // MESHADAPT_SERVER_METRICS_H_
