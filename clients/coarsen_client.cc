// SPDX-License-Identifier: Apache-2.0
#include "clients/coarsen_client.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <fstream>
#include <sstream>
#include <utility>

#include "absl/strings/str_cat.h"
#include "grpcpp/grpcpp.h"
#include "meshadapt/v1/meshadapt.grpc.pb.h"
#include "proto/wire/mesh_wire.h"

namespace meshadapt::client {
namespace {

namespace v1 = ::meshadapt::v1;

absl::StatusOr<std::string> ReadFile(const std::string& what, const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return absl::InvalidArgumentError(absl::StrCat(what, ": cannot read ", path));
  std::ostringstream content;
  content << in.rdbuf();
  return content.str();
}

std::string StageName(v1::Stage stage) {
  switch (stage) {
    case v1::STAGE_QUEUED:
      return "queued";
    case v1::STAGE_VALIDATING:
      return "validating";
    case v1::STAGE_COARSENING:
      return "coarsening";
    case v1::STAGE_SENDING:
      return "sending";
    default:
      return "unspecified";
  }
}

}  // namespace

struct CoarsenClient::Impl {
  ClientOptions options;
  std::unique_ptr<v1::MeshAdaptService::Stub> stub;

  void SetDeadline(grpc::ClientContext* context) const {
    if (options.timeout_s > 0) {
      context->set_deadline(std::chrono::system_clock::now() +
                            std::chrono::microseconds(static_cast<int64_t>(options.timeout_s * 1e6)));
    }
  }
};

CoarsenClient::CoarsenClient(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
CoarsenClient::~CoarsenClient() = default;

absl::StatusOr<std::unique_ptr<CoarsenClient>> CoarsenClient::Create(const ClientOptions& options) {
  if (options.target.empty()) return absl::InvalidArgumentError("no server address given (HOST:PORT)");
  std::shared_ptr<grpc::ChannelCredentials> credentials;
  grpc::ChannelArguments args;
  if (!options.tls_ca_file.empty()) {
    grpc::SslCredentialsOptions ssl;
    absl::StatusOr<std::string> ca = ReadFile("TLS CA", options.tls_ca_file);
    if (!ca.ok()) return ca.status();
    ssl.pem_root_certs = *ca;
    if (!options.tls_cert_file.empty() || !options.tls_key_file.empty()) {
      absl::StatusOr<std::string> cert = ReadFile("TLS client certificate", options.tls_cert_file);
      if (!cert.ok()) return cert.status();
      absl::StatusOr<std::string> key = ReadFile("TLS client key", options.tls_key_file);
      if (!key.ok()) return key.status();
      ssl.pem_cert_chain = *cert;
      ssl.pem_private_key = *key;
    }
    credentials = grpc::SslCredentials(ssl);
    if (!options.tls_server_name.empty()) args.SetSslTargetNameOverride(options.tls_server_name);
  } else {
    if (!options.tls_cert_file.empty() || !options.tls_key_file.empty()) {
      return absl::InvalidArgumentError("a TLS client certificate needs the server's CA as well");
    }
    credentials = grpc::InsecureChannelCredentials();
  }
  // The server sends chunks of at most what we ask for, plus its own small messages.
  args.SetMaxReceiveMessageSize(static_cast<int>(std::max(options.chunk_bytes, wire::kMinChunkBytes) + (1 << 20)));
  args.SetMaxSendMessageSize(-1);
  auto impl = std::make_unique<Impl>();
  impl->options = options;
  impl->stub = v1::MeshAdaptService::NewStub(grpc::CreateCustomChannel(options.target, credentials, args));
  return std::unique_ptr<CoarsenClient>(new CoarsenClient(std::move(impl)));
}

absl::StatusOr<CoarsenReply> CoarsenClient::Coarsen(const core::Mesh& mesh, const core::CoarsenOptions& options,
                                                    const CallOptions& call) {
  grpc::ClientContext context;
  impl_->SetDeadline(&context);
  std::unique_ptr<grpc::ClientReaderWriter<v1::CoarsenRequest, v1::CoarsenResponse>> stream =
      impl_->stub->Coarsen(&context);
  CoarsenReply reply;

  v1::CoarsenRequest request;
  v1::CoarsenHeader* header = request.mutable_header();
  *header->mutable_mesh() = wire::MakeMeshHeader(mesh);
  if (call.send_region) wire::RegionToProto(options.region, header->mutable_region());
  header->mutable_options()->set_levels(options.levels);
  header->mutable_options()->set_dry_run(call.dry_run);
  header->mutable_options()->set_max_chunk_bytes(static_cast<uint32_t>(impl_->options.chunk_bytes));
  header->set_request_id(call.request_id);
  reply.bytes_sent += request.ByteSizeLong();
  // A failed write means the server has finished the call (an error): its status says why.
  bool writing = stream->Write(request);
  wire::MeshChunker chunker(&mesh, impl_->options.chunk_bytes);
  while (writing && !chunker.Done()) {
    chunker.Next(request.mutable_chunk());
    reply.bytes_sent += request.ByteSizeLong();
    writing = stream->Write(request);
  }
  if (writing) stream->WritesDone();

  wire::MeshAssembler assembler;
  bool have_header = false, have_summary = false, have_diagnostics = false;
  absl::Status protocol;  // what was wrong with the reply, if anything
  v1::CoarsenSummary summary;
  v1::CoarsenResponse response;
  while (stream->Read(&response)) {
    reply.bytes_received += response.ByteSizeLong();
    if (!protocol.ok()) continue;
    switch (response.event_case()) {
      case v1::CoarsenResponse::kProgress:
        if (call.on_progress) call.on_progress(StageName(response.progress().stage()), response.progress().fraction());
        break;
      case v1::CoarsenResponse::kDiagnostics:
        have_diagnostics = true;
        reply.warnings.assign(response.diagnostics().warnings().begin(), response.diagnostics().warnings().end());
        reply.diagnostics = wire::DiagnosticsFromProto(response.diagnostics().coarsen());
        break;
      case v1::CoarsenResponse::kOutputMesh:
        protocol = assembler.Start(response.output_mesh(), mesh.nverts());
        have_header = protocol.ok();
        break;
      case v1::CoarsenResponse::kOutputChunk:
        protocol = have_header ? assembler.Add(response.output_chunk())
                               : absl::DataLossError("output chunk before the output mesh header");
        break;
      case v1::CoarsenResponse::kSummary:
        summary = response.summary();
        have_summary = true;
        break;
      case v1::CoarsenResponse::EVENT_NOT_SET:
        break;
    }
    if (!protocol.ok()) context.TryCancel();
  }
  const grpc::Status status = stream->Finish();
  if (!protocol.ok()) return absl::DataLossError(absl::StrCat("bad reply from the server: ", protocol.message()));
  if (!status.ok()) return FromGrpcStatus(status);
  if (!have_header || !have_summary || !have_diagnostics) {
    return absl::DataLossError("the server's reply lacks the output mesh, the diagnostics or the summary");
  }
  wire::Provenance provenance;
  absl::StatusOr<core::Mesh> out = assembler.Take(&provenance);
  if (!out.ok()) return absl::DataLossError(absl::StrCat("bad reply from the server: ", out.status().message()));
  reply.mesh = *std::move(out);
  reply.old_verts2new_verts = std::move(provenance.old_verts2new_verts);
  reply.new_cells2old_cells = std::move(provenance.new_cells2old_cells);
  const std::array<uint8_t, 32> sha = wire::MeshSha256(reply.mesh);
  if (summary.output_sha256() != std::string(sha.begin(), sha.end())) {
    return absl::DataLossError("the output mesh does not match the server's SHA-256");
  }
  reply.sha256_hex = wire::ToHex(summary.output_sha256());
  reply.request_id = summary.request_id();
  reply.unchanged = summary.unchanged();
  for (const v1::StageTiming& t : summary.stage_timings()) reply.server_timing.push_back({t.stage(), t.ms()});
  return reply;
}

absl::StatusOr<ServerInfo> CoarsenClient::GetServerInfo() {
  grpc::ClientContext context;
  impl_->SetDeadline(&context);
  v1::GetServerInfoResponse response;
  const grpc::Status status = impl_->stub->GetServerInfo(&context, v1::GetServerInfoRequest(), &response);
  if (!status.ok()) return FromGrpcStatus(status);
  ServerInfo info;
  info.version = response.version();
  info.api = response.api();
  for (int type : response.supported_cell_types()) {
    absl::StatusOr<core::CellType> t = wire::CellTypeFromProto(type);
    if (t.ok()) info.cell_types.push_back(*t);
  }
  info.max_cells = response.max_cells();
  info.max_request_bytes = response.max_request_bytes();
  info.max_message_bytes = response.max_message_bytes();
  info.workers = response.workers();
  info.queue = response.queue();
  info.max_levels = response.max_levels();
  return info;
}

absl::StatusCode FromGrpcCode(grpc::StatusCode code) {
  switch (code) {
    case grpc::StatusCode::OK:
      return absl::StatusCode::kOk;
    case grpc::StatusCode::CANCELLED:
      return absl::StatusCode::kCancelled;
    case grpc::StatusCode::UNKNOWN:
      return absl::StatusCode::kUnknown;
    case grpc::StatusCode::INVALID_ARGUMENT:
      return absl::StatusCode::kInvalidArgument;
    case grpc::StatusCode::DEADLINE_EXCEEDED:
      return absl::StatusCode::kDeadlineExceeded;
    case grpc::StatusCode::NOT_FOUND:
      return absl::StatusCode::kNotFound;
    case grpc::StatusCode::ALREADY_EXISTS:
      return absl::StatusCode::kAlreadyExists;
    case grpc::StatusCode::PERMISSION_DENIED:
      return absl::StatusCode::kPermissionDenied;
    case grpc::StatusCode::RESOURCE_EXHAUSTED:
      return absl::StatusCode::kResourceExhausted;
    case grpc::StatusCode::FAILED_PRECONDITION:
      return absl::StatusCode::kFailedPrecondition;
    case grpc::StatusCode::ABORTED:
      return absl::StatusCode::kAborted;
    case grpc::StatusCode::OUT_OF_RANGE:
      return absl::StatusCode::kOutOfRange;
    case grpc::StatusCode::UNIMPLEMENTED:
      return absl::StatusCode::kUnimplemented;
    case grpc::StatusCode::INTERNAL:
      return absl::StatusCode::kInternal;
    case grpc::StatusCode::UNAVAILABLE:
      return absl::StatusCode::kUnavailable;
    case grpc::StatusCode::DATA_LOSS:
      return absl::StatusCode::kDataLoss;
    case grpc::StatusCode::UNAUTHENTICATED:
      return absl::StatusCode::kUnauthenticated;
    default:
      return absl::StatusCode::kUnknown;
  }
}

absl::Status FromGrpcStatus(const grpc::Status& status) {
  if (status.ok()) return absl::OkStatus();
  return absl::Status(FromGrpcCode(status.error_code()), status.error_message());
}

}  // namespace meshadapt::client
