// SPDX-License-Identifier: Apache-2.0
#include "core/orient.h"

#include <utility>

namespace meshadapt::core {

void FlipCell(Mesh* mesh, Id c) {
  Id* cell = mesh->cell2verts.data() + static_cast<int64_t>(c) * mesh->verts_per_cell();
  std::swap(cell[1], cell[3]);
  if (mesh->cell_type == CellType::kHex8) std::swap(cell[5], cell[7]);
}

void FlipAllCells(Mesh* mesh) {
  for (Id c = 0; c < mesh->ncells(); ++c) FlipCell(mesh, c);
}

}  // namespace meshadapt::core
