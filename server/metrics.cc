// SPDX-License-Identifier: Apache-2.0
#include "server/metrics.h"

#include <exception>
#include <vector>

#include "absl/strings/str_cat.h"
#include "prometheus/text_serializer.h"

namespace meshadapt::server {

Metrics::Metrics() : registry_(std::make_shared<prometheus::Registry>()) {
  requests_ = &prometheus::BuildCounter()
                   .Name("meshadapt_requests_total")
                   .Help("Finished RPCs by method and gRPC status code")
                   .Register(*registry_);
  latency_ = &prometheus::BuildHistogram()
                  .Name("meshadapt_request_duration_seconds")
                  .Help("RPC wall time from the first message to the status, by method")
                  .Register(*registry_);
  in_flight_ = &prometheus::BuildGauge()
                    .Name("meshadapt_in_flight_requests")
                    .Help("Coarsen calls open now (receiving, queued, running or sending)")
                    .Register(*registry_)
                    .Add({});
  queue_depth_ = &prometheus::BuildGauge()
                      .Name("meshadapt_queue_depth")
                      .Help("Coarsen jobs waiting for a worker")
                      .Register(*registry_)
                      .Add({});
  workers_busy_ = &prometheus::BuildGauge()
                       .Name("meshadapt_workers_busy")
                       .Help("Workers running a job")
                       .Register(*registry_)
                       .Add({});
  auto& cells = prometheus::BuildCounter()
                    .Name("meshadapt_cells_total")
                    .Help("Cells received (direction=in) and sent back (direction=out) by Coarsen")
                    .Register(*registry_);
  cells_in_ = &cells.Add({{"direction", "in"}});
  cells_out_ = &cells.Add({{"direction", "out"}});
  auto& bytes = prometheus::BuildCounter()
                    .Name("meshadapt_bytes_total")
                    .Help("Serialized message bytes received (direction=in) and sent (direction=out) by Coarsen")
                    .Register(*registry_);
  bytes_in_ = &bytes.Add({{"direction", "in"}});
  bytes_out_ = &bytes.Add({{"direction", "out"}});
}

void Metrics::RequestDone(const std::string& method, grpc::StatusCode code, double seconds) {
  requests_->Add({{"method", method}, {"code", GrpcCodeName(code)}}).Increment();
  static const std::vector<double> kBuckets = {0.001, 0.0025, 0.005, 0.01, 0.025, 0.05, 0.1, 0.25,
                                               0.5,   1,      2.5,   5,    10,    30,   60,  300};
  latency_->Add({{"method", method}}, kBuckets).Observe(seconds);
}

void Metrics::AddCells(uint64_t in, uint64_t out) {
  cells_in_->Increment(static_cast<double>(in));
  cells_out_->Increment(static_cast<double>(out));
}

void Metrics::AddBytes(uint64_t in, uint64_t out) {
  bytes_in_->Increment(static_cast<double>(in));
  bytes_out_->Increment(static_cast<double>(out));
}

absl::StatusOr<int> Metrics::Expose(const std::string& address) {
  try {
    exposer_ = std::make_unique<prometheus::Exposer>(address, 2);
  } catch (const std::exception& e) {
    return absl::UnavailableError(absl::StrCat("metrics: cannot listen on ", address, ": ", e.what()));
  }
  exposer_->RegisterCollectable(registry_);
  const std::vector<int> ports = exposer_->GetListeningPorts();
  return ports.empty() ? 0 : ports.front();
}

std::string Metrics::Text() const { return prometheus::TextSerializer().Serialize(registry_->Collect()); }

const char* GrpcCodeName(grpc::StatusCode code) {
  switch (code) {
    case grpc::StatusCode::OK:
      return "OK";
    case grpc::StatusCode::CANCELLED:
      return "CANCELLED";
    case grpc::StatusCode::UNKNOWN:
      return "UNKNOWN";
    case grpc::StatusCode::INVALID_ARGUMENT:
      return "INVALID_ARGUMENT";
    case grpc::StatusCode::DEADLINE_EXCEEDED:
      return "DEADLINE_EXCEEDED";
    case grpc::StatusCode::NOT_FOUND:
      return "NOT_FOUND";
    case grpc::StatusCode::ALREADY_EXISTS:
      return "ALREADY_EXISTS";
    case grpc::StatusCode::PERMISSION_DENIED:
      return "PERMISSION_DENIED";
    case grpc::StatusCode::RESOURCE_EXHAUSTED:
      return "RESOURCE_EXHAUSTED";
    case grpc::StatusCode::FAILED_PRECONDITION:
      return "FAILED_PRECONDITION";
    case grpc::StatusCode::ABORTED:
      return "ABORTED";
    case grpc::StatusCode::OUT_OF_RANGE:
      return "OUT_OF_RANGE";
    case grpc::StatusCode::UNIMPLEMENTED:
      return "UNIMPLEMENTED";
    case grpc::StatusCode::INTERNAL:
      return "INTERNAL";
    case grpc::StatusCode::UNAVAILABLE:
      return "UNAVAILABLE";
    case grpc::StatusCode::DATA_LOSS:
      return "DATA_LOSS";
    case grpc::StatusCode::UNAUTHENTICATED:
      return "UNAUTHENTICATED";
    default:
      return "UNKNOWN";
  }
}

}  // namespace meshadapt::server
