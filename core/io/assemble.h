// SPDX-License-Identifier: Apache-2.0
// Turning the cells a file lists (of any supported kind) into the mesh plus the lower-dimensional cells
// kept aside. Shared by every reader so that all formats agree on what "the mesh" is.
#ifndef MESHADAPT_CORE_IO_ASSEMBLE_H_
#define MESHADAPT_CORE_IO_ASSEMBLE_H_

#include <cstdint>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "core/io/mesh_file.h"

namespace meshadapt::io {

// Element kinds a file may contain. Tets, wedges and pyramids are recognised so the message can say
// what they are; a mesh made of them is rejected.
enum class ElementKind : uint8_t { kVertex, kLine, kTriangle, kQuad, kTet, kHex, kWedge, kPyramid };
int ElementKindDim(ElementKind kind);
int ElementKindVerts(ElementKind kind);
absl::string_view ElementKindName(ElementKind kind);

// Cells in file order.
//   kinds:   one per cell
//   verts:   ElementKindVerts(kind) dense node ids per cell, concatenated, in Gmsh/VTK local order
//   tags:    one block / physical tag per cell (0 if the file has none)
//   ids:     the file's own id per cell (Gmsh element tag; VTK cell index), used in messages
struct FileCells {
  std::vector<ElementKind> kinds;
  std::vector<core::Id> verts;
  std::vector<int32_t> tags;
  std::vector<int64_t> ids;
  void Reserve(size_t ncells, size_t nverts);
};

// Data arrays a reader kept (ReadOptions::Keeps), in file order: one tuple per node, one per file cell,
// of the components listed (absent: 1); and the names of all the point / cell arrays it saw. With several
// time steps (Gmsh, ReadOptions::all_time_steps), `steps` holds each step's arrays by step index, and
// point / cell the last read.
struct FileData {
  std::map<std::string, std::vector<double>> point, cell;
  std::map<std::string, int> point_components, cell_components;
  std::set<std::string> point_names, cell_names;
  struct Step {
    double time = 0;
    std::map<std::string, std::vector<double>> point, cell;
  };
  std::map<int64_t, Step> steps;
};

// The mesh is made of the cells of the highest dimension present: all QUAD4 (dimension 2) or all HEX8
// (dimension 3). Lower-dimensional vertex / line / triangle / quad cells go to MeshFile::lower.
// Errors (INVALID_ARGUMENT, prefixed by `name`): no cells; top-dimensional cells of another or mixed kind
// (naming the first offending cell by its file id); node ids out of range. `coords` is 3 per node. `data`
// goes to MeshFile::point_data / cell_data (cell arrays reduced to the mesh cells); an array of the wrong
// length is dropped with a warning.
absl::StatusOr<MeshFile> AssembleMeshFile(absl::string_view name, std::vector<double> coords, FileCells cells,
                                          FileData data = {});

}  // namespace meshadapt::io

#endif  // MESHADAPT_CORE_IO_ASSEMBLE_H_
