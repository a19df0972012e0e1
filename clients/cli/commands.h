// SPDX-License-Identifier: Apache-2.0
// The subcommands of the `meshadapt` command-line tool, apart from argument parsing so tests can call them.
#ifndef MESHADAPT_CLIENTS_CLI_COMMANDS_H_
#define MESHADAPT_CLIENTS_CLI_COMMANDS_H_

#include <ostream>
#include <string>

#include "core/io/mesh_file.h"

namespace meshadapt::cli {

// Exit codes, documented in the README.
inline constexpr int kExitOk = 0;
inline constexpr int kExitInvalid = 1;  // unreadable file, invalid mesh, failed write
inline constexpr int kExitUsage = 2;    // bad arguments

struct InfoOptions {
  std::string path;
  bool json = false;
};
// Prints counts, cell type, bounding box, blocks, lower-dimensional cells, quality and the validation
// result. kExitOk for a valid mesh, kExitInvalid if it cannot be read or is invalid (still printed).
int RunInfo(const InfoOptions& options, std::ostream& out, std::ostream& err);

// Validates; prints "valid" plus warnings or the error. kExitOk / kExitInvalid.
int RunValidate(const std::string& path, std::ostream& out, std::ostream& err);

struct ConvertOptions {
  std::string in;
  std::string out;
  io::WriteOptions write;
  bool validate = true;  // refuse to write an invalid mesh
};
// Reads `in`, validates it (a fully reversed mesh is written reoriented), writes `out` in the format of its
// extension. kExitOk / kExitInvalid; kExitUsage for an unknown output extension.
int RunConvert(const ConvertOptions& options, std::ostream& out, std::ostream& err);

}  // namespace meshadapt::cli

#endif  // MESHADAPT_CLIENTS_CLI_COMMANDS_H_
