// SPDX-License-Identifier: Apache-2.0
// The mesh model: one cell type per mesh, flat arrays, value semantics, no caches inside.
#ifndef MESHADAPT_CORE_MESH_H_
#define MESHADAPT_CORE_MESH_H_

#include <cstdint>
#include <vector>

#include "absl/strings/string_view.h"
#include "core/ids.h"

namespace meshadapt::core {

// The cell type of a mesh. Local numbering and drawings are in reference_cell.h.
enum class CellType : uint8_t { kQuad4 = 0, kHex8 = 1 };

absl::string_view CellTypeName(CellType type);  // "QUAD4" / "HEX8"
int Dim(CellType type);                         // 2 / 3
int VertsPerCell(CellType type);                // 4 / 8
int FacetsPerCell(CellType type);               // 4 / 6 (a quad's facets are its edges)
int VertsPerFacet(CellType type);               // 2 / 4
int EdgesPerCell(CellType type);                // 4 / 12

// An all-quad (planar, in the x-y plane) or all-hex mesh.
//   coords:      3 * nverts() doubles, x y z interleaved per vertex (z is ignored but kept for QUAD4)
//   cell2verts:  VertsPerCell(cell_type) * ncells() vertex ids in [0, nverts())
//   cell_blocks: ncells() element-block (material) ids
struct Mesh {
  CellType cell_type = CellType::kQuad4;
  std::vector<double> coords;
  std::vector<Id> cell2verts;
  std::vector<int32_t> cell_blocks;

  Id nverts() const { return static_cast<Id>(coords.size() / 3); }
  Id ncells() const { return static_cast<Id>(cell2verts.size() / VertsPerCell(cell_type)); }
  int verts_per_cell() const { return VertsPerCell(cell_type); }
  const Id* cell(Id c) const { return cell2verts.data() + static_cast<int64_t>(c) * verts_per_cell(); }

  bool operator==(const Mesh&) const = default;
};

// Cells of lower dimension than the mesh, as files carry them for boundary and physical groups (Gmsh writes
// boundary lines / quads and points). They are kept beside the mesh, never mistaken for it.
// The enum values are the VTK cell type codes.
enum class LowerCellType : uint8_t { kVertex = 1, kLine = 3, kTriangle = 5, kQuad = 9 };
int VertsPerLowerCell(LowerCellType type);
int LowerCellDim(LowerCellType type);
absl::string_view LowerCellTypeName(LowerCellType type);

//   types:   ncells() types
//   offsets: ncells() + 1 offsets into verts (CSR)
//   verts:   vertex ids of the mesh they sit on
//   tags:    ncells() tags (Gmsh physical tag, or the file's block / cell-entity id; 0 if none)
struct LowerDimCells {
  std::vector<LowerCellType> types;
  std::vector<Id> offsets = {0};
  std::vector<Id> verts;
  std::vector<int32_t> tags;

  Id ncells() const { return static_cast<Id>(types.size()); }
  void Add(LowerCellType type, const Id* cell_verts, int32_t tag);
  bool operator==(const LowerDimCells&) const = default;
};

// Carries lower-dimensional cells through a renumbering of the mesh nodes (old2new: one entry per old
// node, kNone for a removed node). A cell that loses a node, or whose nodes merged (a collapsed boundary
// edge or face), is dropped; the others keep their tag. `dropped` (may be null) counts the dropped cells.
LowerDimCells RenumberLowerCells(const LowerDimCells& cells, const std::vector<Id>& old2new, Id* dropped);

}  // namespace meshadapt::core

#endif  // MESHADAPT_CORE_MESH_H_
