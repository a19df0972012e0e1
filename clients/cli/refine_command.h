// SPDX-License-Identifier: Apache-2.0
// `meshadapt refine` and `meshadapt adapt`: local conforming refinement (core/refine.h) and adaptation to a
// size field (core/adapt.h), in their own file beside coarsen's.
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

// `meshadapt adapt`: the same reading and writing around core::Adapt (core/adapt.h) with the size option
// (region_option one of size-box, size-ball, size-threshold, size-field) and at most `rounds` rounds; prints
// the size fit before and after. Provenance: input_node is the smallest input node each output node is.
int RunAdapt(const CoarsenCommandOptions& options, int rounds, std::ostream& out, std::ostream& err);

// The `refine` (or, with `adapt`, the `adapt`) subcommand on `app`; after app.parse, Run() runs it when it
// was given.
class RefineCommand {
 public:
  explicit RefineCommand(CLI::App* app, bool adapt = false);
  bool parsed() const { return cmd_->parsed(); }
  int Run(std::ostream& out, std::ostream& err);

 private:
  CLI::App* cmd_;
  bool adapt_;
  int rounds_ = 3;
  CoarsenCommandOptions options_;
  struct Flags;
  std::shared_ptr<Flags> flags_;
};

}  // namespace meshadapt::cli

#endif  // MESHADAPT_CLIENTS_CLI_REFINE_COMMAND_H_
