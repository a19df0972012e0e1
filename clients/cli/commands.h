// SPDX-License-Identifier: Apache-2.0
// The subcommands of the `meshadapt` command-line tool, apart from argument parsing so tests can call them.
#ifndef MESHADAPT_CLIENTS_CLI_COMMANDS_H_
#define MESHADAPT_CLIENTS_CLI_COMMANDS_H_

#include <memory>
#include <ostream>
#include <string>
#include <vector>

#include "core/coarsen.h"
#include "core/field_transfer.h"
#include "core/io/mesh_file.h"
#include "core/size_field.h"
#include "nlohmann/json.hpp"

namespace meshadapt::cli {

// Exit codes, documented in docs/cli.md ("Exit codes").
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
// threads: for the checks (core::ValidationReport::threads; 0: one per hardware thread).
int RunValidate(const std::string& path, std::ostream& out, std::ostream& err, int threads = 1);

struct ConvertOptions {
  std::string in;
  std::string out;
  io::WriteOptions write;
  bool validate = true;  // refuse to write an invalid mesh
  bool quality_field = false;  // write cell data scaled_jacobian
  int threads = 1;       // for the validation (0: one per hardware thread)
};
// Reads `in`, validates it (a fully reversed mesh is written reoriented), writes `out` in the format of its
// extension. kExitOk / kExitInvalid; kExitUsage for an unknown output extension.
int RunConvert(const ConvertOptions& options, std::ostream& out, std::ostream& err);

struct CoarsenCommandOptions {
  std::string in;
  std::string out;
  // The one region option given ("box", "sphere", "cells" or "block") and its text as typed.
  std::string region_option;
  std::string region_value;
  int levels = 1;
  int time_step = -1;  // --time-step: of the --size-field file (Exodus from 1, Gmsh tag from 0); -1: last
  double feature_angle_deg = 45;  // core::CoarsenOptions::feature_angle_deg
  double hausd = 0;               // core::CoarsenOptions::hausd (0: 0.1 x the local boundary edge length)
  std::string hgrad;  // --hgrad H | off: core::SizeField::hgrad (size fields only); empty: the default, 2
  std::string report;  // JSON report path; empty for none
  bool provenance = false;  // write cell data input_cell and point data input_node into `out`
  // Write cell data scaled_jacobian and coarsened (1: the cell is not its input cell bit for bit).
  bool quality_field = false;
  std::string report_plot;  // .png / .svg / .pdf: scaled-Jacobian histogram before and after; empty for none
  // --transfer [NAME,...]: carry the input's point and cell arrays onto the output (core/field_transfer.h);
  // `transfer_names` empty: every array but scaled_jacobian and coarsened. --categorical: the cell arrays
  // moved by majority (material ids) instead of conservatively.
  bool transfer = false;
  std::vector<std::string> transfer_names;
  // --time-step with --transfer and no size field: that step of the input's arrays alone; -1: every step
  // (Exodus), each carried onto the output and written at its time.
  int transfer_time_step = -1;
  std::vector<std::string> categorical;
  int threads = 1;          // core::CoarsenOptions::threads, and the validation's (0: one per hardware thread)
  io::WriteOptions write;
  // HOST:PORT of a meshadapt-server: the coarsening runs there instead of in-process; everything else
  // (reading, validation, the region checks, writing, the report) is the same code.
  std::string server;
  std::string tls_ca, tls_cert, tls_key;  // TLS to the server (see client::ClientOptions)
  double timeout_s = 0;                   // deadline of the remote call; 0: none
  // --region-only: "auto" sends only the region's piece (core/region_piece.h) when it holds at most a
  // quarter of the mesh's cells and no field travels; "always" / "never" force one path. Same output.
  std::string region_only = "auto";
  bool service_stats = false;  // --service-stats: one stderr line with the path, bytes and server times
  // Draw a progress bar on `err` from the server's progress events (main: stderr is a terminal and no
  // --quiet). The bar is erased before the summary line.
  bool progress = false;
};
// Reads `in`, validates it (a fully reversed mesh is reoriented), coarsens inside the region (in-process, or
// on `server`), writes `out` and prints a one-line summary (plus the pipeline's notes). kExitUsage for a malformed
// region option, an unknown output extension or a 2D region on a HEX8 mesh; kExitInvalid for an unreadable or invalid
// input, a region the core rejects (radius <= 0, cell id out of range, ...), a pipeline error or a failed write.
int RunCoarsen(const CoarsenCommandOptions& options, std::ostream& out, std::ostream& err);

struct RenderOptions {
  std::vector<std::string> inputs;  // one mesh, or two drawn side by side ("before" / "after")
  std::string out;                  // .png, .svg or .pdf
  std::string color = "quality";    // quality, block or coarsened (cell data of meshadapt coarsen --quality-field)
  std::string view;                 // iso, x, y or z; empty: z for QUAD4, iso for HEX8
  std::string size;                 // WIDTHxHEIGHT; empty: 1200 wide (two inputs: 1600), as tall as the meshes need
};
// Draws the meshes with cairo (clients/cli/render). kExitUsage for a bad option or a missing input file,
// kExitInvalid for an unreadable mesh or a failed write.
int RunRender(const RenderOptions& options, std::ostream& out, std::ostream& err);
// "WxH" -> width, height (160..16384: room for a title, two panels and the legend); INVALID_ARGUMENT naming
// the text.
absl::Status ParsePictureSize(const std::string& text, int* width, int* height);

struct HealthOptions {
  std::string server;   // HOST:PORT (any target ClientOptions takes)
  std::string service;  // "" : the server as a whole
  double timeout_s = 5;
  std::string tls_ca, tls_cert, tls_key;
};
// grpc.health.v1 Check. Prints "ADDR: SERVING" and returns kExitOk when the server says SERVING; otherwise
// prints the status (NOT_SERVING, ...) or why the call failed (nothing listening, deadline) to `err` and
// returns kExitInvalid.
int RunHealth(const HealthOptions& options, std::ostream& out, std::ostream& err);

// The pipeline's diagnostics as the report's nested objects: input, output, region, levels_run, passes_run,
// passes_skipped, level_methods, chords, operations_backed_out, doublets_removed, transition_valence, notes,
// timing_ms.
// The field names are the report format (docs/cli.md, "Report"); a server reuses them.
nlohmann::ordered_json DiagnosticsToJson(const core::CoarsenDiagnostics& diagnostics);

// --- coarsen's option handling, shared with the refine and adapt commands (refine_command.cc) ---

// The region option `option` (box, sphere, cells, block, size-box, size-ball, size-threshold, size-field) with
// its text, parsed and completed against the read, validated `input` (cell ranges expanded; a size field's
// values and side set resolved; the x-y forms refused on HEX8) as coarsen does. Prints the problem and returns
// an exit code, or -1 to go on with *region and *size (null unless a size option) set.
int ResolveRegionOption(const std::string& option, const std::string& value, int time_step, const std::string& in,
                        const core::Mesh& input, const core::MeshSets& sets, core::Region* region,
                        std::shared_ptr<core::SizeField>* size, std::ostream& err);

// Where a transferred field goes in the output file: the array `name` at time step `step` (-1: the file's
// only step, MeshFile::point_data / cell_data).
struct FieldOrigin {
  std::string name;
  int step = -1;
};
// How the input is read for --transfer: the arrays it names (every one when bare), vectors, every time step
// unless --time-step names one.
io::ReadOptions TransferReadOptions(const CoarsenCommandOptions& options);
// The input file's arrays --transfer names (options.transfer, transfer_names, categorical), as fields, with
// where each goes (several time steps: one field per array and step). The arrays a bare --transfer cannot
// carry are named in warnings on `err`. Prints the problem and returns an exit code, or -1 to go on.
int TransferredFields(const CoarsenCommandOptions& options, const io::MeshFile& file, std::vector<core::Field>* fields,
                      std::vector<FieldOrigin>* origin, std::ostream& err);
// The transferred fields into the output file (their values moved), time steps as in `in`.
void PutTransferredFields(const io::MeshFile& in, const std::vector<FieldOrigin>& origin,
                          std::vector<core::Field>* fields, io::MeshFile* written);
// Leaves `written` only the time steps `format` can hold (Exodus and Gmsh: all; others: the last, with a
// warning naming `out`).
void KeepTheStepsTheFormatHolds(io::FileFormat format, const std::string& out, io::MeshFile* written,
                                std::ostream& err);
// The output format from the path's extension, the encoding checked against it; prints the problem.
absl::StatusOr<io::FileFormat> CheckOutputFormat(const std::string& path, const io::WriteOptions& write,
                                                 std::ostream& err);

}  // namespace meshadapt::cli

#endif  // MESHADAPT_CLIENTS_CLI_COMMANDS_H_
