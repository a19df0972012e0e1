// SPDX-License-Identifier: Apache-2.0
#include "core/io/mesh_file.h"

#include <algorithm>
#include <cctype>

#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "core/io/gmsh.h"
#include "core/io/io_util.h"
#include "core/io/vtk_legacy.h"
#include "core/io/vtu.h"
#include "core/status_macros.h"

namespace meshadapt::io {

absl::string_view FileFormatName(FileFormat format) {
  switch (format) {
    case FileFormat::kGmsh:
      return "gmsh";
    case FileFormat::kVtkLegacy:
      return "vtk";
    case FileFormat::kVtu:
      return "vtu";
  }
  return "?";
}

absl::string_view EncodingName(Encoding encoding) {
  switch (encoding) {
    case Encoding::kAscii:
      return "ascii";
    case Encoding::kBinary:
      return "binary";
    case Encoding::kBase64:
      return "base64";
  }
  return "?";
}

absl::StatusOr<FileFormat> FormatFromPath(absl::string_view path) {
  const size_t dot = path.rfind('.');
  const std::string ext = dot == absl::string_view::npos ? "" : absl::AsciiStrToLower(path.substr(dot));
  if (ext == ".msh") return FileFormat::kGmsh;
  if (ext == ".vtk") return FileFormat::kVtkLegacy;
  if (ext == ".vtu") return FileFormat::kVtu;
  return absl::InvalidArgumentError(
      absl::StrCat(path, ": unknown file extension '", ext, "'; expected .msh, .vtk or .vtu"));
}

absl::StatusOr<MeshFile> ParseMeshFile(absl::string_view bytes, absl::string_view name) {
  // Sniff the first non-blank bytes rather than trusting the extension.
  size_t start = 0;
  while (start < bytes.size() && std::isspace(static_cast<unsigned char>(bytes[start]))) ++start;
  const absl::string_view head = bytes.substr(start, 256);
  if (absl::StartsWith(head, "$MeshFormat")) return ParseGmsh(bytes, name);
  if (absl::StartsWith(head, "# vtk DataFile")) return ParseVtkLegacy(bytes, name);
  if (absl::StartsWith(head, "<?xml") || absl::StartsWith(head, "<VTKFile")) return ParseVtu(bytes, name);
  if (bytes.empty()) return absl::InvalidArgumentError(absl::StrCat(name, ": the file is empty"));
  return absl::InvalidArgumentError(absl::StrCat(
      name,
      ": byte offset 0: not a mesh file meshadapt reads (expected '$MeshFormat' for Gmsh, '# vtk DataFile' "
      "for VTK legacy or '<VTKFile' for VTU)"));
}

absl::StatusOr<MeshFile> ReadMeshFile(const std::string& path) {
  ASSIGN_OR_RETURN(FileBytes bytes, FileBytes::Open(path));
  return ParseMeshFile(bytes.view(), path);
}

absl::StatusOr<std::string> FormatMeshFile(const MeshFile& file, FileFormat format, const WriteOptions& options) {
  if (options.encoding == Encoding::kBase64 && format != FileFormat::kVtu) {
    return absl::InvalidArgumentError("base64 encoding exists only for .vtu files");
  }
  switch (format) {
    case FileFormat::kGmsh:
      return FormatGmsh(file, options);
    case FileFormat::kVtkLegacy:
      return FormatVtkLegacy(file, options);
    case FileFormat::kVtu:
      return FormatVtu(file, options);
  }
  return absl::InternalError("unknown format");
}

absl::Status WriteMeshFile(const std::string& path, const MeshFile& file, const WriteOptions& options) {
  ASSIGN_OR_RETURN(FileFormat format, FormatFromPath(path));
  ASSIGN_OR_RETURN(std::string bytes, FormatMeshFile(file, format, options));
  return WriteFileBytes(path, bytes);
}

}  // namespace meshadapt::io
