// SPDX-License-Identifier: Apache-2.0
// `meshadapt refine`: local conforming refinement (core/refine.h), in its own file beside coarsen's.
#ifndef MESHADAPT_CLIENTS_CLI_REFINE_COMMAND_H_
#define MESHADAPT_CLIENTS_CLI_REFINE_COMMAND_H_

#include <memory>
#include <ostream>

#include "CLI/CLI.hpp"
#include "clients/cli/commands.h"

namespace meshadapt::cli {

// Reads `in`, validates it, refines the region (`levels` levels), writes `out` with the sets, provenance
// (input_cell, input_node: -1 for a new node), transferred fields and quality field, the JSON report, and
// prints a summary line. The options are coarsen's (CoarsenCommandOptions; server, TLS and plot unused).
// kExitUsage for a bad region option or output extension; kExitInvalid for an unreadable or invalid input, a
// region the core rejects, a failed write, or a HEX8 mesh before its templates land (UNIMPLEMENTED, said so).
int RunRefine(const CoarsenCommandOptions& options, std::ostream& out, std::ostream& err);

// The `refine` subcommand on `app`; after app.parse, Run() runs it when it was given.
class RefineCommand {
 public:
  explicit RefineCommand(CLI::App* app);
  bool parsed() const { return cmd_->parsed(); }
  int Run(std::ostream& out, std::ostream& err);

 private:
  CLI::App* cmd_;
  CoarsenCommandOptions options_;
  struct Flags;
  std::shared_ptr<Flags> flags_;
};

}  // namespace meshadapt::cli

#endif  // MESHADAPT_CLIENTS_CLI_REFINE_COMMAND_H_
