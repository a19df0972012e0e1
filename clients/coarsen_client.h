// SPDX-License-Identifier: Apache-2.0
// C++ client of meshadapt.v1: core::Mesh in, core::Mesh and diagnostics out, errors as absl::Status.
#ifndef MESHADAPT_CLIENTS_COARSEN_CLIENT_H_
#define MESHADAPT_CLIENTS_COARSEN_CLIENT_H_

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/adapt.h"
#include "core/coarsen.h"
#include "core/field_transfer.h"
#include "core/mesh.h"
#include "core/region_piece.h"
#include "core/refine.h"
#include "grpcpp/channel.h"
#include "grpcpp/support/channel_arguments.h"
#include "grpcpp/support/status.h"

namespace meshadapt::client {

struct ClientOptions {
  // HOST:PORT, any gRPC target (dns:///name:port, ipv4:..., unix:...), or HOST:PORT,HOST:PORT,... (see
  // ChannelTarget); calls are balanced round-robin over every address the target resolves to.
  std::string target;
  // TLS when tls_ca_file is set (the CA that signed the server's certificate); cert + key add a client
  // certificate (mutual TLS).
  std::string tls_ca_file;
  std::string tls_cert_file;
  std::string tls_key_file;
  std::string tls_server_name;           // overrides the name checked against the server certificate
  size_t chunk_bytes = size_t{1} << 20;  // request chunk messages, and the output chunks asked for
  double timeout_s = 0;                  // deadline per call; 0: none
};

// What a successful Coarsen call returns.
struct CoarsenReply {
  core::Mesh mesh;
  core::CoarsenDiagnostics diagnostics;
  // core::CoarsenResult's provenance (the identity when the mesh came back unchanged).
  std::vector<core::Id> old_verts2new_verts;
  std::vector<core::Id> new_cells2old_cells;
  core::MeshSets sets;                // the request's sets (CoarsenOptions::sets) on `mesh`
  std::vector<std::string> warnings;  // the server's validation warnings
  // CallOptions::fields carried onto `mesh` by the server, and what the transfer did to each.
  std::vector<core::Field> fields;
  std::vector<core::FieldTransferReport> field_reports;
  std::string request_id;
  bool unchanged = false;
  std::vector<core::StageTime> server_timing;   // receive, queue, validate, coarsen, checksum, send
  std::string sha256_hex;                       // checked against the mesh received
  uint64_t bytes_sent = 0, bytes_received = 0;  // request / response message bytes
  // A piece's reply (options.piece set): core::CoarsenResult::kept_cells / kept_nodes, for the stitch.
  core::Id kept_cells = 0, kept_nodes = 0;
  // CoarsenRegionOnly: only the piece travelled (its cells), and the client's cut and stitch times.
  core::Id piece_cells = 0;
  double cut_ms = 0, stitch_ms = 0;
  // Refine / Adapt calls: the core's own diagnostics, as core::Refine / core::Adapt return them in-process
  // (`diagnostics` above then holds their common counts, quality, sets and notes).
  std::optional<core::RefineDiagnostics> refine;
  std::optional<core::AdaptDiagnostics> adapt;
};

struct CallOptions {
  bool dry_run = false;
  // Solution fields of the mesh to carry onto the output (core/field_transfer.h); must outlive the call.
  const std::vector<core::Field>* fields = nullptr;
  bool send_region = true;  // false: no region (allowed with dry_run only)
  std::string request_id;
  // Progress: "uploading" (share of the request's values written, from this client), then the server's
  // "queued", "validating", "coarsening" (work done, 1 once the core has finished) and "sending" (0 from
  // the server, then the share of the output's values received, from this client); each in [0, 1].
  std::function<void(const std::string& stage, double fraction)> on_progress;
};

struct ServerInfo {
  std::string version;
  std::string api;
  std::vector<core::CellType> cell_types;
  uint64_t max_cells = 0, max_request_bytes = 0, max_message_bytes = 0;
  uint32_t workers = 0, queue = 0;
  int max_levels = 0;
};

class CoarsenClient {
 public:
  // INVALID_ARGUMENT for an empty target or unreadable TLS files. Connects lazily.
  static absl::StatusOr<std::unique_ptr<CoarsenClient>> Create(const ClientOptions& options);
  ~CoarsenClient();

  // Streams `mesh` with `options` (region or size field, levels, sets; should_stop is not sent) and collects
  // the reply. A size field's node / cell values travel in the chunks; a threshold to facets must carry its
  // side set's id (ThresholdField::side_set_id), else INVALID_ARGUMENT before anything is sent.
  // Errors carry the server's code and message (FromGrpcStatus); DATA_LOSS if the reply is incomplete or
  // its checksum does not match.
  // With options.piece set (core/region_piece.h) `mesh` is a piece: its frozen nodes and cells travel in
  // header.piece and the reply is the piece's result, with kept_cells / kept_nodes.
  absl::StatusOr<CoarsenReply> Coarsen(const core::Mesh& mesh, const core::CoarsenOptions& options,
                                       const CallOptions& call = {});
  // A region-only request: cuts the region's piece out of `mesh` (core::CutRegionPiece), sends only the
  // piece, and stitches the server's result back (core::StitchRegionPiece): the reply's mesh, maps and sets
  // are byte-identical to Coarsen(mesh, options). validation: the caller's core::Validate report of `mesh`
  // (keep_quality; may be null). UNIMPLEMENTED with a size field or fields; FAILED_PRECONDITION if the
  // server changed the piece's rim (send the whole mesh).
  absl::StatusOr<CoarsenReply> CoarsenRegionOnly(const core::Mesh& mesh, const core::CoarsenOptions& options,
                                                 const CallOptions& call = {},
                                                 const core::ValidationReport* validation = nullptr);
  // The same with the piece already cut (core::CutRegionPiece(mesh, options)), e.g. to decide first whether
  // it pays (core::RegionPiecePays).
  absl::StatusOr<CoarsenReply> CoarsenPiece(const core::Mesh& mesh, const core::CoarsenOptions& options,
                                            const core::RegionPiece& piece, const CallOptions& call = {});
  // The same call with header.operation REFINE: core::Refine on the server (region or size field, levels,
  // size_ratio, smooth_templates, boundary model, sets; options.fields, when not empty, take the place of
  // call.fields). UNIMPLEMENTED passes through for what the core cannot refine yet (HEX8 templates).
  absl::StatusOr<CoarsenReply> Refine(const core::Mesh& mesh, const core::RefineOptions& options,
                                      const CallOptions& call = {});
  // header.operation ADAPT: core::Adapt on the server (size field required; rounds, coarsen_levels and
  // refine_levels per round, boundary model, sets); call.fields are transferred as coarsening does.
  absl::StatusOr<CoarsenReply> Adapt(const core::Mesh& mesh, const core::AdaptOptions& options,
                                     const CallOptions& call = {});
  absl::StatusOr<ServerInfo> GetServerInfo();

 private:
  struct Operation;
  absl::StatusOr<CoarsenReply> Call(const core::Mesh& mesh, const core::CoarsenOptions& options, const Operation& op,
                                    const CallOptions& call);
  struct Impl;
  explicit CoarsenClient(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// The gRPC target for `addresses`: a single address or a target with a scheme unchanged; a comma-separated
// list of HOST:PORT ([V6]:PORT) becomes one ipv4: (or, with no IPv4 address, ipv6:) target of all their
// addresses, host names resolved once, here. INVALID_ARGUMENT for an empty entry, a missing port or a name
// that does not resolve.
absl::StatusOr<std::string> ChannelTarget(const std::string& addresses);

// A channel to options.target (through ChannelTarget) with its TLS settings and a round_robin service
// config (for a comma list or a dns: target also client-side health checking, which skips draining
// servers), on top of `args`. INVALID_ARGUMENT for an empty target or unreadable TLS files.
absl::StatusOr<std::shared_ptr<grpc::Channel>> MakeChannel(const ClientOptions& options,
                                                           grpc::ChannelArguments args = {});

// grpc -> absl, code by code (UNKNOWN for a code either side adds); the message unchanged.
absl::StatusCode FromGrpcCode(grpc::StatusCode code);
absl::Status FromGrpcStatus(const grpc::Status& status);

}  // namespace meshadapt::client

#endif  // MESHADAPT_CLIENTS_COARSEN_CLIENT_H_
