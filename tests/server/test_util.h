// SPDX-License-Identifier: Apache-2.0
// Server test helpers: an in-process server on 127.0.0.1:0, raw Coarsen streams, health checks, a child
// process running the meshadapt-server binary. Every wait is bounded in count and time.
#ifndef MESHADAPT_TESTS_SERVER_TEST_UTIL_H_
#define MESHADAPT_TESTS_SERVER_TEST_UTIL_H_

#include <sys/types.h>

#include <chrono>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "core/coarsen.h"
#include "core/mesh.h"
#include "grpc/health/v1/health.grpc.pb.h"
#include "grpcpp/grpcpp.h"
#include "meshadapt/v1/meshadapt.grpc.pb.h"
#include "nlohmann/json.hpp"
#include "server/server.h"
#include "server/server_options.h"

namespace meshadapt::testing {

namespace v1 = ::meshadapt::v1;

// Options for a small in-process test server: loopback, port 0, 2 workers.
server::ServerOptions TestOptions();

// Starts an in-process server (asserting it starts) and shuts it down when destroyed.
class TestServer {
 public:
  explicit TestServer(const server::ServerOptions& options = TestOptions());
  ~TestServer();
  std::string address() const;
  server::MeshAdaptServer& server() { return *server_; }
  std::unique_ptr<v1::MeshAdaptService::Stub> Stub() const;

 private:
  std::unique_ptr<server::MeshAdaptServer> server_;
};

std::shared_ptr<grpc::Channel> Channel(const std::string& address);

// The header message for `mesh` with `region` (none if null) and options.
v1::CoarsenRequest Header(const core::Mesh& mesh, const core::Region* region, int levels, bool dry_run);
// Header, then chunks of at most `chunk_bytes`.
std::vector<v1::CoarsenRequest> RequestStream(const core::Mesh& mesh, const core::Region* region, int levels,
                                              bool dry_run, size_t chunk_bytes = size_t{1} << 20);

struct CallResult {
  grpc::Status status;
  std::vector<v1::CoarsenResponse> responses;
  core::Mesh mesh;                         // assembled from the output chunks, if any
  std::vector<core::Id> old2new, new2old;  // provenance (identity if unchanged)
  const v1::CoarsenSummary* summary() const;
  const v1::Diagnostics* diagnostics() const;
};

struct CallSettings {
  std::chrono::milliseconds deadline{20000};  // from the call's start
  bool half_close = true;                     // WritesDone after the messages
  // Cancel the call from the client when the first progress event of this stage arrives.
  v1::Stage cancel_at = v1::STAGE_UNSPECIFIED;
  double cancel_above_fraction = -1;  // ... with a fraction above this
  int64_t input_nodes = -1;           // for provenance; -1: take it from the stream's header
};

// Sends `requests` on one Coarsen call, reads every response and the status.
CallResult RunCall(v1::MeshAdaptService::Stub* stub, const std::vector<v1::CoarsenRequest>& requests,
                   const CallSettings& settings = {});

// A call kept open between sends, to hold admission slots or stay in flight during a drain.
class OpenCall {
 public:
  OpenCall(v1::MeshAdaptService::Stub* stub, std::chrono::milliseconds deadline = std::chrono::milliseconds(20000));
  bool Send(const v1::CoarsenRequest& request);
  // WritesDone, read everything, Finish.
  CallResult Close(int64_t input_nodes);
  void Cancel() { context_.TryCancel(); }

 private:
  grpc::ClientContext context_;
  std::unique_ptr<grpc::ClientReaderWriter<v1::CoarsenRequest, v1::CoarsenResponse>> stream_;
};

// grpc.health.v1 Check for `service` ("" for the server), or UNKNOWN if the call fails.
grpc::health::v1::HealthCheckResponse::ServingStatus Health(const std::string& address,
                                                            const std::string& service = "");

// Polls `done` every 10 ms until it is true or `timeout` passes; returns its last value.
bool WaitFor(const std::function<bool()>& done, std::chrono::milliseconds timeout);

// The in-process core result the service must reproduce.
core::CoarsenResult CoarsenInProcess(const core::Mesh& mesh, const core::Region& region, int levels);

core::Region Box(double x0, double y0, double x1, double y1);

// A child process; killed (SIGKILL) and reaped when destroyed if still running.
class ChildProcess {
 public:
  // Runs argv[0] with stdout and stderr appended to `log_path`.
  ChildProcess(const std::vector<std::string>& argv, const std::string& log_path);
  ~ChildProcess();
  pid_t pid() const { return pid_; }
  // Waits up to `timeout` for the exit; returns the wait status, or -1 if still running.
  int Wait(std::chrono::milliseconds timeout);

 private:
  pid_t pid_ = -1;
  bool reaped_ = false;
};

// The whole HTTP/1.0 reply (headers and body) to GET `path` on 127.0.0.1:`port`; empty if it fails.
std::string HttpGet(int port, const std::string& path);

// Exit status of a command run with /bin/sh (stdout and stderr to the files given, if any).
int RunCommand(const std::string& command);

std::string ReadFileOrEmpty(const std::string& path);
// A fresh directory under the test temp dir.
std::string TempDir(const std::string& name);

// A `meshadapt coarsen --report` file less what differs between runs (timing_ms, the input and output
// paths); a non-object (unreadable file) as parsed.
nlohmann::json ComparableReport(const std::string& path);

}  // namespace meshadapt::testing

#endif  // MESHADAPT_TESTS_SERVER_TEST_UTIL_H_
