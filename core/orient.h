// SPDX-License-Identifier: Apache-2.0
// Renumbering a cell's vertices to flip its orientation (clockwise quad -> counter-clockwise, left-handed
// hex -> right-handed) while keeping it the same cell.
#ifndef MESHADAPT_CORE_ORIENT_H_
#define MESHADAPT_CORE_ORIENT_H_

#include "core/ids.h"
#include "core/mesh.h"

namespace meshadapt::core {

// QUAD4 0 1 2 3 -> 0 3 2 1; HEX8 0..7 -> 0 3 2 1 4 7 6 5 (both faces reversed, vertex 0 kept).
void FlipCell(Mesh* mesh, Id c);
void FlipAllCells(Mesh* mesh);

}  // namespace meshadapt::core

#endif  // MESHADAPT_CORE_ORIENT_H_
