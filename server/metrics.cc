// SPDX-License-Identifier: Apache-2.0
#include "server/metrics.h"

#include <dirent.h>
#include <sys/resource.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <exception>
#include <fstream>
#include <sstream>
#include <string_view>
#include <vector>

#include "absl/strings/str_cat.h"
#include "grpcpp/grpcpp.h"
#include "grpcpp/support/interceptor.h"
#include "prometheus/metric_family.h"
#include "prometheus/text_serializer.h"

namespace meshadapt::server {
namespace {

// Seconds, from 1 ms to 5 min: coarsening calls run up to minutes.
const std::vector<double>& LatencyBuckets() {
  static const std::vector<double> kBuckets = {0.001, 0.0025, 0.005, 0.01, 0.025, 0.05, 0.1, 0.25,
                                               0.5,   1,      2.5,   5,    10,    30,   60,  300};
  return kBuckets;
}

// go-grpc-prometheus's names for the RPC types.
const char* GrpcTypeName(grpc::experimental::ServerRpcInfo::Type type) {
  using Type = grpc::experimental::ServerRpcInfo::Type;
  switch (type) {
    case Type::UNARY:
      return "unary";
    case Type::CLIENT_STREAMING:
      return "client_stream";
    case Type::SERVER_STREAMING:
      return "server_stream";
    case Type::BIDI_STREAMING:
      return "bidi_stream";
  }
  return "unknown";
}

// One RPC. The hooks of a call's read and write batches can run at the same time on different threads:
// the counters are thread-safe and the rest is set once (constructor) or atomically.
class GrpcMetricsInterceptor final : public grpc::experimental::Interceptor {
 public:
  GrpcMetricsInterceptor(const Metrics::Grpc& families, grpc::experimental::ServerRpcInfo* info)
      : families_(families), start_(std::chrono::steady_clock::now()) {
    // "/package.Service/Method"
    const std::string_view full = info->method() != nullptr ? info->method() : "";
    const size_t slash = full.rfind('/');
    const bool split = slash != std::string_view::npos && slash > 0;
    const std::string service(split ? full.substr(1, slash - 1) : "");
    const std::string method(split ? full.substr(slash + 1) : full);
    labels_ = {{"grpc_type", GrpcTypeName(info->type())}, {"grpc_service", service}, {"grpc_method", method}};
    families_.started->Add(labels_).Increment();
    received_ = &families_.msg_received->Add(labels_);
    sent_ = &families_.msg_sent->Add(labels_);
  }

  // A call gRPC ends without the server sending a status (the client cancelled or went away first).
  ~GrpcMetricsInterceptor() override { Handled(grpc::StatusCode::CANCELLED); }

  void Intercept(grpc::experimental::InterceptorBatchMethods* methods) override {
    using Hook = grpc::experimental::InterceptionHookPoints;
    // A failed read (the client half-closed, or the call is gone) has no message.
    if (methods->QueryInterceptionHookPoint(Hook::POST_RECV_MESSAGE) && methods->GetRecvMessage() != nullptr) {
      received_->Increment();
    }
    if (methods->QueryInterceptionHookPoint(Hook::POST_SEND_MESSAGE) && methods->GetSendMessageStatus()) {
      sent_->Increment();
    }
    if (methods->QueryInterceptionHookPoint(Hook::PRE_SEND_STATUS)) Handled(methods->GetSendStatus().error_code());
    methods->Proceed();
  }

 private:
  void Handled(grpc::StatusCode code) {
    if (handled_.exchange(true)) return;
    prometheus::Labels with_code = labels_;
    with_code["grpc_code"] = GrpcCodeName(code);
    families_.handled->Add(with_code).Increment();
    families_.handling_seconds->Add(labels_, LatencyBuckets())
        .Observe(std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count());
  }

  const Metrics::Grpc& families_;
  const std::chrono::steady_clock::time_point start_;
  prometheus::Labels labels_;
  prometheus::Counter* received_;
  prometheus::Counter* sent_;
  std::atomic<bool> handled_{false};
};

class GrpcMetricsInterceptorFactory final : public grpc::experimental::ServerInterceptorFactoryInterface {
 public:
  explicit GrpcMetricsInterceptorFactory(const Metrics::Grpc& families) : families_(families) {}
  grpc::experimental::Interceptor* CreateServerInterceptor(grpc::experimental::ServerRpcInfo* info) override {
    return new GrpcMetricsInterceptor(families_, info);  // owned by gRPC's ServerRpcInfo
  }

 private:
  const Metrics::Grpc& families_;
};

prometheus::MetricFamily OneValue(const std::string& name, const std::string& help, prometheus::MetricType type,
                                  double value) {
  prometheus::ClientMetric metric;
  if (type == prometheus::MetricType::Counter) {
    metric.counter.value = value;
  } else {
    metric.gauge.value = value;
  }
  return {name, help, type, {metric}};
}

// The Prometheus client libraries' process collector (client_golang's names), read from /proc/self at each
// scrape. Debian's prometheus-cpp 1.0 has none.
class ProcessCollector final : public prometheus::Collectable {
 public:
  std::vector<prometheus::MetricFamily> Collect() const override {
    using prometheus::MetricType;
    std::vector<prometheus::MetricFamily> families;
    const double page = static_cast<double>(sysconf(_SC_PAGESIZE));
    const double ticks = static_cast<double>(sysconf(_SC_CLK_TCK));
    // /proc/self/stat: fields after the parenthesised command (which may hold spaces): state is field 3,
    // utime 14, stime 15, starttime 22, vsize 23, rss 24.
    std::ifstream stat_file("/proc/self/stat");
    std::string stat((std::istreambuf_iterator<char>(stat_file)), std::istreambuf_iterator<char>());
    const size_t close = stat.rfind(')');
    if (close != std::string::npos) {
      std::istringstream fields(stat.substr(close + 2));
      std::vector<std::string> f;
      for (std::string x; fields >> x;) f.push_back(x);
      auto field = [&](int n) { return n - 3 < static_cast<int>(f.size()) ? std::stod(f[n - 3]) : 0.0; };
      if (f.size() >= 22) {
        families.push_back(OneValue("process_cpu_seconds_total", "Total user and system CPU time spent in seconds",
                                    MetricType::Counter, (field(14) + field(15)) / ticks));
        families.push_back(
            OneValue("process_virtual_memory_bytes", "Virtual memory size in bytes", MetricType::Gauge, field(23)));
        families.push_back(OneValue("process_resident_memory_bytes", "Resident memory size in bytes", MetricType::Gauge,
                                    field(24) * page));
        const double boot = BootTime();
        if (boot > 0) {
          families.push_back(OneValue("process_start_time_seconds",
                                      "Start time of the process since unix epoch in seconds", MetricType::Gauge,
                                      boot + field(22) / ticks));
        }
      }
    }
    int fds = 0;
    if (DIR* dir = opendir("/proc/self/fd")) {
      while (const dirent* entry = readdir(dir)) fds += entry->d_name[0] != '.';
      closedir(dir);
      --fds;  // the one opendir holds
    }
    families.push_back(OneValue("process_open_fds", "Number of open file descriptors", MetricType::Gauge, fds));
    rlimit limit{};
    if (getrlimit(RLIMIT_NOFILE, &limit) == 0) {
      families.push_back(OneValue("process_max_fds", "Maximum number of open file descriptors", MetricType::Gauge,
                                  static_cast<double>(limit.rlim_cur)));
    }
    return families;
  }

 private:
  // Seconds since the epoch at boot (/proc/stat btime); 0 if unknown.
  static double BootTime() {
    std::ifstream in("/proc/stat");
    for (std::string line; std::getline(in, line);) {
      if (line.rfind("btime ", 0) == 0) return std::stod(line.substr(6));
    }
    return 0;
  }
};

}  // namespace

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
  prometheus::BuildGauge()
      .Name("meshadapt_build_info")
      .Help("Always 1; the labels say which meshadapt and gRPC versions this server runs")
      .Register(*registry_)
      .Add({{"version", MESHADAPT_VERSION}, {"grpc_version", grpc::Version()}})
      .Set(1);
  grpc_.started = &prometheus::BuildCounter()
                       .Name("grpc_server_started_total")
                       .Help("Total number of RPCs started on the server")
                       .Register(*registry_);
  grpc_.handled = &prometheus::BuildCounter()
                       .Name("grpc_server_handled_total")
                       .Help("Total number of RPCs completed on the server, regardless of success or failure")
                       .Register(*registry_);
  grpc_.msg_received = &prometheus::BuildCounter()
                            .Name("grpc_server_msg_received_total")
                            .Help("Total number of RPC stream messages received on the server")
                            .Register(*registry_);
  grpc_.msg_sent = &prometheus::BuildCounter()
                        .Name("grpc_server_msg_sent_total")
                        .Help("Total number of gRPC stream messages sent by the server")
                        .Register(*registry_);
  grpc_.handling_seconds = &prometheus::BuildHistogram()
                                .Name("grpc_server_handling_seconds")
                                .Help(
                                    "Histogram of response latency (seconds) of gRPC that had been application-level "
                                    "handled by the server")
                                .Register(*registry_);
  process_ = std::make_shared<ProcessCollector>();
}

std::unique_ptr<grpc::experimental::ServerInterceptorFactoryInterface> Metrics::MakeInterceptorFactory() {
  return std::make_unique<GrpcMetricsInterceptorFactory>(grpc_);
}

void Metrics::RequestDone(const std::string& method, grpc::StatusCode code, double seconds) {
  requests_->Add({{"method", method}, {"code", GrpcCodeName(code)}}).Increment();
  latency_->Add({{"method", method}}, LatencyBuckets()).Observe(seconds);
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
  exposer_->RegisterCollectable(process_);
  const std::vector<int> ports = exposer_->GetListeningPorts();
  return ports.empty() ? 0 : ports.front();
}

std::string Metrics::Text() const {
  std::vector<prometheus::MetricFamily> families = registry_->Collect();
  for (prometheus::MetricFamily& f : process_->Collect()) families.push_back(std::move(f));
  return prometheus::TextSerializer().Serialize(families);
}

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
