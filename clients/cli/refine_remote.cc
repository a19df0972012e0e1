// SPDX-License-Identifier: Apache-2.0
#include "clients/cli/refine_remote.h"

#include <memory>
#include <utility>

#include "absl/strings/str_cat.h"

namespace meshadapt::cli {

absl::StatusOr<std::unique_ptr<client::CoarsenClient>> ConnectToServer(const CoarsenCommandOptions& options) {
  client::ClientOptions client_options;
  client_options.target = options.server;
  client_options.tls_ca_file = options.tls_ca;
  client_options.tls_cert_file = options.tls_cert;
  client_options.tls_key_file = options.tls_key;
  client_options.timeout_s = options.timeout_s;
  return client::CoarsenClient::Create(client_options);
}

absl::Status ServerCallStatus(const CoarsenCommandOptions& options, const absl::Status& status) {
  if (!absl::IsUnavailable(status) && !absl::IsDeadlineExceeded(status)) return status;
  return absl::Status(status.code(), absl::StrCat("server ", options.server, ": ", status.message()));
}

absl::StatusOr<core::RefineResult> RefineOnServer(const CoarsenCommandOptions& options, const core::Mesh& mesh,
                                                  const core::RefineOptions& refine) {
  absl::StatusOr<std::unique_ptr<client::CoarsenClient>> client = ConnectToServer(options);
  if (!client.ok()) return client.status();
  absl::StatusOr<client::CoarsenReply> reply = (*client)->Refine(mesh, refine);
  if (!reply.ok()) return ServerCallStatus(options, reply.status());
  if (!reply->refine.has_value()) return absl::DataLossError("the server's reply lacks the refine diagnostics");
  core::RefineResult result;
  result.mesh = std::move(reply->mesh);
  result.new_cells2old_cells = std::move(reply->new_cells2old_cells);
  result.old_verts2new_verts = std::move(reply->old_verts2new_verts);
  // Input nodes keep their ids: every other output node is one the templates made.
  result.new_verts2old_verts.assign(static_cast<size_t>(result.mesh.nverts()), core::kNone);
  for (size_t v = 0; v < result.old_verts2new_verts.size(); ++v) {
    const core::Id n = result.old_verts2new_verts[v];
    if (n != core::kNone && n < result.mesh.nverts()) result.new_verts2old_verts[n] = static_cast<core::Id>(v);
  }
  result.sets = std::move(reply->sets);
  result.fields = std::move(reply->fields);
  result.diagnostics = *std::move(reply->refine);
  result.diagnostics.field_reports = std::move(reply->field_reports);
  return result;
}

absl::StatusOr<core::AdaptResult> AdaptOnServer(const CoarsenCommandOptions& options, const core::Mesh& mesh,
                                                const core::AdaptOptions& adapt) {
  absl::StatusOr<std::unique_ptr<client::CoarsenClient>> client = ConnectToServer(options);
  if (!client.ok()) return client.status();
  absl::StatusOr<client::CoarsenReply> reply = (*client)->Adapt(mesh, adapt);
  if (!reply.ok()) return ServerCallStatus(options, reply.status());
  if (!reply->adapt.has_value()) return absl::DataLossError("the server's reply lacks the adapt diagnostics");
  core::AdaptResult result;
  result.mesh = std::move(reply->mesh);
  result.new_cells2old_cells = std::move(reply->new_cells2old_cells);
  result.old_verts2new_verts = std::move(reply->old_verts2new_verts);
  result.sets = std::move(reply->sets);
  result.diagnostics = *std::move(reply->adapt);
  return result;
}

}  // namespace meshadapt::cli
