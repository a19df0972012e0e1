// SPDX-License-Identifier: Apache-2.0
// `meshadapt refine --server` / `meshadapt adapt --server`: the same core calls on a meshadapt-server
// (header.operation REFINE / ADAPT), their replies in the in-process result types so the command's writing
// and report code runs unchanged.
#ifndef MESHADAPT_CLIENTS_CLI_REFINE_REMOTE_H_
#define MESHADAPT_CLIENTS_CLI_REFINE_REMOTE_H_

#include <memory>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "clients/cli/commands.h"
#include "clients/coarsen_client.h"
#include "core/adapt.h"
#include "core/mesh.h"
#include "core/refine.h"

namespace meshadapt::cli {

// A client for options.server with its TLS files and --timeout (`coarsen --server` uses it too).
absl::StatusOr<std::unique_ptr<client::CoarsenClient>> ConnectToServer(const CoarsenCommandOptions& options);
// A failed call's status: the job's own errors as in-process, transport errors (UNAVAILABLE,
// DEADLINE_EXCEEDED) prefixed with the server's address.
absl::Status ServerCallStatus(const CoarsenCommandOptions& options, const absl::Status& status);

// core::Refine(mesh, refine) on options.server (TLS and --timeout as for coarsen): the mesh, provenance, sets,
// fields and diagnostics the server sends. Transport errors name the server; the job's read as in-process.
absl::StatusOr<core::RefineResult> RefineOnServer(const CoarsenCommandOptions& options, const core::Mesh& mesh,
                                                  const core::RefineOptions& refine);
// core::Adapt(mesh, adapt) on options.server.
absl::StatusOr<core::AdaptResult> AdaptOnServer(const CoarsenCommandOptions& options, const core::Mesh& mesh,
                                                const core::AdaptOptions& adapt);

}  // namespace meshadapt::cli

#endif  // MESHADAPT_CLIENTS_CLI_REFINE_REMOTE_H_
