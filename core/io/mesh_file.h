// SPDX-License-Identifier: Apache-2.0
// Reading and writing mesh files: Gmsh MSH 2.2 / 4.1, VTK legacy (.vtk), VTK XML unstructured grid (.vtu),
// Exodus II, MFEM and MEDIT (.mesh), Abaqus (.inp).
#ifndef MESHADAPT_CORE_IO_MESH_FILE_H_
#define MESHADAPT_CORE_IO_MESH_FILE_H_

#include <map>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "core/mesh.h"
#include "core/mesh_sets.h"

namespace meshadapt::io {

// What a file holds: the all-quad or all-hex mesh (its highest-dimensional cells), the lower-dimensional
// cells kept aside (boundary lines / faces / points of physical groups), and what the reader noticed.
struct MeshFile {
  core::Mesh mesh;
  core::LowerDimCells lower;
  std::vector<std::string> warnings;
  // Side sets, node sets and block names as Exodus carries them. Gmsh and VTK readers leave side and node
  // sets in `lower` (CollectSets converts); the writers of those formats write `sets` as lower cells.
  core::MeshSets sets;
  core::PhysicalNames physical_names;  // Gmsh $PhysicalNames
  // Optional provenance arrays, written as cell data `input_cell` and point data `input_node` (Exodus:
  // element and nodal variables at one time step); empty when absent.
  std::vector<core::Id> input_cell, input_node;
  // Scalar point / cell data arrays named in kKeptDataArrays, by name: one value per node, one per mesh
  // cell (those of lower-dimensional cells dropped). Read from VTU, VTK legacy and Gmsh ASCII
  // $NodeData / $ElementData; not written.
  std::map<std::string, std::vector<double>> point_data, cell_data;
};

// The data arrays the readers keep (others are skipped, so big result files cost nothing extra):
// `target_size`, a size field for `meshadapt coarsen --size-field`.
inline constexpr absl::string_view kKeptDataArrays[] = {"target_size"};
bool IsKeptDataArray(absl::string_view name);

enum class FileFormat { kGmsh, kVtkLegacy, kVtu, kExodus, kMfem, kMedit, kAbaqus };
// "gmsh" / "vtk" / "vtu" / "exodus" / "mfem" / "medit" / "abaqus"
absl::string_view FileFormatName(FileFormat format);

// Every side set, node set and block name of `file` in one form: file.sets plus the sets its lower cells
// make (core::SetsFromLowerCells with file.physical_names; sets already in file.sets by id are kept). The
// lower cells that are no set go to `rest`.
core::MeshSets CollectSets(const MeshFile& file, core::LowerDimCells* rest);

// Encoding of the data arrays. kBinary is raw bytes (MSH binary, VTK BINARY, VTU raw appended data);
// kBase64 is VTU's inline base64 "binary" arrays and exists only for .vtu.
enum class Encoding { kAscii, kBinary, kBase64 };
absl::string_view EncodingName(Encoding encoding);

struct WriteOptions {
  Encoding encoding = Encoding::kBinary;
  std::string gmsh_version = "4.1";  // "4.1" or "2.2"
  bool vtu_compress = false;         // zlib-compress VTU binary arrays (vtkZLibDataCompressor)
  // What a .mesh path is written as: kMedit (the default) or kMfem.
  FileFormat mesh_format = FileFormat::kMedit;
  // Where the writers of formats that cannot hold everything (MFEM, MEDIT, Abaqus) say what they left out;
  // may be null.
  std::vector<std::string>* warnings = nullptr;
};

// The format a path's extension names (.msh, .vtk, .vtu, .exo / .e / .ex2, .mesh (kMedit), .inp;
// case-insensitive), INVALID_ARGUMENT otherwise.
absl::StatusOr<FileFormat> FormatFromPath(absl::string_view path);
// The format WriteMeshFile writes `path` in: FormatFromPath, with .mesh as options.mesh_format says.
absl::StatusOr<FileFormat> OutputFormatFromPath(absl::string_view path, const WriteOptions& options);

// Reads a mesh file. The format is taken from the content (MSH, VTK legacy, VTU or netCDF header; MFEM's
// "MFEM ... mesh v1.0" first line, MEDIT's MeshVersionFormatted, an Abaqus *keyword or ** comment), so a
// misnamed file still reads; content that matches none is given to the reader the extension names. Errors: NOT_FOUND if the file cannot be opened; INVALID_ARGUMENT for a malformed file,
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
