// SPDX-License-Identifier: Apache-2.0
#include "core/mesh.h"

namespace meshadapt::core {

absl::string_view CellTypeName(CellType type) { return type == CellType::kHex8 ? "HEX8" : "QUAD4"; }
int Dim(CellType type) { return type == CellType::kHex8 ? 3 : 2; }
int VertsPerCell(CellType type) { return type == CellType::kHex8 ? 8 : 4; }
int FacetsPerCell(CellType type) { return type == CellType::kHex8 ? 6 : 4; }
int VertsPerFacet(CellType type) { return type == CellType::kHex8 ? 4 : 2; }
int EdgesPerCell(CellType type) { return type == CellType::kHex8 ? 12 : 4; }

int VertsPerLowerCell(LowerCellType type) {
  switch (type) {
    case LowerCellType::kVertex:
      return 1;
    case LowerCellType::kLine:
      return 2;
    case LowerCellType::kTriangle:
      return 3;
    case LowerCellType::kQuad:
      return 4;
  }
  return 0;
}

int LowerCellDim(LowerCellType type) {
  switch (type) {
    case LowerCellType::kVertex:
      return 0;
    case LowerCellType::kLine:
      return 1;
    case LowerCellType::kTriangle:
    case LowerCellType::kQuad:
      return 2;
  }
  return 0;
}

absl::string_view LowerCellTypeName(LowerCellType type) {
  switch (type) {
    case LowerCellType::kVertex:
      return "VERTEX";
    case LowerCellType::kLine:
      return "LINE2";
    case LowerCellType::kTriangle:
      return "TRI3";
    case LowerCellType::kQuad:
      return "QUAD4";
  }
  return "?";
}

void LowerDimCells::Add(LowerCellType type, const Id* cell_verts, int32_t tag) {
  types.push_back(type);
  verts.insert(verts.end(), cell_verts, cell_verts + VertsPerLowerCell(type));
  offsets.push_back(static_cast<Id>(verts.size()));
  tags.push_back(tag);
}

LowerDimCells RenumberLowerCells(const LowerDimCells& cells, const std::vector<Id>& old2new, Id* dropped) {
  LowerDimCells out;
  Id lost = 0;
  Id v[4];
  for (Id c = 0; c < cells.ncells(); ++c) {
    const int n = VertsPerLowerCell(cells.types[c]);
    bool ok = true;
    for (int i = 0; i < n; ++i) {
      const Id old = cells.verts[cells.offsets[c] + i];
      v[i] = old >= 0 && old < static_cast<Id>(old2new.size()) ? old2new[old] : kNone;
      ok &= v[i] != kNone;
      for (int j = 0; j < i; ++j) ok &= v[j] != v[i];
    }
    if (!ok) {
      ++lost;
      continue;
    }
    out.Add(cells.types[c], v, cells.tags[c]);
  }
  if (dropped) *dropped = lost;
  return out;
}

}  // namespace meshadapt::core
