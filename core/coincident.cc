// SPDX-License-Identifier: Apache-2.0
#include "core/coincident.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <tuple>

namespace meshadapt::core {

CoincidentNodes FindCoincidentNodes(const Mesh& mesh) {
  CoincidentNodes out;
  const Id n = mesh.nverts();
  if (n < 2) return out;
  double lo[3], hi[3];
  for (int d = 0; d < 3; ++d) {
    lo[d] = std::numeric_limits<double>::infinity();
    hi[d] = -std::numeric_limits<double>::infinity();
  }
  for (Id v = 0; v < n; ++v) {
    for (int d = 0; d < 3; ++d) {
      lo[d] = std::min(lo[d], mesh.coords[3 * v + d]);
      hi[d] = std::max(hi[d], mesh.coords[3 * v + d]);
    }
  }
  const double diag = std::sqrt((hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1]) * (hi[1] - lo[1]) +
                                (hi[2] - lo[2]) * (hi[2] - lo[2]));
  if (!std::isfinite(diag)) return out;  // NaN / Inf coordinates: Validate refuses them on its own
  // All nodes at one point (diag 0) are all coincident: any positive spacing puts them on one grid point.
  const double spacing = diag > 0 ? kCoincidentTolerance * diag : 1.0;
  struct Key {
    int64_t q[3];
    Id v;
  };
  std::vector<Key> keys(static_cast<size_t>(n));
  for (Id v = 0; v < n; ++v) {
    Key& k = keys[static_cast<size_t>(v)];
    // Offsets from the box corner are at most 1e10 spacings: they fit an int64 exactly.
    for (int d = 0; d < 3; ++d) k.q[d] = std::llround((mesh.coords[3 * v + d] - lo[d]) / spacing);
    k.v = v;
  }
  std::sort(keys.begin(), keys.end(), [](const Key& a, const Key& b) {
    return std::tie(a.q[0], a.q[1], a.q[2], a.v) < std::tie(b.q[0], b.q[1], b.q[2], b.v);
  });
  const auto same = [](const Key& a, const Key& b) { return a.q[0] == b.q[0] && a.q[1] == b.q[1] && a.q[2] == b.q[2]; };
  for (size_t i = 0; i < keys.size();) {
    size_t j = i + 1;
    while (j < keys.size() && same(keys[i], keys[j])) ++j;
    if (j - i > 1) {
      if (out.vert_is_coincident.empty()) out.vert_is_coincident.assign(static_cast<size_t>(n), 0);
      out.pairs += static_cast<int64_t>(j - i - 1);
      out.nodes += static_cast<int64_t>(j - i);
      for (size_t t = i; t < j; ++t) out.vert_is_coincident[static_cast<size_t>(keys[t].v)] = 1;
      // Within a group ids ascend: its first two are the group's lowest pair.
      const std::array<Id, 2> pair = {keys[i].v, keys[i + 1].v};
      if (out.first[0] == kNone || pair < out.first) out.first = pair;
    }
    i = j;
  }
  return out;
}

std::vector<uint8_t> CellsNearSeam(const Mesh& mesh, const CoincidentNodes& coincident) {
  std::vector<uint8_t> near(static_cast<size_t>(mesh.ncells()), 0);
  if (coincident.pairs == 0) return near;
  const int k = mesh.verts_per_cell();
  // Nodes of the seam cells, then every cell using one of them.
  std::vector<uint8_t> seam_cell_vert(static_cast<size_t>(mesh.nverts()), 0);
  for (Id c = 0; c < mesh.ncells(); ++c) {
    const Id* cell = mesh.cell(c);
    bool at_seam = false;
    for (int i = 0; i < k; ++i) at_seam |= coincident.vert_is_coincident[static_cast<size_t>(cell[i])] != 0;
    if (!at_seam) continue;
    for (int i = 0; i < k; ++i) seam_cell_vert[static_cast<size_t>(cell[i])] = 1;
  }
  for (Id c = 0; c < mesh.ncells(); ++c) {
    const Id* cell = mesh.cell(c);
    for (int i = 0; i < k; ++i) near[static_cast<size_t>(c)] |= seam_cell_vert[static_cast<size_t>(cell[i])];
  }
  return near;
}

}  // namespace meshadapt::core
