// SPDX-License-Identifier: Apache-2.0
// `meshadapt`: inspect, validate and convert quad / hex meshes (see README "Command-line reference").
#include <iostream>
#include <string>

#include "CLI/CLI.hpp"
#include "clients/cli/commands.h"

int main(int argc, char** argv) {
  using namespace meshadapt;  // NOLINT
  CLI::App app{"meshadapt: localized conforming coarsening of all-quad and all-hex meshes"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "meshadapt 0.1.0");

  cli::InfoOptions info;
  CLI::App* info_cmd = app.add_subcommand("info", "Print counts, bounds, blocks, quality and validity of a mesh file");
  info_cmd->add_option("FILE", info.path, "Mesh file (.msh, .vtk, .vtu)")->required();
  info_cmd->add_flag("--json", info.json, "Print JSON instead of text");

  std::string validate_path;
  CLI::App* validate_cmd = app.add_subcommand("validate", "Check a mesh file; exit 0 if valid, 1 if not");
  validate_cmd->add_option("FILE", validate_path, "Mesh file")->required();

  cli::ConvertOptions convert;
  bool ascii = false, binary = false, base64 = false, no_validate = false;
  CLI::App* convert_cmd = app.add_subcommand("convert", "Convert between formats (chosen by the file extensions)");
  convert_cmd->add_option("IN", convert.in, "Input mesh file")->required();
  convert_cmd->add_option("OUT", convert.out, "Output mesh file: .msh, .vtk or .vtu")->required();
  auto* ascii_flag = convert_cmd->add_flag("--ascii", ascii, "Write ASCII");
  auto* binary_flag = convert_cmd->add_flag("--binary", binary, "Write binary (the default; raw appended for .vtu)");
  auto* base64_flag = convert_cmd->add_flag("--base64", base64, "Write inline base64 arrays (.vtu only)");
  ascii_flag->excludes(binary_flag)->excludes(base64_flag);
  binary_flag->excludes(base64_flag);
  convert_cmd->add_option("--msh-version", convert.write.gmsh_version, "Gmsh format version: 4.1 or 2.2")
      ->check(CLI::IsMember({"4.1", "2.2"}));
  convert_cmd->add_flag("--compress", convert.write.vtu_compress, "zlib-compress .vtu binary arrays");
  convert_cmd->add_flag("--no-validate", no_validate, "Convert even if the mesh is invalid");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? cli::kExitOk : cli::kExitUsage;
  }
  if (info_cmd->parsed()) return cli::RunInfo(info, std::cout, std::cerr);
  if (validate_cmd->parsed()) return cli::RunValidate(validate_path, std::cout, std::cerr);
  if (convert_cmd->parsed()) {
    convert.write.encoding = ascii ? io::Encoding::kAscii : base64 ? io::Encoding::kBase64 : io::Encoding::kBinary;
    convert.validate = !no_validate;
    return cli::RunConvert(convert, std::cout, std::cerr);
  }
  return cli::kExitUsage;
}
