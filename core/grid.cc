// SPDX-License-Identifier: Apache-2.0
#include "core/grid.h"

#include <initializer_list>

#include "absl/strings/str_cat.h"

namespace meshadapt::core {
namespace {

// In doubles, so absurd counts cannot overflow before they are refused.
absl::Status CheckCounts(std::initializer_list<int64_t> counts) {
  double nverts = 1;
  for (int64_t n : counts) {
    if (n < 1) return absl::InvalidArgumentError("grid counts must be at least 1");
    nverts *= static_cast<double>(n) + 1;
  }
  if (nverts > static_cast<double>(kMaxId)) {
    return absl::InvalidArgumentError(absl::StrCat("a grid of ", nverts, " nodes is over the 32-bit id limit"));
  }
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<Mesh> StructuredQuadGrid(int64_t nx, int64_t ny) {
  if (absl::Status s = CheckCounts({nx, ny}); !s.ok()) return s;
  Mesh m;
  m.cell_type = CellType::kQuad4;
  m.coords.reserve(3 * (nx + 1) * (ny + 1));
  for (int64_t j = 0; j <= ny; ++j) {
    for (int64_t i = 0; i <= nx; ++i) {
      m.coords.insert(m.coords.end(), {static_cast<double>(i), static_cast<double>(j), 0.0});
    }
  }
  auto v = [nx](int64_t i, int64_t j) { return static_cast<Id>(i + (nx + 1) * j); };
  m.cell2verts.reserve(4 * nx * ny);
  for (int64_t j = 0; j < ny; ++j) {
    for (int64_t i = 0; i < nx; ++i) {
      m.cell2verts.insert(m.cell2verts.end(), {v(i, j), v(i + 1, j), v(i + 1, j + 1), v(i, j + 1)});
    }
  }
  m.cell_blocks.assign(static_cast<size_t>(nx * ny), 1);
  return m;
}

absl::StatusOr<Mesh> StructuredHexGrid(int64_t nx, int64_t ny, int64_t nz) {
  if (absl::Status s = CheckCounts({nx, ny, nz}); !s.ok()) {
    return s;
  }
  Mesh m;
  m.cell_type = CellType::kHex8;
  m.coords.reserve(3 * (nx + 1) * (ny + 1) * (nz + 1));
  for (int64_t k = 0; k <= nz; ++k) {
    for (int64_t j = 0; j <= ny; ++j) {
      for (int64_t i = 0; i <= nx; ++i) {
        m.coords.insert(m.coords.end(), {static_cast<double>(i), static_cast<double>(j), static_cast<double>(k)});
      }
    }
  }
  auto v = [nx, ny](int64_t i, int64_t j, int64_t k) { return static_cast<Id>(i + (nx + 1) * (j + (ny + 1) * k)); };
  m.cell2verts.reserve(8 * nx * ny * nz);
  for (int64_t k = 0; k < nz; ++k) {
    for (int64_t j = 0; j < ny; ++j) {
      for (int64_t i = 0; i < nx; ++i) {
        m.cell2verts.insert(m.cell2verts.end(),
                            {v(i, j, k), v(i + 1, j, k), v(i + 1, j + 1, k), v(i, j + 1, k), v(i, j, k + 1),
                             v(i + 1, j, k + 1), v(i + 1, j + 1, k + 1), v(i, j + 1, k + 1)});
      }
    }
  }
  m.cell_blocks.assign(static_cast<size_t>(nx * ny * nz), 1);
  return m;
}

}  // namespace meshadapt::core
