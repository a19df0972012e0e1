// SPDX-License-Identifier: Apache-2.0
#include "tests/server/test_util.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <numeric>
#include <sstream>
#include <thread>

#include "gtest/gtest.h"
#include "proto/wire/mesh_wire.h"

namespace meshadapt::testing {

server::ServerOptions TestOptions() {
  server::ServerOptions options;
  options.listen = "127.0.0.1:0";
  options.workers = 2;
  options.queue = 8;
  options.max_memory_bytes = int64_t{4} << 30;
  options.grace_period_s = 5;
  return options;
}

TestServer::TestServer(const server::ServerOptions& options) {
  absl::StatusOr<std::unique_ptr<server::MeshAdaptServer>> server = server::MeshAdaptServer::Start(options);
  EXPECT_TRUE(server.ok()) << server.status();
  if (server.ok()) server_ = *std::move(server);
}

TestServer::~TestServer() {
  if (server_) server_->Shutdown(std::chrono::milliseconds(2000));
}

std::string TestServer::address() const { return "127.0.0.1:" + std::to_string(server_ ? server_->port() : 0); }

std::shared_ptr<grpc::Channel> Channel(const std::string& address) {
  grpc::ChannelArguments args;
  args.SetMaxReceiveMessageSize(64 << 20);
  args.SetMaxSendMessageSize(-1);
  return grpc::CreateCustomChannel(address, grpc::InsecureChannelCredentials(), args);
}

std::unique_ptr<v1::MeshAdaptService::Stub> TestServer::Stub() const {
  return v1::MeshAdaptService::NewStub(Channel(address()));
}

v1::CoarsenRequest Header(const core::Mesh& mesh, const core::Region* region, int levels, bool dry_run) {
  v1::CoarsenRequest request;
  v1::CoarsenHeader* header = request.mutable_header();
  *header->mutable_mesh() = wire::MakeMeshHeader(mesh);
  if (region != nullptr) wire::RegionToProto(*region, header->mutable_region());
  header->mutable_options()->set_levels(levels);
  header->mutable_options()->set_dry_run(dry_run);
  return request;
}

std::vector<v1::CoarsenRequest> RequestStream(const core::Mesh& mesh, const core::Region* region, int levels,
                                              bool dry_run, size_t chunk_bytes) {
  std::vector<v1::CoarsenRequest> requests = {Header(mesh, region, levels, dry_run)};
  wire::MeshChunker chunker(&mesh, chunk_bytes);
  for (int guard = 0; !chunker.Done() && guard < 1000000; ++guard) {
    requests.emplace_back();
    chunker.Next(requests.back().mutable_chunk());
  }
  return requests;
}

const v1::CoarsenSummary* CallResult::summary() const {
  for (const v1::CoarsenResponse& r : responses) {
    if (r.has_summary()) return &r.summary();
  }
  return nullptr;
}

const v1::Diagnostics* CallResult::diagnostics() const {
  for (const v1::CoarsenResponse& r : responses) {
    if (r.has_diagnostics()) return &r.diagnostics();
  }
  return nullptr;
}

namespace {

void Assemble(int64_t input_nodes, CallResult* result) {
  wire::MeshAssembler assembler;
  bool started = false;
  for (const v1::CoarsenResponse& r : result->responses) {
    if (r.has_output_mesh()) {
      started = assembler.Start(r.output_mesh(), input_nodes).ok();
    } else if (r.has_output_chunk() && started) {
      const absl::Status added = assembler.Add(r.output_chunk());
      EXPECT_TRUE(added.ok()) << added;
    }
  }
  if (!started) return;
  wire::Provenance provenance;
  absl::StatusOr<core::Mesh> mesh = assembler.Take(&provenance);
  if (!mesh.ok()) return;
  result->mesh = *std::move(mesh);
  result->old2new = std::move(provenance.old_verts2new_verts);
  result->new2old = std::move(provenance.new_cells2old_cells);
}

}  // namespace

CallResult RunCall(v1::MeshAdaptService::Stub* stub, const std::vector<v1::CoarsenRequest>& requests,
                   const CallSettings& settings) {
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + settings.deadline);
  auto stream = stub->Coarsen(&context);
  bool open = true;
  for (const v1::CoarsenRequest& request : requests) {
    if (!(open = stream->Write(request))) break;
  }
  if (open && settings.half_close) stream->WritesDone();
  CallResult result;
  v1::CoarsenResponse response;
  bool cancelled = false;
  while (stream->Read(&response)) {
    if (!cancelled && settings.cancel_at != v1::STAGE_UNSPECIFIED && response.has_progress() &&
        response.progress().stage() == settings.cancel_at &&
        response.progress().fraction() > settings.cancel_above_fraction) {
      context.TryCancel();
      cancelled = true;
    }
    result.responses.push_back(response);
  }
  result.status = stream->Finish();
  int64_t nodes = settings.input_nodes;
  if (nodes < 0 && !requests.empty() && requests[0].has_header()) {
    nodes = static_cast<int64_t>(requests[0].header().mesh().node_count());
  }
  Assemble(nodes, &result);
  return result;
}

OpenCall::OpenCall(v1::MeshAdaptService::Stub* stub, std::chrono::milliseconds deadline) {
  context_.set_deadline(std::chrono::system_clock::now() + deadline);
  stream_ = stub->Coarsen(&context_);
}

bool OpenCall::Send(const v1::CoarsenRequest& request) { return stream_->Write(request); }

CallResult OpenCall::Close(int64_t input_nodes) {
  stream_->WritesDone();
  CallResult result;
  v1::CoarsenResponse response;
  while (stream_->Read(&response)) result.responses.push_back(response);
  result.status = stream_->Finish();
  Assemble(input_nodes, &result);
  return result;
}

grpc::health::v1::HealthCheckResponse::ServingStatus Health(const std::string& address, const std::string& service) {
  auto stub = grpc::health::v1::Health::NewStub(Channel(address));
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(2));
  grpc::health::v1::HealthCheckRequest request;
  request.set_service(service);
  grpc::health::v1::HealthCheckResponse response;
  if (!stub->Check(&context, request, &response).ok()) return grpc::health::v1::HealthCheckResponse::UNKNOWN;
  return response.status();
}

bool WaitFor(const std::function<bool()>& done, std::chrono::milliseconds timeout) {
  const auto until = std::chrono::steady_clock::now() + timeout;
  for (int i = 0; i < 100000; ++i) {
    if (done()) return true;
    if (std::chrono::steady_clock::now() >= until) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return done();
}

core::CoarsenResult CoarsenInProcess(const core::Mesh& mesh, const core::Region& region, int levels) {
  core::CoarsenOptions options;
  options.region = region;
  options.levels = levels;
  absl::StatusOr<core::CoarsenResult> result = core::Coarsen(mesh, options);
  EXPECT_TRUE(result.ok()) << result.status();
  return result.ok() ? *std::move(result) : core::CoarsenResult{};
}

core::Region Box(double x0, double y0, double x1, double y1) {
  core::Region region;
  region.kind = core::Region::Kind::kBox;
  region.lo = {x0, y0, 0};
  region.hi = {x1, y1, 0};
  return region;
}

ChildProcess::ChildProcess(const std::vector<std::string>& argv, const std::string& log_path) {
  // Everything allocated before fork: the child of a threaded process may only make async-signal-safe calls.
  std::vector<char*> args;
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  const int log = open(log_path.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
  pid_ = fork();
  if (pid_ == 0) {
    if (log >= 0) {
      dup2(log, 1);
      dup2(log, 2);
    }
    execv(args[0], args.data());
    _exit(127);
  }
  if (log >= 0) close(log);
}

ChildProcess::~ChildProcess() {
  if (pid_ > 0 && !reaped_) {
    kill(pid_, SIGKILL);
    int status = 0;
    waitpid(pid_, &status, 0);
  }
}

int ChildProcess::Wait(std::chrono::milliseconds timeout) {
  if (pid_ <= 0 || reaped_) return -1;
  int status = -1;
  const bool exited = WaitFor(
      [&] {
        const pid_t r = waitpid(pid_, &status, WNOHANG);
        return r == pid_;
      },
      timeout);
  if (!exited) return -1;
  reaped_ = true;
  return status;
}

std::string HttpGet(int port, const std::string& path) {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<uint16_t>(port));
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  timeval timeout{5, 0};
  setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &timeout, sizeof(timeout));
  std::string reply;
  if (connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) == 0) {
    const std::string request = "GET " + path + " HTTP/1.0\r\nHost: 127.0.0.1\r\n\r\n";
    if (write(fd, request.data(), request.size()) == static_cast<ssize_t>(request.size())) {
      char buffer[65536];
      for (int i = 0; i < 10000; ++i) {
        const ssize_t n = read(fd, buffer, sizeof(buffer));
        if (n <= 0) break;
        reply.append(buffer, static_cast<size_t>(n));
      }
    }
  }
  close(fd);
  return reply;
}

int RunCommand(const std::string& command) { return std::system(command.c_str()); }

std::string ReadFileOrEmpty(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream content;
  content << in.rdbuf();
  return content.str();
}

nlohmann::json ComparableReport(const std::string& path) {
  nlohmann::json j = nlohmann::json::parse(ReadFileOrEmpty(path), nullptr, false);
  if (!j.is_object()) return j;
  j.erase("timing_ms");
  j["input"].erase("path");
  j["output"].erase("path");
  return j;
}

std::string TempDir(const std::string& name) {
  const char* base = std::getenv("TEST_TMPDIR");
  std::filesystem::path dir = std::filesystem::path(base ? base : std::filesystem::temp_directory_path().string()) /
                              ("meshadapt_server_test_" + std::to_string(getpid()) + "_" + name);
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir.string();
}

}  // namespace meshadapt::testing
