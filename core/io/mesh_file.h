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
  // Scalar point / cell data arrays named in ReadOptions::data_arrays, by name: one value per node, one per
  // mesh cell (those of lower-dimensional cells dropped). Read from VTU, VTK legacy, Gmsh $NodeData /
  // $ElementData and Exodus nodal / element variables. Written by every writer but CGNS as Float64 arrays:
  // VTU / VTK <PointData> / <CellData> (NaN on the lower-dimensional cells), Gmsh $NodeData / $ElementData,
  // Exodus nodal / element variables at one time step (CheckDataArrays says which names and sizes a writer
  // takes).
  std::map<std::string, std::vector<double>> point_data, cell_data;
  // Values per node / cell of the arrays with more than one (a displacement: 3, interleaved), by name; an
  // array not listed has one. Readers keep such arrays with ReadOptions::vector_arrays only.
  std::map<std::string, int> point_components, cell_components;
  int Components(bool points, const std::string& name) const;
  // Every time step of the kept arrays, read from Exodus and Gmsh with ReadOptions::all_time_steps when the
  // file has more than one (point_data / cell_data then hold the last). The Exodus and Gmsh writers write them
  // all, step k + 1 (Gmsh: time-step tag k) at time_steps[k].time, taking an array a step lacks from
  // point_data / cell_data; the other writers write point_data / cell_data alone.
  struct TimeStep {
    double time = 0;
    std::map<std::string, std::vector<double>> point_data, cell_data;
  };
  std::vector<TimeStep> time_steps;
  // The names of every point / cell array (Exodus: nodal / element variable) the file has, kept or not,
  // sorted: what a missing array's message lists.
  std::vector<std::string> point_array_names, cell_array_names;
};

// INVALID_ARGUMENT naming the array unless every point_data array has nverts() tuples, every cell_data
// array ncells(), each of 1 to kMaxComponents values, and every name is a word all formats carry (letters, digits, '_', '-', '.'; not
// block_id, input_cell or input_node, which the writers write themselves).
absl::Status CheckDataArrays(const MeshFile& file);

// What the readers keep beyond the mesh. Other data arrays are skipped, so big result files cost nothing extra.
struct ReadOptions {
  // Names of the scalar point / cell arrays to keep: `target_size`, a size field for `meshadapt coarsen
  // --size-field`; `scaled_jacobian` and `coarsened`, the cell arrays `--quality-field` writes (`meshadapt
  // render --color coarsened` reads them back).
  std::vector<std::string> data_arrays = {"target_size", "scaled_jacobian", "coarsened"};
  // Exodus: the time step (1-based) whose variables are read; Gmsh: the $NodeData / $ElementData time-step
  // tag (0-based) to keep. -1: the last.
  int time_step = -1;
  // Keep every scalar point and cell array (`meshadapt coarsen --transfer`).
  bool all_data_arrays = false;
  // Exodus and Gmsh, with time_step -1: read the kept arrays of every time step into MeshFile::time_steps.
  bool all_time_steps = false;
  // Keep arrays of 2 to kMaxComponents values per tuple too (VTU NumberOfComponents, VTK VECTORS / NORMALS /
  // TENSORS / FIELD arrays, Gmsh $NodeData / $ElementData components); Exodus stores components as separate
  // variables (disp_x, disp_y, ...), read as scalars.
  bool vector_arrays = false;
  bool Keeps(absl::string_view name) const;
  // Whether `name` is in data_arrays.
  bool Named(absl::string_view name) const;
  // What a reader does with an array of `components` values per tuple: read it; skip it (not kept, or kept
  // only by all_data_arrays with several components and no vector_arrays); or refuse the file (an array
  // asked for by name that is no scalar without vector_arrays, or one of more than kMaxComponents values).
  enum class Action { kRead, kSkip, kRefuse };
  Action ForArray(absl::string_view name, int64_t components) const;
};

inline constexpr int kMaxComponents = 9;  // a 3 x 3 tensor

// The named point (else cell) array of `file` as read with `options`; INVALID_ARGUMENT naming the array and
// listing the arrays the file has when it is missing. `*on_points` says which it was;
// `*components` (may be null) gets its values per tuple.
absl::StatusOr<const std::vector<double>*> FindDataArray(const MeshFile& file, absl::string_view name,
                                                         bool* on_points, int* components = nullptr);

enum class FileFormat { kGmsh, kVtkLegacy, kVtu, kExodus, kCgns, kMfem, kMedit, kAbaqus };
// "gmsh" / "vtk" / "vtu" / "exodus" / "cgns" / "mfem" / "medit" / "abaqus"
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
absl::StatusOr<MeshFile> ReadMeshFile(const std::string& path, const ReadOptions& options = {});

// Parses a file's bytes; `name` is used in messages only.
absl::StatusOr<MeshFile> ParseMeshFile(absl::string_view bytes, absl::string_view name,
                                       const ReadOptions& options = {});

// Writes `file` (mesh and lower cells) in the format the path's extension names. What the format cannot
// hold (Exodus: lower cells that are neither sets nor tagged facets) is said in `warnings`, if given.
absl::Status WriteMeshFile(const std::string& path, const MeshFile& file, const WriteOptions& options = {},
                           std::vector<std::string>* warnings = nullptr);

// Serialises to bytes in `format`.
absl::StatusOr<std::string> FormatMeshFile(const MeshFile& file, FileFormat format, const WriteOptions& options);

}  // namespace meshadapt::io

#endif  // MESHADAPT_CORE_IO_MESH_FILE_H_
