// SPDX-License-Identifier: Apache-2.0
// `meshadapt refine --server` / `meshadapt adapt --server`: the same core calls on a meshadapt-server
// (header.operation REFINE / ADAPT), their replies in the in-process result types so the command's writing
// and report code runs unchanged.
#ifndef MESHADAPT_CLIENTS_CLI_REFINE_REMOTE_H_
#define MESHADAPT_CLIENTS_CLI_REFINE_REMOTE_H_

#include "absl/status/statusor.h"
#include "clients/cli/commands.h"
#include "core/adapt.h"
#include "core/mesh.h"
#include "core/refine.h"

namespace meshadapt::cli {

// core::Refine(mesh, refine) on options.server (TLS and --timeout as for coarsen): the mesh, provenance, sets,
// fields and diagnostics the server sends. Transport errors name the server; the job's read as in-process.
absl::StatusOr<core::RefineResult> RefineOnServer(const CoarsenCommandOptions& options, const core::Mesh& mesh,
                                                  const core::RefineOptions& refine);
// core::Adapt(mesh, adapt) on options.server.
absl::StatusOr<core::AdaptResult> AdaptOnServer(const CoarsenCommandOptions& options, const core::Mesh& mesh,
                                                const core::AdaptOptions& adapt);

}  // namespace meshadapt::cli

#endif  // MESHADAPT_CLIENTS_CLI_REFINE_REMOTE_H_
