// SPDX-License-Identifier: Apache-2.0
#include "core/quad_method_choice.h"

#include <algorithm>
#include <utility>

namespace meshadapt::core {

RegionIrregularity MeasureRegionIrregularity(const Mesh& mesh, const std::vector<CellRole>& roles) {
  const Id ncells = mesh.ncells();
  std::vector<int32_t> vert2ncells(mesh.nverts(), 0), vert2ninside(mesh.nverts(), 0);
  // (node, neighbour along an edge of a non-outside cell): an interior node sees each neighbour twice.
  std::vector<std::pair<Id, Id>> vert_nbr;
  for (Id c = 0; c < ncells; ++c) {
    const Id* cv = mesh.cell(c);
    const bool inside = roles[c] != CellRole::kOutside;
    for (int i = 0; i < 4; ++i) {
      ++vert2ncells[cv[i]];
      if (!inside) continue;
      ++vert2ninside[cv[i]];
      vert_nbr.emplace_back(cv[i], cv[(i + 1) % 4]);
      vert_nbr.emplace_back(cv[i], cv[(i + 3) % 4]);
    }
  }
  std::sort(vert_nbr.begin(), vert_nbr.end());
  RegionIrregularity out;
  for (size_t i = 0; i < vert_nbr.size();) {
    const Id v = vert_nbr[i].first;
    bool interior = vert2ncells[v] == vert2ninside[v];
    for (; i < vert_nbr.size() && vert_nbr[i].first == v;) {
      size_t j = i;
      while (j < vert_nbr.size() && vert_nbr[j] == vert_nbr[i]) ++j;
      interior &= j - i == 2;
      i = j;
    }
    if (!interior) continue;
    ++out.interior_nodes;
    if (vert2ncells[v] != 4) ++out.irregular_nodes;
  }
  return out;
}

}  // namespace meshadapt::core
