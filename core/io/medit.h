// SPDX-License-Identifier: Apache-2.0
// MEDIT / Gamma Mesh Format, ASCII (.mesh; MeshVersionFormatted 1 or 2): the format of MMG and of HexaLab's
// hex mesh collection. Read: Vertices (their references), Edges, Triangles, Quadrilaterals, Hexahedra (and
// Tetrahedra / Prisms / Pyramids, refused by name), each with its reference. The cells of the highest
// dimension are the mesh, their references the block ids; the others are lower-dimensional cells tagged with
// their reference (so boundary Edges of a quad mesh and boundary Quadrilaterals of a hex mesh become side
// sets with the reference as id, through CollectSets). Vertex references become node sets (one per nonzero
// reference) unless every vertex has the same one. Corners, Ridges, Required* and normal / tangent
// sections are skipped with a warning; second-order sections (EdgesP2, QuadrilateralsQ2, HexahedraQ2, ...)
// and unknown keywords are refused. The binary .meshb form is not read.
#ifndef MESHADAPT_CORE_IO_MEDIT_H_
#define MESHADAPT_CORE_IO_MEDIT_H_

#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "core/io/mesh_file.h"

namespace meshadapt::io {

// Whether `head` (the file's first bytes, leading blanks and # comments allowed) starts like a MEDIT file.
bool LooksLikeMedit(absl::string_view head);

absl::StatusOr<MeshFile> ParseMedit(absl::string_view bytes, absl::string_view name);

// MeshVersionFormatted 2, Dimension 2 for a quad mesh with z = 0 everywhere (else 3). Cells carry their
// block id as reference; side-set facets are written as Edges (quad mesh) or Quadrilaterals (hex mesh) with
// the set id as reference, other lower-dimensional cells with their tag; a node carries the id of the first
// node set that holds it. What MEDIT cannot hold (names, a node's other node sets, lower points) is
// counted in `warnings`.
absl::StatusOr<std::string> FormatMedit(const MeshFile& file, std::vector<std::string>* warnings);

}  // namespace meshadapt::io

#endif  // MESHADAPT_CORE_IO_MEDIT_H_
