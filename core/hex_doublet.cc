// SPDX-License-Identifier: Apache-2.0
#include "core/hex_doublet.h"

#include <algorithm>

#include "absl/status/statusor.h"
#include "core/adjacency.h"
#include "core/pillow.h"
#include "core/region.h"

namespace meshadapt::core {

std::vector<HexDoublet> FindHexDoublets(const Mesh& mesh, const std::vector<Id>& facet2opp) {
  std::vector<HexDoublet> out;
  for (Id a = 0; a < mesh.ncells(); ++a) {
    Id nb[6];
    for (int f = 0; f < 6; ++f) {
      const Id g = facet2opp[6 * static_cast<int64_t>(a) + f];
      nb[f] = g == kNone ? kNone : g / 6;
    }
    std::sort(nb, nb + 6);
    for (int i = 0; i < 6;) {
      int j = i;
      while (j < 6 && nb[j] == nb[i]) ++j;
      if (nb[i] != kNone && nb[i] > a && j - i >= 2) out.push_back({a, nb[i], j - i});
      i = j;
    }
  }
  return out;
}

int64_t PillowHexDoublets(PassResult* r, const BoundaryModel* boundary) {
  Mesh& mesh = r->mesh;
  const absl::StatusOr<std::vector<Id>> adj = BuildFacetAdjacency(mesh);
  if (!adj.ok()) return 0;
  const std::vector<HexDoublet> doublets = FindHexDoublets(mesh, *adj);
  if (doublets.empty()) return 0;
  // The shrink set: of each doublet, the hex the pass changed (a pillow or region hex; the other is most
  // often a cell of the first outside layer, whose locked nodes must stay).
  std::vector<uint8_t> in_set(mesh.ncells(), 0);
  for (const HexDoublet& d : doublets) {
    const bool b_changed = r->cell_roles[d.b] != CellRole::kOutside;
    in_set[b_changed || r->cell_roles[d.a] == CellRole::kOutside ? d.b : d.a] = 1;
  }
  // The set must form one fan around each node for a conforming pillow; shaping only drops cells.
  std::vector<Id> facet2opp = *adj;
  ShapeRegion(mesh, facet2opp, 0.0, &in_set);
  if (std::find(in_set.begin(), in_set.end(), 1) == in_set.end()) return 0;
  Pillowed p = PillowCells(mesh, facet2opp, in_set, boundary);
  // The transaction: the pillowed mesh must be conforming and leave no doublet among the ones pillowed.
  const absl::StatusOr<std::vector<Id>> padj = BuildFacetAdjacency(p.mesh);
  if (!padj.ok()) return 0;
  const Id old_cells = mesh.ncells();
  const std::vector<HexDoublet> left = FindHexDoublets(p.mesh, *padj);
  int64_t fixed = 0;
  for (const HexDoublet& d : doublets) {
    bool still = false;
    for (const HexDoublet& e : left) still |= e.a == d.a && e.b == d.b;
    fixed += (in_set[d.a] || in_set[d.b]) && !still;
  }
  if (fixed == 0) return 0;
  for (const HexDoublet& d : doublets) {
    for (Id c : {d.a, d.b}) r->doublet_nodes.insert(r->doublet_nodes.end(), mesh.cell(c), mesh.cell(c) + 8);
  }
  mesh = std::move(p.mesh);
  for (Id c = 0; c < old_cells; ++c) {
    if (in_set[c]) r->cell_roles[c] = CellRole::kTransition;
  }
  for (Id f : p.pillow2facet) {
    r->cell_roles.push_back(CellRole::kTransition);
    const Id from = r->cell2input[f / 6];
    r->cell2input.push_back(from);
  }
  // Copies are new nodes: free, and no input node of their own.
  r->vert_locked.resize(mesh.nverts(), 0);
  r->vert2input.resize(mesh.nverts(), kNone);
  return fixed;
}

}  // namespace meshadapt::core
