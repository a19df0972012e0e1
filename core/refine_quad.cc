// SPDX-License-Identifier: Apache-2.0
// Quad 3-refinement with Schneiders-type node-based templates.
//
// The nodes of the given cells are marked; a cell's marked corners pick its template:
//   none: unchanged;  one corner: 3 quads;  two on an edge: 5 quads;  all four: the full 3 x 3.
// Three marked corners, or two opposite ones, have no template: the cell's other corners are marked too,
// until no cell has such a pattern (the least closed marking, so independent of the order it is reached).
// Conformity comes from the edges: an edge with both ends marked is split in thirds, one with one marked end
// at its midpoint, every template agrees with that, and the split nodes are made once per edge from its two
// end nodes, so both neighbours get the very same nodes. Template nodes are given in sixths of the reference
// square (exact integers: thirds, halves and the 1/6 of the edge template), rotated into the cell's frame and
// placed by its bilinear map.
#include <array>
#include <cstdint>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "core/adjacency.h"
#include "core/csr.h"
#include "core/refine_templates.h"

namespace meshadapt::core {
namespace {

using Pt = std::array<int8_t, 2>;  // (U, V) in sixths of the reference square
using Child = std::array<Pt, 4>;

// Canonical frames: the corner template has corner 0 marked, the edge template corners 0 and 1.
// The edge template's inner nodes sit at 1/6 (not 1/3): every one of its corners then has a scaled
// Jacobian of 0.707 on a square, as good as the corner template (1/3 gives 0.447).
constexpr std::array<Child, 3> kCornerTemplate = {{
    {{{0, 0}, {3, 0}, {3, 3}, {0, 3}}},
    {{{3, 0}, {6, 0}, {6, 6}, {3, 3}}},
    {{{3, 3}, {6, 6}, {0, 6}, {0, 3}}},
}};
constexpr std::array<Child, 5> kEdgeTemplate = {{
    {{{0, 0}, {2, 0}, {2, 1}, {0, 3}}},
    {{{2, 0}, {4, 0}, {4, 1}, {2, 1}}},
    {{{4, 0}, {6, 0}, {6, 3}, {4, 1}}},
    {{{0, 3}, {2, 1}, {4, 1}, {6, 3}}},
    {{{0, 3}, {6, 3}, {6, 6}, {0, 6}}},
}};

// A quarter turn of the reference square taking corner k to corner k + 1.
Pt Rotate(Pt p, int r) {
  for (int i = 0; i < r; ++i) p = {static_cast<int8_t>(6 - p[1]), p[0]};
  return p;
}

// The local edge a boundary point lies on (-1: inside) and its position along it in sixths, from the edge's
// first local vertex. Corners go to the edge they start.
int EdgeOf(Pt p, int* t) {
  if (p[1] == 0 && p[0] < 6) return *t = p[0], 0;
  if (p[0] == 6 && p[1] < 6) return *t = p[1], 1;
  if (p[1] == 6 && p[0] > 0) return *t = 6 - p[0], 2;
  if (p[0] == 0 && p[1] > 0) return *t = 6 - p[1], 3;
  return -1;
}

// The local edge a child edge p-q runs along, or -1 inside the cell.
int8_t FacetOnParent(Pt p, Pt q) {
  if (p[1] == 0 && q[1] == 0) return 0;
  if (p[0] == 6 && q[0] == 6) return 1;
  if (p[1] == 6 && q[1] == 6) return 2;
  if (p[0] == 0 && q[0] == 0) return 3;
  return -1;
}

}  // namespace

absl::StatusOr<TemplateRefinement> RefineQuadCells(const Mesh& mesh, std::span<const Id> cells) {
  if (mesh.cell_type != CellType::kQuad4) {
    return absl::InvalidArgumentError("RefineQuadCells: the mesh is not QUAD4");
  }
  const Id ncells = mesh.ncells(), nverts = mesh.nverts();
  std::vector<uint8_t> listed(ncells, 0);
  for (Id c : cells) {
    if (c < 0 || c >= ncells) {
      return absl::InvalidArgumentError(absl::StrCat("cell ", c, " is out of range [0, ", ncells, ")"));
    }
    if (listed[c]) return absl::InvalidArgumentError(absl::StrCat("cell ", c, " is listed twice"));
    listed[c] = 1;
  }

  // Mark and close: a worklist of cells whose marks changed.
  std::vector<uint8_t> marked(nverts, 0);
  for (Id c : cells)
    for (int k = 0; k < 4; ++k) marked[mesh.cell(c)[k]] = 1;
  const Csr vert2cells = BuildVertexToCells(mesh);
  auto pattern = [&](Id c) {
    int m = 0;
    for (int k = 0; k < 4; ++k) m |= marked[mesh.cell(c)[k]] << k;
    return m;
  };
  auto closed = [](int m) { return m == 0 || m == 15 || m == 1 || m == 2 || m == 4 || m == 8 || m == 3 ||
                                   m == 6 || m == 12 || m == 9; };
  std::vector<Id> work;
  std::vector<uint8_t> queued(ncells, 0);
  for (Id c = 0; c < ncells; ++c) {
    if (pattern(c) != 0) work.push_back(c), queued[c] = 1;
  }
  while (!work.empty()) {
    const Id c = work.back();
    work.pop_back();
    queued[c] = 0;
    if (closed(pattern(c))) continue;
    for (int k = 0; k < 4; ++k) {
      const Id v = mesh.cell(c)[k];
      if (marked[v]) continue;
      marked[v] = 1;
      for (Id n : vert2cells.row(v)) {
        if (!queued[n]) work.push_back(n), queued[n] = 1;
      }
    }
  }

  // Edge splits: 2 nodes (thirds) with both ends marked, 1 (midpoint) with one. Everything is sized up front:
  // on big meshes the regrowth copies cost more than the templates.
  const EdgeTable edges = BuildEdgeTable(mesh);
  int64_t out_cells = 0, inner_nodes = 0;
  for (Id c = 0; c < ncells; ++c) {
    const int p = pattern(c);
    const bool corner = p == 1 || p == 2 || p == 4 || p == 8;
    out_cells += p == 0 ? 1 : p == 15 ? 9 : corner ? 3 : 5;
    inner_nodes += p == 0 ? 0 : p == 15 ? 4 : corner ? 1 : 2;
  }
  int64_t edge_nodes = 0;
  for (Id e = 0; e < edges.nedges(); ++e) edge_nodes += marked[edges.edge2verts[2 * e]] + marked[edges.edge2verts[2 * e + 1]];
  TemplateRefinement out;
  Mesh& m = out.mesh;
  m.cell_type = CellType::kQuad4;
  m.coords.reserve(mesh.coords.size() + 3 * (edge_nodes + inner_nodes));
  m.coords.assign(mesh.coords.begin(), mesh.coords.end());
  out.node_parent.reserve(nverts + edge_nodes + inner_nodes);
  out.node_parent.resize(nverts);
  for (Id v = 0; v < nverts; ++v) out.node_parent[v] = v;
  std::vector<Id> edge_first(edges.nedges(), kNone);
  std::vector<int8_t> edge_splits(edges.nedges(), 0);
  for (Id e = 0; e < edges.nedges(); ++e) {
    const Id lo = edges.edge2verts[2 * e], hi = edges.edge2verts[2 * e + 1];
    const int s = marked[lo] + marked[hi];
    if (s == 0) continue;
    edge_splits[e] = static_cast<int8_t>(s);
    edge_first[e] = m.nverts();
    for (int i = 1; i <= s; ++i) {
      const double t = static_cast<double>(i) / (s + 1);
      for (int d = 0; d < 3; ++d) m.coords.push_back((1 - t) * mesh.coords[3 * lo + d] + t * mesh.coords[3 * hi + d]);
      out.node_parent.push_back(kNone);
    }
  }

  // Unchanged cells first, then each templated cell's children, both in input order.
  m.cell2verts.reserve(4 * out_cells);
  m.cell_blocks.reserve(out_cells);
  out.cell_parent.reserve(out_cells);
  out.facet_on_parent.reserve(4 * out_cells);
  std::vector<Id> templated;
  for (Id c = 0; c < ncells; ++c) {
    if (pattern(c) == 0) {
      m.cell2verts.insert(m.cell2verts.end(), mesh.cell(c), mesh.cell(c) + 4);
      m.cell_blocks.push_back(mesh.cell_blocks[c]);
      out.cell_parent.push_back(c);
      out.facet_on_parent.insert(out.facet_on_parent.end(), {0, 1, 2, 3});
    } else {
      templated.push_back(c);
    }
  }
  std::array<Child, 9> full;
  for (int j = 0; j < 3; ++j)
    for (int i = 0; i < 3; ++i) {
      const auto u = static_cast<int8_t>(2 * i), v = static_cast<int8_t>(2 * j);
      full[3 * j + i] = {{{u, v}, {static_cast<int8_t>(u + 2), v}, {static_cast<int8_t>(u + 2), static_cast<int8_t>(v + 2)},
                          {u, static_cast<int8_t>(v + 2)}}};
    }
  std::array<std::array<Id, 7>, 7> inner;
  for (Id c : templated) {
    const int p = pattern(c);
    std::span<const Child> children;
    int rot = 0;
    if (p == 15) {
      children = full;
      ++out.cells_refined;
    } else {
      const bool corner = p == 1 || p == 2 || p == 4 || p == 8;
      children = corner ? std::span<const Child>(kCornerTemplate) : std::span<const Child>(kEdgeTemplate);
      // The rotation taking the canonical marked corner (0) / edge (0-1) to this cell's.
      while (!((p >> rot) & 1) || (!corner && !((p >> ((rot + 1) % 4)) & 1))) ++rot;
      ++out.cells_templated;
    }
    const Id* cv = mesh.cell(c);
    for (auto& row : inner) row.fill(kNone);
    auto node = [&](Pt q) -> absl::StatusOr<Id> {
      int t = 0;
      const int le = EdgeOf(q, &t);
      if (le < 0) {
        Id& id = inner[q[0]][q[1]];
        if (id == kNone) {
          id = m.nverts();
          const double u = q[0] / 6.0, v = q[1] / 6.0;
          const double w[4] = {(1 - u) * (1 - v), u * (1 - v), u * v, (1 - u) * v};
          for (int d = 0; d < 3; ++d) {
            double x = 0;
            for (int k = 0; k < 4; ++k) x += w[k] * mesh.coords[3 * cv[k] + d];
            m.coords.push_back(x);
          }
          out.node_parent.push_back(kNone);
        }
        return id;
      }
      if (t == 0) return cv[le];
      const Id e = edges.cell_edge2edge[4 * c + le];
      const int tg = cv[le] == edges.edge2verts[2 * e] ? t : 6 - t;
      const int s = edge_splits[e];
      if (s == 1 && tg == 3) return edge_first[e];
      if (s == 2 && (tg == 2 || tg == 4)) return edge_first[e] + (tg == 4);
      return absl::InternalError(absl::StrCat("quad template of cell ", c, " does not match the split of its edge ",
                                              le, " (", s, " nodes)"));
    };
    for (const Child& child : children) {
      std::array<Pt, 4> q;
      for (int k = 0; k < 4; ++k) q[k] = Rotate(child[k], rot);
      for (int k = 0; k < 4; ++k) {
        absl::StatusOr<Id> id = node(q[k]);
        if (!id.ok()) return id.status();
        m.cell2verts.push_back(*id);
      }
      for (int k = 0; k < 4; ++k) out.facet_on_parent.push_back(FacetOnParent(q[k], q[(k + 1) % 4]));
      m.cell_blocks.push_back(mesh.cell_blocks[c]);
      out.cell_parent.push_back(c);
    }
  }
  return out;
}

}  // namespace meshadapt::core
