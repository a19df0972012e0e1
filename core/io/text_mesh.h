// SPDX-License-Identifier: Apache-2.0
// Pieces the keyword-based text formats (MFEM, MEDIT, Abaqus) share: comment blanking, count-against-size
// checks before allocating, the one-cell-kind check with the offending cell's line, and, for the writers,
// the sets a file carries in the form those formats can hold (facets by their nodes).
#ifndef MESHADAPT_CORE_IO_TEXT_MESH_H_
#define MESHADAPT_CORE_IO_TEXT_MESH_H_

#include <cstdint>
#include <string>
#include <vector>

#include "absl/functional/function_ref.h"
#include "absl/status/status.h"
#include "absl/strings/string_view.h"
#include "core/io/assemble.h"
#include "core/io/io_util.h"
#include "core/io/mesh_file.h"

namespace meshadapt::io {

// `text` with every comment (from `mark` to the end of the line) replaced by spaces, so line numbers and
// offsets stay those of the file. Returns `text` itself when it has no `mark`, else a view of *storage.
absl::string_view BlankComments(absl::string_view text, char mark, std::string* storage);

// INVALID_ARGUMENT at the cursor unless `count` (of `what`) is in [0, kMaxId] and `count` items of at least
// `min_bytes` bytes each fit in what is left of the text: a count is checked before anything is allocated.
absl::Status CheckCount(TextCursor& cursor, int64_t count, size_t min_bytes, absl::string_view what);

// The mesh is the cells of the highest dimension present, and they must all be QUAD4 or all HEX8: the first
// cell that breaks this is named with its file id, its kind and the line `line_of(c)` it is on.
absl::Status CheckCellKinds(absl::string_view name, const FileCells& cells, absl::FunctionRef<int(size_t)> line_of);

// What a writer of a set-less format needs: the sets of `file` (CollectSets), plus the lower cells that are
// no set (`rest`).
struct WritableSets {
  core::MeshSets sets;
  core::LowerDimCells rest;
};
WritableSets SetsToWrite(const MeshFile& file);

// The facet's nodes in the cell's outward order (reference_cell.h), `n` set to 2 or 4.
void FacetNodes(const core::Mesh& mesh, core::Id cell, int local_facet, core::Id out[4], int* n);

// Whether every z coordinate is 0 (a quad mesh is then written with 2 coordinates per node).
bool PlanarZ0(const core::Mesh& mesh);

// One warning naming what a format cannot hold (`what`: "block names", ...), appended when `count` > 0.
void WarnDropped(std::vector<std::string>* warnings, absl::string_view format, int64_t count, absl::string_view what);

}  // namespace meshadapt::io

#endif  // MESHADAPT_CORE_IO_TEXT_MESH_H_
