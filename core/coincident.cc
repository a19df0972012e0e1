// SPDX-License-Identifier: Apache-2.0
#include "core/coincident.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <tuple>
#include <utility>

#include "absl/strings/str_format.h"
#include "core/parallel.h"

namespace meshadapt::core {

CoincidentNodes FindCoincidentNodes(const Mesh& mesh, int threads) {
  CoincidentNodes out;
  const Id n = mesh.nverts();
  if (n < 2) return out;
  // Bounds per chunk, merged in chunk order (min and max are exact: any order gives the same).
  std::vector<std::array<double, 6>> chunk_box(NumChunks(n));
  ParallelForChunks(n, threads, [&](int64_t chunk, int64_t begin, int64_t end) {
    std::array<double, 6>& b = chunk_box[chunk];
    for (int d = 0; d < 3; ++d) {
      b[d] = std::numeric_limits<double>::infinity();
      b[3 + d] = -std::numeric_limits<double>::infinity();
    }
    for (int64_t v = begin; v < end; ++v) {
      for (int d = 0; d < 3; ++d) {
        b[d] = std::min(b[d], mesh.coords[3 * v + d]);
        b[3 + d] = std::max(b[3 + d], mesh.coords[3 * v + d]);
      }
    }
  });
  double lo[3], hi[3];
  for (int d = 0; d < 3; ++d) {
    lo[d] = std::numeric_limits<double>::infinity();
    hi[d] = -std::numeric_limits<double>::infinity();
    for (const std::array<double, 6>& b : chunk_box) {
      lo[d] = std::min(lo[d], b[d]);
      hi[d] = std::max(hi[d], b[3 + d]);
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
  const auto quantize = [&](Id v) {
    Key k;
    // Offsets from the box corner are at most 1e10 spacings: they fit an int64 exactly.
    for (int d = 0; d < 3; ++d) k.q[d] = std::llround((mesh.coords[3 * v + d] - lo[d]) / spacing);
    k.v = v;
    return k;
  };
  // Sorted first on one 64-bit mix of the rounded point (the grid's few distinct x values would make a
  // lexicographic sort compare all three), then runs of equal mix are split by the exact point. What is
  // reported (counts, flags, the lowest pair) does not depend on the order the points sort in.
  const auto mix = [](const Key& k) {
    uint64_t h = 0;
    for (int d = 0; d < 3; ++d) {
      h ^= static_cast<uint64_t>(k.q[d]) + 0x9e3779b97f4a7c15ull + (h << 6) + (h >> 2);
      h *= 0xff51afd7ed558ccdull;
    }
    return h ^ (h >> 33);
  };
  std::vector<std::pair<uint64_t, Id>> order(static_cast<size_t>(n));
  ParallelFor(n, threads, [&](int64_t v) {
    order[static_cast<size_t>(v)] = {mix(quantize(static_cast<Id>(v))), static_cast<Id>(v)};
  });
  ParallelSort(&order, threads);  // distinct elements: one sorted order, however it is found
  const auto same = [](const Key& a, const Key& b) { return a.q[0] == b.q[0] && a.q[1] == b.q[1] && a.q[2] == b.q[2]; };
  std::vector<Key> run;
  for (size_t i = 0; i < order.size();) {
    size_t j = i + 1;
    while (j < order.size() && order[j].first == order[i].first) ++j;
    if (j - i > 1) {
      run.clear();
      for (size_t t = i; t < j; ++t) run.push_back(quantize(order[t].second));
      std::sort(run.begin(), run.end(), [](const Key& a, const Key& b) {
        return std::tie(a.q[0], a.q[1], a.q[2], a.v) < std::tie(b.q[0], b.q[1], b.q[2], b.v);
      });
      for (size_t g = 0; g < run.size();) {
        size_t h = g + 1;
        while (h < run.size() && same(run[g], run[h])) ++h;
        if (h - g > 1) {
          if (out.vert_is_coincident.empty()) out.vert_is_coincident.assign(static_cast<size_t>(n), 0);
          out.pairs += static_cast<int64_t>(h - g - 1);
          out.nodes += static_cast<int64_t>(h - g);
          for (size_t t = g; t < h; ++t) out.vert_is_coincident[static_cast<size_t>(run[t].v)] = 1;
          // Within a group ids ascend: its first two are the group's lowest pair.
          const std::array<Id, 2> pair = {run[g].v, run[g + 1].v};
          if (out.first[0] == kNone || pair < out.first) out.first = pair;
        }
        g = h;
      }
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

std::string SeamNote(const CoincidentNodes& coincident, int64_t left_out) {
  return absl::StrFormat(
      "%d pair(s) of coincident nodes form a seam (first: nodes %d and %d); it is kept matched on both sides: "
      "%d region cell(s) at it were left unchanged",
      coincident.pairs, coincident.first[0], coincident.first[1], left_out);
}

}  // namespace meshadapt::core
