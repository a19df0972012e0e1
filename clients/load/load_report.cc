// SPDX-License-Identifier: Apache-2.0
#include "clients/load/load_report.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <ctime>
#include <map>
#include <string>
#include <vector>

#include "absl/strings/str_format.h"

namespace meshadapt::load {
namespace {

// ghz's nearest-rank percentile over sorted latencies.
int64_t Percentile(const std::vector<int64_t>& sorted, int percentage) {
  const size_t rank = static_cast<size_t>(std::ceil(percentage / 100.0 * static_cast<double>(sorted.size())));
  return sorted[std::clamp<size_t>(rank, 1, sorted.size()) - 1];
}

std::string Utc(std::chrono::system_clock::time_point t) {
  const std::time_t seconds = std::chrono::system_clock::to_time_t(t);
  std::tm tm{};
  gmtime_r(&seconds, &tm);
  char text[32];
  std::strftime(text, sizeof text, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return text;
}

// RFC 3339 with nanoseconds, as Go writes a time.Time in JSON.
std::string UtcNanos(int64_t unix_ns) {
  const std::time_t seconds = static_cast<std::time_t>(unix_ns / 1000000000);
  std::tm tm{};
  gmtime_r(&seconds, &tm);
  char text[32];
  std::strftime(text, sizeof text, "%Y-%m-%dT%H:%M:%S", &tm);
  return absl::StrFormat("%s.%09dZ", text, unix_ns % 1000000000);
}

std::string Ms(int64_t ns) { return absl::StrFormat("%.2f ms", static_cast<double>(ns) / 1e6); }

// 218.36 k, 14.74 MB, 12.00 B
std::string Rate(double per_second, const char* unit) {
  if (per_second >= 1e9) return absl::StrFormat("%.2f G%s", per_second / 1e9, unit);
  if (per_second >= 1e6) return absl::StrFormat("%.2f M%s", per_second / 1e6, unit);
  if (per_second >= 1e3) return absl::StrFormat("%.2f k%s", per_second / 1e3, unit);
  return absl::StrFormat("%.2f %s", per_second, unit);
}

}  // namespace

nlohmann::ordered_json MakeReport(const LoadResult& result, nlohmann::ordered_json options) {
  std::vector<int64_t> ok_latencies;
  std::map<std::string, int64_t> codes;
  double latency_sum_ns = 0;
  uint64_t bytes_sent = 0, bytes_received = 0, cells_in = 0, cells_out = 0;
  for (const CallRecord& call : result.calls) {
    latency_sum_ns += static_cast<double>(call.latency_ns);
    ++codes[CodeName(call.code)];
    bytes_sent += call.bytes_sent;
    bytes_received += call.bytes_received;
    if (call.code == grpc::StatusCode::OK) {
      ok_latencies.push_back(call.latency_ns);
      cells_in += result.cells_in;
      cells_out += call.cells_out;
    }
  }
  std::sort(ok_latencies.begin(), ok_latencies.end());
  const int64_t count = static_cast<int64_t>(result.calls.size());
  const double seconds = static_cast<double>(result.total_ns) / 1e9;
  auto per_second = [seconds](double x) { return seconds > 0 ? x / seconds : 0.0; };

  nlohmann::ordered_json j;
  j["date"] = Utc(std::chrono::system_clock::now());
  j["endReason"] = result.end_reason;
  j["options"] = std::move(options);
  j["count"] = count;
  j["total"] = result.total_ns;
  j["average"] = count > 0 ? static_cast<int64_t>(latency_sum_ns / static_cast<double>(count)) : 0;
  j["fastest"] = ok_latencies.empty() ? 0 : ok_latencies.front();
  j["slowest"] = ok_latencies.empty() ? 0 : ok_latencies.back();
  j["rps"] = per_second(static_cast<double>(count));

  nlohmann::ordered_json latency = nlohmann::ordered_json::array();
  nlohmann::ordered_json histogram = nlohmann::ordered_json::array();
  if (!ok_latencies.empty()) {
    for (int p : {10, 25, 50, 75, 90, 95, 99}) {
      latency.push_back({{"percentage", p}, {"latency", Percentile(ok_latencies, p)}});
    }
    // ghz's 10 buckets: marks fastest + i * (slowest - fastest) / 10, i = 0..10; each OK call counted at the
    // first mark at or above its latency.
    constexpr int kBuckets = 10;
    const double fastest = static_cast<double>(ok_latencies.front()),
                 slowest = static_cast<double>(ok_latencies.back());
    const double width = (slowest - fastest) / kBuckets;
    std::vector<int64_t> counts(kBuckets + 1, 0);
    size_t b = 0;
    for (int64_t l : ok_latencies) {
      while (b<kBuckets&& static_cast<double>(l)> fastest + width * static_cast<double>(b)) ++b;
      ++counts[b];
    }
    for (int i = 0; i <= kBuckets; ++i) {
      const double mark_ns = i == kBuckets ? slowest : fastest + width * i;
      histogram.push_back({{"mark", mark_ns / 1e9},
                           {"count", counts[i]},
                           {"frequency", static_cast<double>(counts[i]) / static_cast<double>(ok_latencies.size())}});
    }
  }
  j["latencyDistribution"] = latency;
  j["histogram"] = histogram;
  j["statusCodeDistribution"] = codes;
  j["errorDistribution"] = result.errors;
  nlohmann::ordered_json details = nlohmann::ordered_json::array();
  constexpr size_t kMaxDetails = 1000000;
  for (size_t i = 0; i < result.calls.size() && i < kMaxDetails; ++i) {
    const CallRecord& call = result.calls[i];
    details.push_back({{"timestamp", UtcNanos(call.timestamp_ns)},
                       {"latency", call.latency_ns},
                       {"error", call.error},
                       {"status", CodeName(call.code)}});
  }
  j["details"] = std::move(details);
  // Beyond ghz: the mesh throughput, bytes on the wire, which server took each call.
  j["cellsPerSecond"] = per_second(static_cast<double>(cells_in));
  j["bytesPerSecond"] = per_second(static_cast<double>(bytes_sent + bytes_received));
  j["cellsPerRequest"] = result.cells_in;
  j["cellsIn"] = cells_in;
  j["cellsOut"] = cells_out;
  j["bytesSent"] = bytes_sent;
  j["bytesReceived"] = bytes_received;
  j["peerDistribution"] = result.peers;
  j["unfinished"] = result.unfinished;
  j["late"] = result.late;
  return j;
}

void PrintSummary(const nlohmann::ordered_json& r, std::ostream& out) {
  out << "\nSummary:\n";
  out << absl::StrFormat("  Count:        %d\n", r["count"].get<int64_t>());
  out << absl::StrFormat("  Total:        %s\n", Ms(r["total"].get<int64_t>()));
  out << absl::StrFormat("  Slowest:      %s\n", Ms(r["slowest"].get<int64_t>()));
  out << absl::StrFormat("  Fastest:      %s\n", Ms(r["fastest"].get<int64_t>()));
  out << absl::StrFormat("  Average:      %s\n", Ms(r["average"].get<int64_t>()));
  out << absl::StrFormat("  Requests/sec: %.2f\n", r["rps"].get<double>());
  out << absl::StrFormat("  Cells/sec:    %s (OK calls x %d cells)\n", Rate(r["cellsPerSecond"].get<double>(), ""),
                         r["cellsPerRequest"].get<uint64_t>());
  out << absl::StrFormat("  Bytes/sec:    %s (both ways)\n", Rate(r["bytesPerSecond"].get<double>(), "B"));
  out << absl::StrFormat("  End:          %s", r["endReason"].get<std::string>());
  if (r["unfinished"].get<int64_t>() > 0)
    out << absl::StrFormat(" (%d open calls cancelled)", r["unfinished"].get<int64_t>());
  if (r["late"].get<int64_t>() > 0) out << absl::StrFormat(" (%d calls started late)", r["late"].get<int64_t>());
  out << "\n";
  if (!r["histogram"].empty()) {
    out << "\nResponse time histogram (OK calls):\n";
    int64_t most = 1;
    for (const auto& h : r["histogram"]) most = std::max(most, h["count"].get<int64_t>());
    for (const auto& h : r["histogram"]) {
      const int64_t n = h["count"].get<int64_t>();
      out << absl::StrFormat("  %10.3f ms [%d]\t|%s\n", h["mark"].get<double>() * 1e3, n,
                             std::string(static_cast<size_t>(40 * n / most), '#'));
    }
    out << "\nLatency distribution:\n";
    for (const auto& l : r["latencyDistribution"]) {
      out << absl::StrFormat("  %d %% in %s\n", l["percentage"].get<int>(), Ms(l["latency"].get<int64_t>()));
    }
  }
  out << "\nStatus code distribution:\n";
  for (const auto& [code, n] : r["statusCodeDistribution"].items()) {
    out << absl::StrFormat("  [%s]   %d responses\n", code, n.get<int64_t>());
  }
  if (!r["errorDistribution"].empty()) {
    out << "\nError distribution:\n";
    for (const auto& [error, n] : r["errorDistribution"].items()) {
      out << absl::StrFormat("  [%d]   %s\n", n.get<int64_t>(), error);
    }
  }
  if (r["peerDistribution"].size() > 1) {
    out << "\nServer distribution:\n";
    for (const auto& [peer, n] : r["peerDistribution"].items()) {
      out << absl::StrFormat("  [%s]   %d calls\n", peer, n.get<int64_t>());
    }
  }
}

void PrintCsv(const nlohmann::ordered_json& r, std::ostream& out) {
  out << "duration (ms),status,error\n";
  for (const auto& d : r["details"]) {
    std::string error = d["error"].get<std::string>();
    // A message with a comma, quote or line break is quoted, CSV style, so each call stays one row.
    if (error.find_first_of(",\"\n\r") != std::string::npos) {
      std::string quoted = "\"";
      for (char c : error) {
        if (c == '"') quoted += '"';
        quoted += c == '\n' || c == '\r' ? ' ' : c;
      }
      error = quoted + "\"";
    }
    out << absl::StrFormat("%.2f,%s,%s\n", static_cast<double>(d["latency"].get<int64_t>()) / 1e6,
                           d["status"].get<std::string>(), error);
  }
}

}  // namespace meshadapt::load
