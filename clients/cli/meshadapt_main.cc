// SPDX-License-Identifier: Apache-2.0
// `meshadapt`: inspect, validate, convert and coarsen quad / hex meshes (see docs/cli.md).
#include <unistd.h>

#include <cmath>
#include <iostream>
#include <map>
#include <string>
#include <tuple>
#include <vector>

#include "CLI/CLI.hpp"
#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "clients/cli/commands.h"
#include "clients/cli/refine_command.h"

namespace {

// CLI11's range and sign checks compare, and NaN fails no comparison: every number flag takes this first.
const CLI::Validator kFinite(
    [](std::string& text) {
      double x = 0;
      if (!absl::SimpleAtod(text, &x)) return std::string();  // the option's own conversion names it
      return std::isfinite(x) ? std::string() : "'" + text + "' is not a finite number";
    },
    "FINITE");

}  // namespace

int main(int argc, char** argv) {
  using namespace meshadapt;  // NOLINT
  CLI::App app{"meshadapt: localized conforming coarsening of all-quad and all-hex meshes"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "meshadapt 0.1.0");

  cli::InfoOptions info;
  CLI::App* info_cmd = app.add_subcommand("info", "Print counts, bounds, blocks, quality and validity of a mesh file");
  info_cmd->add_option("FILE", info.path, "Mesh file (.msh, .vtk, .vtu, .exo, .mesh, .inp)")->required();
  info_cmd->add_flag("--json", info.json, "Print JSON instead of text");

  std::string validate_path;
  CLI::App* validate_cmd = app.add_subcommand("validate", "Check a mesh file; exit 0 if valid, 1 if not");
  validate_cmd->add_option("FILE", validate_path, "Mesh file")->required();
  int validate_threads = 1;
  // --threads on validate, convert and coarsen: the output never depends on it.
  auto add_threads = [](CLI::App* cmd, int* threads) {
    cmd->add_option("--threads", *threads,
                    "N: threads for the stages that sweep the whole mesh (default 1; 0: one per CPU); the output "
                    "is the same for any N")
        ->check(CLI::Range(0, 1024));
  };
  add_threads(validate_cmd, &validate_threads);

  // The output-encoding flags convert and coarsen share.
  struct EncodingFlags {
    bool ascii = false, binary = false, base64 = false;
  };
  auto add_encoding = [](CLI::App* cmd, EncodingFlags* flags, io::WriteOptions* write) {
    auto* ascii_flag = cmd->add_flag("--ascii", flags->ascii, "Write ASCII");
    auto* binary_flag = cmd->add_flag("--binary", flags->binary, "Write binary (the default; raw appended for .vtu)");
    auto* base64_flag = cmd->add_flag("--base64", flags->base64, "Write inline base64 arrays (.vtu only)");
    ascii_flag->excludes(binary_flag)->excludes(base64_flag);
    binary_flag->excludes(base64_flag);
    cmd->add_option("--msh-version", write->gmsh_version, "Gmsh format version: 4.1 or 2.2")
        ->check(CLI::IsMember({"4.1", "2.2"}));
    cmd->add_flag("--compress", write->vtu_compress, "zlib-compress .vtu binary arrays");
    cmd->add_option("--mesh-format", write->mesh_format, "What a .mesh output is: medit (the default) or mfem")
        ->transform(CLI::CheckedTransformer(
            std::map<std::string, io::FileFormat>{{"medit", io::FileFormat::kMedit}, {"mfem", io::FileFormat::kMfem}},
            CLI::ignore_case));
  };
  auto encoding = [](const EncodingFlags& flags) {
    return flags.ascii ? io::Encoding::kAscii : flags.base64 ? io::Encoding::kBase64 : io::Encoding::kBinary;
  };

  cli::ConvertOptions convert;
  EncodingFlags convert_encoding;
  bool no_validate = false;
  CLI::App* convert_cmd = app.add_subcommand("convert", "Convert between formats (chosen by the file extensions)");
  convert_cmd->add_option("IN", convert.in, "Input mesh file")->required();
  convert_cmd->add_option("OUT", convert.out, "Output mesh file: .msh, .vtk, .vtu, .exo (.e, .ex2: Exodus II), .mesh (MEDIT; MFEM with --mesh-format mfem) or .inp (Abaqus)")
      ->required();
  add_encoding(convert_cmd, &convert_encoding, &convert.write);
  convert_cmd->add_flag("--no-validate", no_validate, "Convert even if the mesh is invalid");
  convert_cmd->add_flag("--quality-field", convert.quality_field,
                        "Write cell data scaled_jacobian (VTU, VTK, Gmsh $ElementData, Exodus element variable)");
  add_threads(convert_cmd, &convert.threads);

  cli::CoarsenCommandOptions coarsen;
  EncodingFlags coarsen_encoding;
  CLI::App* coarsen_cmd =
      app.add_subcommand("coarsen", "Coarsen a QUAD4 mesh inside a region, keeping it conforming and all-quad");
  coarsen_cmd->add_option("IN", coarsen.in, "Input mesh file")->required();
  coarsen_cmd->add_option("OUT", coarsen.out, "Output mesh file: .msh, .vtk, .vtu, .exo (.e, .ex2: Exodus II), .mesh (MEDIT; MFEM with --mesh-format mfem) or .inp (Abaqus)")
      ->required();
  CLI::Option_group* region = coarsen_cmd->add_option_group("region", "Where to coarsen: exactly one of");
  std::string box, sphere, cells, blocks;
  CLI::Option* box_opt = region->add_option(
      "--box", box, "X0,Y0,X1,Y1 or X0,Y0,Z0,X1,Y1,Z1: the cells whose centroid is in the box (inclusive)");
  CLI::Option* sphere_opt =
      region->add_option("--sphere", sphere, "CX,CY,R or CX,CY,CZ,R: the cells whose centroid is within R");
  CLI::Option* cells_opt = region->add_option(
      "--cells", cells, "FILE_OR_LIST: cell ids and ranges (3,4,7-12), or a file of ids separated by spaces or commas");
  CLI::Option* block_opt = region->add_option("--block", blocks, "ID[,ID...]: the cells of these blocks");
  std::string size_box, size_ball, size_threshold, size_field;
  CLI::Option* size_box_opt = region->add_option(
      "--size-box", size_box, "X0,Y0[,Z0],X1,Y1[,Z1],VIN,VOUT,THICKNESS: coarsen to Gmsh's Box size field");
  CLI::Option* size_ball_opt = region->add_option("--size-ball", size_ball,
                                                  "CX,CY[,CZ],R,VIN,VOUT,THICKNESS: coarsen to Gmsh's Ball size field");
  CLI::Option* size_threshold_opt = region->add_option(
      "--size-threshold", size_threshold,
      "DMIN,DMAX,SMIN,SMAX;points=X,Y,Z[;X,Y,Z...] or ;box=X0,Y0,Z0,X1,Y1,Z1 or ;sideset=NAME [;sigmoid]: Gmsh's "
      "Threshold field");
  CLI::Option* size_field_opt = region->add_option(
      "--size-field", size_field,
      "FILE[:NAME]: coarsen to the target sizes in FILE's point (or cell) array NAME (default target_size), on "
      "the input's nodes (cells); VTU, VTK, Gmsh $NodeData / $ElementData or Exodus nodal / element variables");
  coarsen_cmd
      ->add_option("--time-step", coarsen.time_step,
                   "N: the --size-field file's time step (Exodus: from 1; Gmsh: the time-step tag, from 0); "
                   "default the last")
      ->check(CLI::Range(0, 1 << 30));
  region->require_option(1);
  CLI::Option* levels_opt =
      coarsen_cmd
          ->add_option("--levels", coarsen.levels,
                       "Number of 2:1 coarsening passes (default 1; size fields: at most, default 8)")
          ->check(CLI::Range(1, 64));
  coarsen_cmd
      ->add_option("--feature-angle", coarsen.feature_angle_deg,
                   "DEG: boundary edges/faces turning by more than this are features kept exactly (default 45)")
      ->check(kFinite)
      ->check(CLI::Range(0.0, 180.0));
  coarsen_cmd
      ->add_option("--hausd", coarsen.hausd,
                   "H: largest distance of the output boundary to the input's (default 0: 0.1 x the local "
                   "boundary edge length)")
      ->check(kFinite)
      ->check(CLI::NonNegativeNumber);
  coarsen_cmd->add_option("--hgrad", coarsen.hgrad,
                          "H|off: size fields: the target grows by at most a factor H > 1 between neighbouring "
                          "cells (default 2); off: the field as given");
  coarsen_cmd->add_option("--report", coarsen.report, "Write the diagnostics to this JSON file");
  add_threads(coarsen_cmd, &coarsen.threads);
  coarsen_cmd->add_flag("--provenance", coarsen.provenance,
                        "Write cell data input_cell and point data input_node (an input cell / node per output one)");
  coarsen_cmd->add_flag("--quality-field", coarsen.quality_field,
                        "Write cell data scaled_jacobian and coarsened (1: a cell the coarsening changed, else 0)");
  CLI::Option* transfer_opt =
      coarsen_cmd
          ->add_option("--transfer", coarsen.transfer_names,
                       "[NAME,...]: carry the input's point / cell arrays onto the output (default: all of them)")
          ->expected(0, 1)
          ->delimiter(',');
  coarsen_cmd->add_option("--categorical", coarsen.categorical,
                          "NAME,...: cell arrays of integer labels (material ids), moved by majority")
      ->delimiter(',');
  coarsen_cmd->add_option("--report-plot", coarsen.report_plot,
                          "PLOT.png|.svg|.pdf: histogram of the scaled Jacobian before and after");
  add_encoding(coarsen_cmd, &coarsen_encoding, &coarsen.write);
  CLI::Option* server_opt = coarsen_cmd->add_option(
      "--server", coarsen.server, "HOST:PORT of a meshadapt-server: coarsen there (same output and report)");
  coarsen_cmd->add_option("--tls-ca", coarsen.tls_ca, "PEM CA of the server's certificate: connect with TLS")
      ->needs(server_opt);
  CLI::Option* coarsen_cert =
      coarsen_cmd->add_option("--tls-cert", coarsen.tls_cert, "PEM client certificate (mutual TLS; needs --tls-ca)")
          ->needs(server_opt);
  CLI::Option* coarsen_key =
      coarsen_cmd->add_option("--tls-key", coarsen.tls_key, "PEM key of --tls-cert")->needs(server_opt);
  coarsen_cert->needs(coarsen_key);
  coarsen_key->needs(coarsen_cert);
  coarsen_cmd->add_option("--timeout", coarsen.timeout_s, "Deadline of the server call in seconds (default none)")
      ->check(kFinite)
      ->check(CLI::PositiveNumber)
      ->needs(server_opt);

  coarsen_cmd
      ->add_option("--region-only", coarsen.region_only,
                   "auto|always|never: send only the region and the cells around it (auto: when they are at "
                   "most a quarter of the mesh and no --transfer; same output)")
      ->check(CLI::IsMember({"auto", "always", "never"}))
      ->needs(server_opt);
  coarsen_cmd
      ->add_flag("--service-stats", coarsen.service_stats,
                 "Print the path taken, the bytes on the wire and the server's stage times (stderr)")
      ->needs(server_opt);

  bool quiet = false;
  coarsen_cmd->add_flag("--quiet,-q", quiet, "No progress bar (drawn on a terminal stderr with --server)");

  cli::RefineCommand refine(&app), adapt(&app, /*adapt=*/true);  // clients/cli/refine_command.cc

  cli::RenderOptions render;
  std::vector<std::string> render_files;
  CLI::App* render_cmd =
      app.add_subcommand("render", "Draw one mesh, or two side by side (before / after), to a PNG, SVG or PDF picture");
  render_cmd->add_option("FILES", render_files, "IN [IN2] OUT.png|OUT.svg|OUT.pdf")->required()->expected(2, 3);
  render_cmd->add_option("--color", render.color, "Colour the cells by quality (scaled Jacobian), block or coarsened")
      ->capture_default_str();
  render_cmd->add_option("--view", render.view, "iso, x, y or z (default: z for QUAD4 meshes, iso for HEX8)");
  render_cmd->add_option(
      "--size", render.size,
      "WIDTHxHEIGHT in pixels (default: 1200 wide, 1600 for two inputs, as tall as the meshes need)");

  cli::HealthOptions health;
  CLI::App* health_cmd = app.add_subcommand(
      "health", "grpc.health.v1 check of a meshadapt-server: exit 0 when SERVING, 1 otherwise (probes, scripts)");
  health_cmd->add_option("--server", health.server, "HOST:PORT of the server")->required();
  health_cmd->add_option("--service", health.service, "Service name to check (default \"\": the whole server)");
  health_cmd->add_option("--timeout", health.timeout_s, "Seconds to wait for the answer")
      ->check(kFinite)
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  health_cmd->add_option("--tls-ca", health.tls_ca, "PEM CA of the server's certificate: connect with TLS");
  CLI::Option* health_cert =
      health_cmd->add_option("--tls-cert", health.tls_cert, "PEM client certificate (mutual TLS; needs --tls-ca)");
  CLI::Option* health_key = health_cmd->add_option("--tls-key", health.tls_key, "PEM key of --tls-cert");
  health_cert->needs(health_key);
  health_key->needs(health_cert);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? cli::kExitOk : cli::kExitUsage;
  }
  if (info_cmd->parsed()) return cli::RunInfo(info, std::cout, std::cerr);
  if (validate_cmd->parsed()) return cli::RunValidate(validate_path, std::cout, std::cerr, validate_threads);
  if (convert_cmd->parsed()) {
    convert.write.encoding = encoding(convert_encoding);
    convert.validate = !no_validate;
    return cli::RunConvert(convert, std::cout, std::cerr);
  }
  if (coarsen_cmd->parsed()) {
    for (const auto& [name, option, value] :
         {std::tuple{"box", box_opt, &box}, std::tuple{"sphere", sphere_opt, &sphere},
          std::tuple{"cells", cells_opt, &cells}, std::tuple{"block", block_opt, &blocks},
          std::tuple{"size-box", size_box_opt, &size_box}, std::tuple{"size-ball", size_ball_opt, &size_ball},
          std::tuple{"size-threshold", size_threshold_opt, &size_threshold},
          std::tuple{"size-field", size_field_opt, &size_field}}) {
      if (option->count() > 0) {
        coarsen.region_option = name;
        coarsen.region_value = *value;
      }
    }
    if (absl::StartsWith(coarsen.region_option, "size-") && levels_opt->count() == 0) coarsen.levels = 8;
    coarsen.write.encoding = encoding(coarsen_encoding);
    coarsen.progress = !quiet && !coarsen.server.empty() && isatty(STDERR_FILENO) == 1;
    coarsen.transfer = transfer_opt->count() > 0;
    coarsen.transfer_time_step = coarsen.time_step;
    return cli::RunCoarsen(coarsen, std::cout, std::cerr);
  }
  if (refine.parsed()) return refine.Run(std::cout, std::cerr);
  if (adapt.parsed()) return adapt.Run(std::cout, std::cerr);
  if (render_cmd->parsed()) {
    render.out = render_files.back();
    render.inputs.assign(render_files.begin(), render_files.end() - 1);
    return cli::RunRender(render, std::cout, std::cerr);
  }
  if (health_cmd->parsed()) return cli::RunHealth(health, std::cout, std::cerr);
  return cli::kExitUsage;
}
