// SPDX-License-Identifier: Apache-2.0
// Reading and writing mesh files: Gmsh MSH 2.2 / 4.1, VTK legacy (.vtk), VTK XML unstructured grid (.vtu).
#ifndef MESHADAPT_CORE_IO_MESH_FILE_H_
#define MESHADAPT_CORE_IO_MESH_FILE_H_

#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "core/mesh.h"

namespace meshadapt::io {

// What a file holds: the all-quad or all-hex mesh (its highest-dimensional cells), the lower-dimensional
// cells kept aside (boundary lines / faces / points of physical groups), and what the reader noticed.
struct MeshFile {
  core::Mesh mesh;
  core::LowerDimCells lower;
  std::vector<std::string> warnings;
};

enum class FileFormat { kGmsh, kVtkLegacy, kVtu };
absl::string_view FileFormatName(FileFormat format);  // "gmsh" / "vtk" / "vtu"

// Encoding of the data arrays. kBinary is raw bytes (MSH binary, VTK BINARY, VTU raw appended data);
// kBase64 is VTU's inline base64 "binary" arrays and exists only for .vtu.
enum class Encoding { kAscii, kBinary, kBase64 };
absl::string_view EncodingName(Encoding encoding);

struct WriteOptions {
  Encoding encoding = Encoding::kBinary;
  std::string gmsh_version = "4.1";  // "4.1" or "2.2"
  bool vtu_compress = false;         // zlib-compress VTU binary arrays (vtkZLibDataCompressor)
};

// The format a path's extension names (.msh, .vtk, .vtu; case-insensitive), INVALID_ARGUMENT otherwise.
absl::StatusOr<FileFormat> FormatFromPath(absl::string_view path);

// Reads a mesh file. The format is taken from the content (MSH, VTK legacy or VTU header), so a misnamed
// file still reads. Errors: NOT_FOUND if the file cannot be opened; INVALID_ARGUMENT for a malformed file,
// naming the file, the line (text) or byte offset (binary) and what was expected. The mesh is not validated
// here (core::Validate does that); ids are checked to be in range.
absl::StatusOr<MeshFile> ReadMeshFile(const std::string& path);

// Parses a file's bytes; `name` is used in messages only.
absl::StatusOr<MeshFile> ParseMeshFile(absl::string_view bytes, absl::string_view name);

// Writes `file` (mesh and lower cells) in the format the path's extension names.
absl::Status WriteMeshFile(const std::string& path, const MeshFile& file, const WriteOptions& options = {});

// Serialises to bytes in `format`.
absl::StatusOr<std::string> FormatMeshFile(const MeshFile& file, FileFormat format, const WriteOptions& options);

}  // namespace meshadapt::io

#endif  // MESHADAPT_CORE_IO_MESH_FILE_H_
