// SPDX-License-Identifier: Apache-2.0
#include "core/submesh.h"

#include "core/parallel.h"

namespace meshadapt::core {

Submesh ExtractNeighbourhood(const Mesh& mesh, const std::vector<uint8_t>& cell_is_seed, int threads) {
  const int k = mesh.verts_per_cell();
  std::vector<uint8_t> seed_node(mesh.nverts(), 0);
  for (Id c = 0; c < mesh.ncells(); ++c) {
    if (!cell_is_seed[c]) continue;
    for (int i = 0; i < k; ++i) seed_node[mesh.cell(c)[i]] = 1;
  }
  Submesh sub;
  // Per cell 1: in the submesh (uses a seed node); 2: outside it but using one of its nodes (set below).
  std::vector<uint8_t> in_sub(mesh.ncells(), 0);
  ParallelFor(mesh.ncells(), threads, [&](int64_t c) {
    bool touch = false;
    for (int i = 0; i < k; ++i) touch |= seed_node[mesh.cell(static_cast<Id>(c))[i]] != 0;
    in_sub[c] = touch;
  });
  std::vector<Id> full2sub(mesh.nverts(), kNone);
  for (Id c = 0; c < mesh.ncells(); ++c) {
    if (!in_sub[c]) continue;
    sub.sub2full_cell.push_back(c);
    for (int i = 0; i < k; ++i) full2sub[mesh.cell(c)[i]] = 0;
  }
  sub.mesh.cell_type = mesh.cell_type;
  for (Id v = 0; v < mesh.nverts(); ++v) {
    if (full2sub[v] == kNone) continue;
    full2sub[v] = static_cast<Id>(sub.sub2full_vert.size());
    sub.sub2full_vert.push_back(v);
    sub.mesh.coords.insert(sub.mesh.coords.end(), mesh.coords.begin() + 3 * static_cast<int64_t>(v),
                           mesh.coords.begin() + 3 * static_cast<int64_t>(v) + 3);
  }
  sub.vert_is_cut.assign(sub.sub2full_vert.size(), 0);
  ParallelFor(mesh.ncells(), threads, [&](int64_t c) {
    if (in_sub[c]) return;
    bool touch = false;
    for (int i = 0; i < k; ++i) touch |= full2sub[mesh.cell(static_cast<Id>(c))[i]] != kNone;
    if (touch) in_sub[c] = 2;
  });
  sub.mesh.cell2verts.reserve(static_cast<size_t>(k) * sub.sub2full_cell.size());
  sub.mesh.cell_blocks.reserve(sub.sub2full_cell.size());
  for (Id c = 0; c < mesh.ncells(); ++c) {
    if (in_sub[c] == 0) continue;
    if (in_sub[c] == 1) {
      for (int i = 0; i < k; ++i) sub.mesh.cell2verts.push_back(full2sub[mesh.cell(c)[i]]);
      sub.mesh.cell_blocks.push_back(mesh.cell_blocks[c]);
      continue;
    }
    for (int i = 0; i < k; ++i) {
      const Id s = full2sub[mesh.cell(c)[i]];
      if (s != kNone) sub.vert_is_cut[s] = 1;
    }
  }
  return sub;
}

}  // namespace meshadapt::core
