// SPDX-License-Identifier: Apache-2.0
#include "clients/coarsen_client.h"

#include <arpa/inet.h>
#include <netdb.h>
#include <netinet/in.h>
#include <sys/socket.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <numeric>
#include <utility>

#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"
#include "core/region_piece.h"
#include "core/status_macros.h"
#include "grpcpp/grpcpp.h"
#include "meshadapt/v1/meshadapt.grpc.pb.h"
#include "proto/tls/pem_files.h"
#include "proto/wire/mesh_wire.h"
#include "proto/wire/refine_wire.h"

namespace meshadapt::client {
namespace {

namespace v1 = ::meshadapt::v1;

std::string StageName(v1::Stage stage) {
  switch (stage) {
    case v1::STAGE_QUEUED:
      return "queued";
    case v1::STAGE_VALIDATING:
      return "validating";
    case v1::STAGE_COARSENING:
      return "coarsening";  // also while refining or adapting: the core's stage
    case v1::STAGE_SENDING:
      return "sending";
    default:
      return "unspecified";
  }
}

double MsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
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
  grpc::ChannelArguments args;
  // The server sends chunks of at most what we ask for, plus its own small messages.
  args.SetMaxReceiveMessageSize(static_cast<int>(std::max(options.chunk_bytes, wire::kMinChunkBytes) + (1 << 20)));
  args.SetMaxSendMessageSize(-1);
  absl::StatusOr<std::shared_ptr<grpc::Channel>> channel = MakeChannel(options, args);
  if (!channel.ok()) return channel.status();
  auto impl = std::make_unique<Impl>();
  impl->options = options;
  impl->stub = v1::MeshAdaptService::NewStub(*channel);
  return std::unique_ptr<CoarsenClient>(new CoarsenClient(std::move(impl)));
}

// header.operation and header.refine of a call (CoarsenHeader fields 20, 21).
struct CoarsenClient::Operation {
  v1::Operation operation = v1::OPERATION_UNSPECIFIED;
  v1::RefineSettings refine;
};

absl::StatusOr<CoarsenReply> CoarsenClient::Coarsen(const core::Mesh& mesh, const core::CoarsenOptions& options,
                                                    const CallOptions& call) {
  // As core::Coarsen says in-process: on the wire 0 would mean the server's default (1, or 8 for a field).
  if (options.levels < 1) {
    return absl::InvalidArgumentError(absl::StrCat("levels must be at least 1, got ", options.levels));
  }
  return Call(mesh, options, Operation{}, call);
}

absl::StatusOr<CoarsenReply> CoarsenClient::Refine(const core::Mesh& mesh, const core::RefineOptions& options,
                                                   const CallOptions& call) {
  // As core::Refine says in-process (0 on the wire would mean the server's default).
  if (options.levels < 1 || options.levels > 8) {
    return absl::InvalidArgumentError(absl::StrCat("levels must be 1 to 8, got ", options.levels));
  }
  core::CoarsenOptions shared;
  shared.region = options.region;
  shared.size_field = options.size_field;
  shared.feature_angle_deg = options.feature_angle_deg;
  shared.hausd = options.hausd;
  shared.sets = options.sets;
  Operation op;
  op.operation = v1::OPERATION_REFINE;
  op.refine.set_levels(options.levels);
  if (options.size_field != nullptr) op.refine.set_size_ratio(options.size_ratio);
  op.refine.set_smoothing(options.smooth_templates);
  CallOptions with_fields = call;
  if (!options.fields.empty()) with_fields.fields = &options.fields;
  return Call(mesh, shared, op, with_fields);
}

absl::StatusOr<CoarsenReply> CoarsenClient::Adapt(const core::Mesh& mesh, const core::AdaptOptions& options,
                                                  const CallOptions& call) {
  if (options.size_field == nullptr) return absl::InvalidArgumentError("adapt takes a size field");
  if (options.rounds < 1 || options.coarsen_levels < 1 || options.refine_levels < 1) {
    return absl::InvalidArgumentError(absl::StrCat("rounds (", options.rounds, "), coarsen_levels (",
                                                   options.coarsen_levels, ") and refine_levels (",
                                                   options.refine_levels, ") must be at least 1"));
  }
  core::CoarsenOptions shared;
  shared.size_field = options.size_field;
  shared.levels = options.coarsen_levels;
  shared.feature_angle_deg = options.feature_angle_deg;
  shared.hausd = options.hausd;
  shared.sets = options.sets;
  Operation op;
  op.operation = v1::OPERATION_ADAPT;
  op.refine.set_levels(options.refine_levels);
  op.refine.set_rounds(options.rounds);
  return Call(mesh, shared, op, call);
}

absl::StatusOr<CoarsenReply> CoarsenClient::Call(const core::Mesh& mesh, const core::CoarsenOptions& options,
                                                 const Operation& op, const CallOptions& call) {
  // The size field replaces the region; node / cell values follow the mesh arrays in the chunks.
  const core::SizeField* size_field = options.size_field.get();
  const std::vector<double>* target_sizes = nullptr;
  v1::SizeField size_proto;
  if (size_field != nullptr) {
    if (absl::Status s = wire::SizeFieldToProto(*size_field, &size_proto); !s.ok()) return s;
    if (size_field->kind == core::SizeField::Kind::kNodeValues ||
        size_field->kind == core::SizeField::Kind::kCellValues) {
      target_sizes = &size_field->values;
    }
  }
  grpc::ClientContext context;
  impl_->SetDeadline(&context);
  std::unique_ptr<grpc::ClientReaderWriter<v1::CoarsenRequest, v1::CoarsenResponse>> stream =
      impl_->stub->Coarsen(&context);
  CoarsenReply reply;

  v1::CoarsenRequest request;
  v1::CoarsenHeader* header = request.mutable_header();
  *header->mutable_mesh() = wire::MakeMeshHeader(mesh);
  wire::SetsToProto(options.sets, header->mutable_mesh()->mutable_sets());
  if (call.fields != nullptr) wire::FieldsToHeader(*call.fields, header->mutable_mesh());
  if (size_field != nullptr) {
    *header->mutable_size_field() = std::move(size_proto);
  } else if (call.send_region) {
    wire::RegionToProto(options.region, header->mutable_region());
  }
  if (op.operation != v1::OPERATION_REFINE) header->mutable_options()->set_levels(options.levels);
  if (op.operation != v1::OPERATION_UNSPECIFIED) {
    header->set_operation(op.operation);
    *header->mutable_refine() = op.refine;
  }
  header->mutable_options()->set_feature_angle_deg(options.feature_angle_deg);
  header->mutable_options()->set_hausd(options.hausd);
  header->mutable_options()->set_dry_run(call.dry_run);
  header->mutable_options()->set_max_chunk_bytes(static_cast<uint32_t>(impl_->options.chunk_bytes));
  header->set_request_id(call.request_id);
  if (options.piece) {
    const core::PieceContext& piece = *options.piece;
    v1::MeshPiece* p = header->mutable_piece();
    for (core::Id v = 0; v < static_cast<core::Id>(piece.frozen_nodes.size()); ++v) {
      if (piece.frozen_nodes[v]) p->add_frozen_nodes(static_cast<uint32_t>(v));
    }
    for (core::Id c = 0; c < static_cast<core::Id>(piece.frozen_cells.size()); ++c) {
      if (piece.frozen_cells[c]) p->add_frozen_cells(static_cast<uint32_t>(c));
    }
    p->set_input_min_scaled_jacobian(piece.input_min_quality);
  }
  reply.bytes_sent += request.ByteSizeLong();
  // A failed write means the server has finished the call (an error): its status says why.
  bool writing = stream->Write(request);
  wire::MeshChunker chunker(&mesh, impl_->options.chunk_bytes, nullptr, target_sizes, call.fields);
  double field_values = 0;
  for (size_t f = 0; call.fields != nullptr && f < call.fields->size(); ++f) {
    field_values += static_cast<double>((*call.fields)[f].values.size());
  }
  // "uploading": the share of the request's values written (Write returns once gRPC has taken the message).
  const double upload_values = static_cast<double>(mesh.coords.size() + mesh.cell2verts.size() +
                                                   mesh.cell_blocks.size() +
                                                   (target_sizes != nullptr ? target_sizes->size() : 0)) +
                              field_values;
  double uploaded = 0;
  while (writing && !chunker.Done()) {
    chunker.Next(request.mutable_chunk());
    reply.bytes_sent += request.ByteSizeLong();
    writing = stream->Write(request);
    const v1::MeshChunk& c = request.chunk();
    uploaded += c.coordinates_size() + c.connectivity_size() + c.block_ids_size() + c.target_sizes_size();
    for (const v1::FieldSlice& slice : c.field_values()) uploaded += slice.values_size();
    if (writing && call.on_progress && upload_values > 0) call.on_progress("uploading", uploaded / upload_values);
  }
  if (writing) stream->WritesDone();

  wire::MeshAssembler assembler;
  bool have_header = false, have_summary = false, have_diagnostics = false;
  absl::Status protocol;  // what was wrong with the reply, if anything
  v1::CoarsenSummary summary;
  v1::CoarsenResponse response;
  // "sending": the share of the output's values (as its header announces them) that has arrived.
  double output_values = 0, received = 0;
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
        if (response.diagnostics().coarsen().has_refine()) {
          reply.refine = wire::RefineDiagnosticsFromProto(response.diagnostics().coarsen());
        }
        if (response.diagnostics().coarsen().has_adapt()) {
          reply.adapt = wire::AdaptDiagnosticsFromProto(response.diagnostics().coarsen());
        }
        reply.field_reports.clear();
        for (const v1::FieldTransferReport& r : response.diagnostics().coarsen().field_transfers()) {
          reply.field_reports.push_back({r.integral_before(), r.integral_after(), r.volume_before(), r.volume_after(),
                                         r.max_change_unmoved(), r.extrapolated()});
        }
        break;
      case v1::CoarsenResponse::kOutputMesh: {
        const v1::MeshHeader& out = response.output_mesh();
        const double cells = static_cast<double>(out.cell_count());
        output_values = 3.0 * static_cast<double>(out.node_count()) +
                        (out.cell_type() == v1::CELL_TYPE_HEX8 ? 9.0 : 5.0) * cells +
                        (out.provenance() ? static_cast<double>(mesh.nverts()) + cells : 0.0) + field_values;
        protocol = assembler.Start(response.output_mesh(), mesh.nverts());
        have_header = protocol.ok();
        reply.kept_cells = static_cast<core::Id>(std::min<uint64_t>(out.kept_cells(), out.cell_count()));
        reply.kept_nodes = static_cast<core::Id>(std::min<uint64_t>(out.kept_nodes(), out.node_count()));
        if (protocol.ok()) {
          absl::StatusOr<core::MeshSets> sets = wire::SetsFromProto(response.output_mesh().sets());
          if (sets.ok()) {
            reply.sets = *std::move(sets);
          } else {
            protocol = absl::DataLossError(sets.status().message());
          }
        }
        break;
      }
      case v1::CoarsenResponse::kOutputChunk: {
        protocol = have_header ? assembler.Add(response.output_chunk())
                               : absl::DataLossError("output chunk before the output mesh header");
        const v1::MeshChunk& c = response.output_chunk();
        received += c.coordinates_size() + c.connectivity_size() + c.block_ids_size() +
                    c.old_nodes_to_new_nodes_size() + c.new_cells_to_old_cells_size();
        for (const v1::FieldSlice& slice : c.field_values()) received += slice.values_size();
        if (protocol.ok() && call.on_progress && output_values > 0) {
          call.on_progress("sending", std::min(1.0, received / output_values));
        }
        break;
      }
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
  // A server older than the operation field ignores it and coarsens: its reply lacks the operation's
  // diagnostics.
  const bool refine = op.operation == v1::OPERATION_REFINE, adapt = op.operation == v1::OPERATION_ADAPT;
  if ((refine && !reply.refine) || (adapt && !reply.adapt)) {
    return absl::UnimplementedError(absl::StrCat("the server does not know operation ",
                                                 v1::Operation_Name(op.operation), " (a meshadapt-server older than it)"));
  }
  wire::Provenance provenance;
  absl::StatusOr<core::Mesh> out = assembler.Take(&provenance);
  if (!out.ok()) return absl::DataLossError(absl::StrCat("bad reply from the server: ", out.status().message()));
  reply.mesh = *std::move(out);
  reply.old_verts2new_verts = std::move(provenance.old_verts2new_verts);
  reply.new_cells2old_cells = std::move(provenance.new_cells2old_cells);
  reply.fields = assembler.TakeFields();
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

absl::StatusOr<CoarsenReply> CoarsenClient::CoarsenRegionOnly(const core::Mesh& mesh,
                                                              const core::CoarsenOptions& options,
                                                              const CallOptions& call,
                                                              const core::ValidationReport* validation) {
  const auto start = std::chrono::steady_clock::now();
  absl::StatusOr<core::RegionPiece> piece = core::CutRegionPiece(mesh, options, validation);
  if (!piece.ok()) return piece.status();
  const double cut_ms = MsSince(start);
  absl::StatusOr<CoarsenReply> reply = CoarsenPiece(mesh, options, *piece, call);
  if (reply.ok()) reply->cut_ms = cut_ms;
  return reply;
}

absl::StatusOr<CoarsenReply> CoarsenClient::CoarsenPiece(const core::Mesh& mesh, const core::CoarsenOptions& options,
                                                         const core::RegionPiece& piece, const CallOptions& call) {
  if (call.fields != nullptr && !call.fields->empty()) {
    return absl::UnimplementedError("a region-only request does not carry fields: send the whole mesh");
  }
  if (call.dry_run) return absl::UnimplementedError("a dry run checks the whole mesh: send it");
  absl::StatusOr<CoarsenReply> reply = Coarsen(piece.cut.mesh, piece.options, call);
  if (!reply.ok()) return reply.status();
  const auto start = std::chrono::steady_clock::now();
  core::CoarsenResult result;
  result.mesh = std::move(reply->mesh);
  result.diagnostics = std::move(reply->diagnostics);
  result.sets = std::move(reply->sets);
  result.kept_cells = reply->kept_cells;
  result.kept_nodes = reply->kept_nodes;
  result.old_verts2new_verts = std::move(reply->old_verts2new_verts);
  result.new_cells2old_cells = std::move(reply->new_cells2old_cells);
  if (reply->unchanged) {
    // No maps travel for an unchanged mesh: the identity, everything kept.
    result.old_verts2new_verts.resize(result.mesh.nverts());
    std::iota(result.old_verts2new_verts.begin(), result.old_verts2new_verts.end(), 0);
    result.new_cells2old_cells.resize(result.mesh.ncells());
    std::iota(result.new_cells2old_cells.begin(), result.new_cells2old_cells.end(), 0);
    result.kept_cells = result.mesh.ncells();
    result.kept_nodes = result.mesh.nverts();
  }
  absl::StatusOr<core::CoarsenResult> stitched = core::StitchRegionPiece(mesh, options, piece, std::move(result));
  if (!stitched.ok()) return stitched.status();
  reply->mesh = std::move(stitched->mesh);
  reply->diagnostics = std::move(stitched->diagnostics);
  reply->sets = std::move(stitched->sets);
  reply->old_verts2new_verts = std::move(stitched->old_verts2new_verts);
  reply->new_cells2old_cells = std::move(stitched->new_cells2old_cells);
  reply->kept_cells = stitched->kept_cells;
  reply->kept_nodes = stitched->kept_nodes;
  reply->piece_cells = piece.cut.mesh.ncells();
  reply->stitch_ms = MsSince(start);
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

absl::StatusOr<std::string> ChannelTarget(const std::string& addresses) {
  if (addresses.find(',') == std::string::npos || addresses.find("://") != std::string::npos) return addresses;
  for (absl::string_view scheme : {"dns:", "ipv4:", "ipv6:", "unix:", "unix-abstract:", "vsock:"}) {
    if (absl::StartsWith(addresses, scheme)) return addresses;
  }
  std::vector<std::string> v4, v6;
  for (absl::string_view entry : absl::StrSplit(addresses, ',')) {
    entry = absl::StripAsciiWhitespace(entry);
    const size_t colon = entry.rfind(':');
    if (entry.empty() || colon == absl::string_view::npos || colon + 1 == entry.size() || colon == 0) {
      return absl::InvalidArgumentError(absl::StrCat("'", entry, "' in '", addresses, "' is not HOST:PORT"));
    }
    std::string host(entry.substr(0, colon));
    const std::string port(entry.substr(colon + 1));
    if (host.size() > 2 && host.front() == '[' && host.back() == ']') host = host.substr(1, host.size() - 2);
    in_addr a4;
    in6_addr a6;
    if (inet_pton(AF_INET, host.c_str(), &a4) == 1) {
      v4.push_back(absl::StrCat(host, ":", port));
      continue;
    }
    if (inet_pton(AF_INET6, host.c_str(), &a6) == 1) {
      v6.push_back(absl::StrCat("[", host, "]:", port));
      continue;
    }
    addrinfo hints{};
    hints.ai_family = AF_UNSPEC;
    hints.ai_socktype = SOCK_STREAM;
    addrinfo* found = nullptr;
    if (const int rc = getaddrinfo(host.c_str(), port.c_str(), &hints, &found); rc != 0) {
      return absl::InvalidArgumentError(absl::StrCat("cannot resolve '", host, "': ", gai_strerror(rc)));
    }
    for (addrinfo* ai = found; ai != nullptr; ai = ai->ai_next) {
      char text[INET6_ADDRSTRLEN] = {};
      if (ai->ai_family == AF_INET) {
        inet_ntop(AF_INET, &reinterpret_cast<sockaddr_in*>(ai->ai_addr)->sin_addr, text, sizeof text);
        v4.push_back(absl::StrCat(text, ":", port));
      } else if (ai->ai_family == AF_INET6) {
        inet_ntop(AF_INET6, &reinterpret_cast<sockaddr_in6*>(ai->ai_addr)->sin6_addr, text, sizeof text);
        v6.push_back(absl::StrCat("[", text, "]:", port));
      }
    }
    freeaddrinfo(found);
  }
  // One scheme per target: IPv4 when there is any (loopback names resolve to both families).
  std::vector<std::string>& chosen = v4.empty() ? v6 : v4;
  std::vector<std::string> unique;
  for (const std::string& a : chosen) {
    if (std::find(unique.begin(), unique.end(), a) == unique.end()) unique.push_back(a);
  }
  return absl::StrCat(v4.empty() ? "ipv6:" : "ipv4:", absl::StrJoin(unique, ","));
}

absl::StatusOr<std::shared_ptr<grpc::Channel>> MakeChannel(const ClientOptions& options, grpc::ChannelArguments args) {
  if (options.target.empty()) return absl::InvalidArgumentError("no server address given (HOST:PORT)");
  absl::StatusOr<std::string> target = ChannelTarget(options.target);
  if (!target.ok()) return target.status();
  std::shared_ptr<grpc::ChannelCredentials> credentials;
  if (!options.tls_ca_file.empty()) {
    grpc::SslCredentialsOptions ssl;
    // Checked here: gRPC reports a CA it cannot read as "empty address list", naming no file.
    absl::StatusOr<std::string> ca = tls::ReadPemFile("--tls-ca (TLS CA)", options.tls_ca_file);
    if (!ca.ok()) return ca.status();
    RETURN_IF_ERROR(tls::CheckCertificates("--tls-ca (TLS CA)", options.tls_ca_file, *ca));
    ssl.pem_root_certs = *ca;
    if (options.tls_cert_file.empty() != options.tls_key_file.empty()) {
      return absl::InvalidArgumentError(options.tls_key_file.empty()
                                            ? "--tls-cert (TLS client certificate) needs --tls-key, its private key"
                                            : "--tls-key (TLS client key) needs --tls-cert, its certificate");
    }
    if (!options.tls_cert_file.empty()) {
      absl::StatusOr<std::string> cert = tls::ReadPemFile("--tls-cert (TLS client certificate)", options.tls_cert_file);
      if (!cert.ok()) return cert.status();
      RETURN_IF_ERROR(tls::CheckCertificates("--tls-cert (TLS client certificate)", options.tls_cert_file, *cert));
      absl::StatusOr<std::string> key = tls::ReadPemFile("--tls-key (TLS client key)", options.tls_key_file);
      if (!key.ok()) return key.status();
      RETURN_IF_ERROR(tls::CheckPrivateKey("--tls-key (TLS client key)", options.tls_key_file, *key));
      RETURN_IF_ERROR(tls::CheckKeyMatchesCertificate(options.tls_cert_file, *cert, options.tls_key_file, *key));
      ssl.pem_cert_chain = *cert;
      ssl.pem_private_key = *key;
    }
    credentials = grpc::SslCredentials(ssl);
    if (!options.tls_server_name.empty()) args.SetSslTargetNameOverride(options.tls_server_name);
  } else {
    if (!options.tls_cert_file.empty() || !options.tls_key_file.empty()) {
      return absl::InvalidArgumentError(
          "a TLS client certificate (--tls-cert, --tls-key) needs the server's CA (--tls-ca) as well");
    }
    credentials = grpc::InsecureChannelCredentials();
  }
  // Every call picks the next ready address (pick_first, gRPC's default, would use one server only).
  // Balanced over several servers, the channel also watches each one's grpc.health.v1 status: a draining
  // replica (NOT_SERVING) gets no new calls before it closes its connections, which would cancel them.
  const bool balanced = target->find(',') != std::string::npos || absl::StartsWith(*target, "dns:");
  args.SetServiceConfigJSON(balanced ? R"({"loadBalancingConfig": [{"round_robin": {}}],
                                          "healthCheckConfig": {"serviceName": ""}})"
                                     : R"({"loadBalancingConfig": [{"round_robin": {}}]})");
  return grpc::CreateCustomChannel(*target, credentials, args);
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
