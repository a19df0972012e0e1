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

}  // namespace meshadapt::core
