// SPDX-License-Identifier: Apache-2.0
// Structured grids built in code (the load generator's --generate; anything needing a mesh without a file).
#ifndef MESHADAPT_CORE_GRID_H_
#define MESHADAPT_CORE_GRID_H_

#include "absl/status/statusor.h"
#include "core/mesh.h"

namespace meshadapt::core {

// nx * ny unit quads on [0, nx] x [0, ny], counter-clockwise, all block 1. Vertex (i, j) is
// i + (nx + 1) * j; cell (i, j) is i + nx * j. INVALID_ARGUMENT if a count is < 1 or the mesh would pass
// 32-bit ids.
absl::StatusOr<Mesh> StructuredQuadGrid(int64_t nx, int64_t ny);

// nx * ny * nz unit hexes on [0, nx] x [0, ny] x [0, nz], right-handed, all block 1. Vertex (i, j, k) is
// i + (nx + 1) * (j + (ny + 1) * k); cell (i, j, k) is i + nx * (j + ny * k).
absl::StatusOr<Mesh> StructuredHexGrid(int64_t nx, int64_t ny, int64_t nz);

}  // namespace meshadapt::core

#endif  // MESHADAPT_CORE_GRID_H_
