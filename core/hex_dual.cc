// SPDX-License-Identifier: Apache-2.0
#include "core/hex_dual.h"

#include <algorithm>
#include <deque>

#include "absl/container/flat_hash_map.h"
#include "absl/container/flat_hash_set.h"
#include "core/reference_cell.h"

namespace meshadapt::core {
namespace {

// Union-find over nodes with the parity of each node relative to its root (0: same side, 1: other side).
class ParityUnionFind {
 public:
  std::pair<Id, int> Find(Id v) {
    parent_.try_emplace(v, std::make_pair(v, 0));
    // Iterative, with path compression: sheets can be long.
    Id root = v;
    int parity = 0;
    while (parent_[root].first != root) {
      parity ^= parent_[root].second;
      root = parent_[root].first;
    }
    Id cur = v;
    int to_root = parity;
    while (cur != root) {
      auto& slot = parent_[cur];
      const Id next = slot.first;
      const int next_parity = to_root ^ slot.second;
      slot = {root, to_root};
      cur = next;
      to_root = next_parity;
    }
    return {root, parity};
  }
  // Requires parity(a) ^ parity(b) == diff; false on a contradiction.
  bool Join(Id a, Id b, int diff) {
    auto [ra, pa] = Find(a);
    auto [rb, pb] = Find(b);
    if (ra == rb) return (pa ^ pb) == diff;
    parent_[rb] = {ra, pa ^ pb ^ diff};
    return true;
  }

 private:
  absl::flat_hash_map<Id, std::pair<Id, int>> parent_;
};

}  // namespace

Csr BuildEdgeToCellEdges(const Mesh& mesh, const EdgeTable& edges) {
  (void)mesh;
  return InvertMap(edges.cell_edge2edge, edges.nedges());
}

Sheet TraceSheet(const Mesh& mesh, const std::vector<Id>& facet2opp, const EdgeTable& edges, const Csr& edge2cell_edges,
                 Id cell, int edge) {
  Sheet sheet;
  absl::flat_hash_map<Id, int8_t> cell2class;
  absl::flat_hash_set<Id> seen_edges;
  std::deque<Id> queue;
  const Id start = edges.cell_edge2edge[12 * static_cast<int64_t>(cell) + edge];
  queue.push_back(start);
  seen_edges.insert(start);
  while (!queue.empty()) {
    const Id e = queue.front();
    queue.pop_front();
    sheet.dual_edges.push_back(e);
    for (Id ce : edge2cell_edges.row(e)) {
      const Id c = ce / 12;
      const int8_t k = kHexEdgeClass[ce % 12];
      auto [it, inserted] = cell2class.try_emplace(c, k);
      if (!inserted) {
        if (it->second != k) sheet.self_intersecting = true;
        continue;
      }
      sheet.cells.push_back({c, k});
      for (int8_t le : kHexClassEdges[k]) {
        const Id e2 = edges.cell_edge2edge[12 * static_cast<int64_t>(c) + le];
        if (seen_edges.insert(e2).second) queue.push_back(e2);
      }
    }
  }
  std::sort(sheet.dual_edges.begin(), sheet.dual_edges.end());
  // Sides: the nodes of a sheet hex's two class faces are on its two sides; a node that has to be on both
  // (through any chain of hexes) makes the sheet self-touching.
  ParityUnionFind sides;
  sheet.closed = true;
  for (const SheetCell& sc : sheet.cells) {
    const Id* v = mesh.cell(sc.cell);
    const auto& f0 = Hex8::kFacet2Verts[kHexClassFaces[sc.edge_class][0]];
    const auto& f1 = Hex8::kFacet2Verts[kHexClassFaces[sc.edge_class][1]];
    for (int i = 0; i < 4; ++i) {
      bool ok = sides.Join(v[f0[0]], v[f0[i]], 0) && sides.Join(v[f1[0]], v[f1[i]], 0);
      ok = ok && sides.Join(v[f0[0]], v[f1[0]], 1);
      if (!ok) sheet.self_touching = true;
    }
    for (int lf = 0; lf < 6; ++lf) {
      if (lf == kHexClassFaces[sc.edge_class][0] || lf == kHexClassFaces[sc.edge_class][1]) continue;
      if (facet2opp[6 * static_cast<int64_t>(sc.cell) + lf] == kNone) sheet.closed = false;
    }
  }
  return sheet;
}

Column TraceColumn(const Mesh& mesh, const std::vector<Id>& facet2opp, Id cell, int face) {
  (void)mesh;
  Column column;
  absl::flat_hash_map<Id, uint8_t> seen;  // cell -> bit mask of face pairs crossed (0: z, 1: y, 2: x)
  auto pair_bit = [](int f) { return static_cast<uint8_t>(1 << (f <= 1 ? 0 : (f == 2 || f == 4) ? 1 : 2)); };
  auto walk = [&](Id from, int exit, std::vector<ColumnStep>* steps, bool* closed) {
    while (true) {
      const Id g = facet2opp[6 * static_cast<int64_t>(from) + exit];
      if (g == kNone) return;
      const Id next = g / 6;
      const int8_t entry = static_cast<int8_t>(g % 6);
      if (next == cell && pair_bit(entry) == pair_bit(face)) {
        *closed = true;
        return;
      }
      uint8_t& mask = seen[next];
      if (mask & pair_bit(entry)) return;
      if (mask) column.self_intersecting = true;
      mask |= pair_bit(entry);
      steps->push_back({next, entry});
      from = next;
      exit = kHexOppositeFace[entry];
    }
  };
  seen[cell] = pair_bit(face);
  column.steps.push_back({cell, static_cast<int8_t>(face)});
  walk(cell, kHexOppositeFace[face], &column.steps, &column.closed);
  if (!column.closed) {
    std::vector<ColumnStep> back;
    bool unused = false;
    walk(cell, face, &back, &unused);
    std::vector<ColumnStep> steps;
    for (size_t i = back.size(); i-- > 0;) {
      steps.push_back({back[i].cell, kHexOppositeFace[back[i].entry]});
    }
    steps.insert(steps.end(), column.steps.begin(), column.steps.end());
    column.steps = std::move(steps);
  }
  return column;
}

}  // namespace meshadapt::core
