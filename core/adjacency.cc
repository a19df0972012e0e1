// SPDX-License-Identifier: Apache-2.0
#include "core/adjacency.h"

#include <algorithm>
#include <array>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "core/reference_cell.h"

namespace meshadapt::core {
namespace {

template <typename Cell>
void CellFacetVerts(const Id* cell, int lf, Id* out) {
  for (int i = 0; i < Cell::kFacetVerts; ++i) out[i] = cell[Cell::kFacet2Verts[lf][i]];
}

// Counting sort of items by their row (a vertex id): row r's items in increasing item order.
// item2row is computed by `row_of(item)` twice rather than stored, which keeps scratch memory to the
// offsets and the sorted items.
template <typename RowOf>
void BucketByRow(int64_t nitems, Id nrows, RowOf row_of, std::vector<Id>* offsets, std::vector<Id>* items) {
  offsets->assign(static_cast<size_t>(nrows) + 1, 0);
  for (int64_t i = 0; i < nitems; ++i) ++(*offsets)[row_of(i) + 1];
  for (Id r = 0; r < nrows; ++r) (*offsets)[r + 1] += (*offsets)[r];
  items->resize(static_cast<size_t>(nitems));
  // Walking backwards and decrementing row ends fills each row in increasing order without a second
  // cursor array; afterwards offsets[r + 1] holds row r's start, so shift down by one.
  for (int64_t i = nitems - 1; i >= 0; --i) (*items)[--(*offsets)[row_of(i) + 1]] = static_cast<Id>(i);
  for (Id r = 0; r < nrows; ++r) (*offsets)[r] = (*offsets)[r + 1];
  (*offsets)[nrows] = static_cast<Id>(nitems);
}

std::string FacetText(const Id* verts, int n) {
  return absl::StrCat("(nodes ", absl::StrJoin(verts, verts + n, " "), ")");
}

template <typename Cell>
absl::StatusOr<std::vector<Id>> MatchFacets(const Mesh& mesh) {
  constexpr int kF = Cell::kFacets;
  constexpr int kFV = Cell::kFacetVerts;
  constexpr int kK = Cell::kVerts;
  const Id* c2v = mesh.cell2verts.data();
  const int64_t nfacets = static_cast<int64_t>(mesh.ncells()) * kF;

  auto min_vert = [c2v](int64_t f) {
    const Id* cell = c2v + (f / kF) * kK;
    const auto& lv = Cell::kFacet2Verts[f % kF];
    Id m = cell[lv[0]];
    for (int i = 1; i < kFV; ++i) m = std::min(m, cell[lv[i]]);
    return m;
  };
  std::vector<Id> offsets, bucket2facets;
  BucketByRow(nfacets, mesh.nverts(), min_vert, &offsets, &bucket2facets);

  std::vector<Id> facet2opp(static_cast<size_t>(nfacets), kNone);
  using Key = std::array<Id, kFV>;
  std::vector<Key> keys;
  std::vector<uint8_t> matched;
  for (Id v = 0; v < mesh.nverts(); ++v) {
    const Id begin = offsets[v], end = offsets[v + 1];
    const Id k = end - begin;
    if (k < 2) continue;
    keys.resize(k);
    matched.assign(k, 0);
    for (Id i = 0; i < k; ++i) {
      const Id f = bucket2facets[begin + i];
      CellFacetVerts<Cell>(c2v + static_cast<int64_t>(f / kF) * kK, f % kF, keys[i].data());
      std::sort(keys[i].begin(), keys[i].end());
    }
    for (Id i = 0; i < k; ++i) {
      if (matched[i]) continue;
      Id partner = kNone;
      for (Id j = i + 1; j < k; ++j) {
        if (matched[j] || keys[j] != keys[i]) continue;
        if (partner != kNone) {
          std::vector<Id> cells;
          for (Id l = i; l < k; ++l) {
            if (keys[l] == keys[i]) cells.push_back(bucket2facets[begin + l] / kF);
          }
          return absl::InvalidArgumentError(
              absl::StrCat("non-manifold: facet ", FacetText(keys[i].data(), kFV), " is shared by ", cells.size(),
                           " cells (", absl::StrJoin(cells, ", "), "); at most two cells may share a facet"));
        }
        partner = j;
      }
      if (partner == kNone) continue;
      matched[i] = matched[partner] = 1;
      const Id f = bucket2facets[begin + i], g = bucket2facets[begin + partner];
      Id a[kFV], b[kFV];
      CellFacetVerts<Cell>(c2v + static_cast<int64_t>(f / kF) * kK, f % kF, a);
      CellFacetVerts<Cell>(c2v + static_cast<int64_t>(g / kF) * kK, g % kF, b);
      // Opposite orientation: b traverses a backwards, so in b the vertex before a[0] is a[1]. For an edge
      // "before" and "after" coincide, so a[0] must also come second in b.
      int at = 0;
      while (b[at] != a[0]) ++at;
      if (b[(at + kFV - 1) % kFV] != a[1] || (kFV == 2 && at != 1)) {
        return absl::InvalidArgumentError(
            absl::StrCat("inconsistent orientation: cells ", f / kF, " and ", g / kF, " list their shared facet ",
                         FacetText(a, kFV), " in the same order; neighbours must traverse it in opposite directions"));
      }
      facet2opp[f] = g;
      facet2opp[g] = f;
    }
  }
  return facet2opp;
}

template <typename Cell>
EdgeTable BuildEdges(const Mesh& mesh) {
  constexpr int kE = Cell::kEdges;
  constexpr int kK = Cell::kVerts;
  const Id* c2v = mesh.cell2verts.data();
  const int64_t ncell_edges = static_cast<int64_t>(mesh.ncells()) * kE;
  auto ends = [c2v](int64_t ce) {
    const Id* cell = c2v + (ce / kE) * kK;
    const auto& lv = Cell::kEdge2Verts[ce % kE];
    return std::pair<Id, Id>(std::min(cell[lv[0]], cell[lv[1]]), std::max(cell[lv[0]], cell[lv[1]]));
  };
  std::vector<Id> offsets, bucket2edges;
  BucketByRow(
      ncell_edges, mesh.nverts(), [&ends](int64_t ce) { return ends(ce).first; }, &offsets, &bucket2edges);
  EdgeTable table;
  table.cell_edge2edge.resize(static_cast<size_t>(ncell_edges));
  std::vector<std::pair<Id, Id>> his;  // (hi vertex, cell edge) of one bucket
  for (Id v = 0; v < mesh.nverts(); ++v) {
    his.clear();
    for (Id i = offsets[v]; i < offsets[v + 1]; ++i) his.emplace_back(ends(bucket2edges[i]).second, bucket2edges[i]);
    std::sort(his.begin(), his.end());
    for (size_t i = 0; i < his.size(); ++i) {
      if (i == 0 || his[i].first != his[i - 1].first) {
        table.edge2verts.push_back(v);
        table.edge2verts.push_back(his[i].first);
      }
      table.cell_edge2edge[his[i].second] = table.nedges() - 1;
    }
  }
  return table;
}

}  // namespace

absl::StatusOr<std::vector<Id>> BuildFacetAdjacency(const Mesh& mesh) {
  return mesh.cell_type == CellType::kHex8 ? MatchFacets<Hex8>(mesh) : MatchFacets<Quad4>(mesh);
}

EdgeTable BuildEdgeTable(const Mesh& mesh) {
  return mesh.cell_type == CellType::kHex8 ? BuildEdges<Hex8>(mesh) : BuildEdges<Quad4>(mesh);
}

Csr BuildVertexToCells(const Mesh& mesh) {
  Csr csr = InvertMap(mesh.cell2verts, mesh.nverts());
  const Id k = mesh.verts_per_cell();
  for (Id& corner : csr.values) corner /= k;
  return csr;
}

void FacetVerts(const Mesh& mesh, Id f, Id* out) {
  if (mesh.cell_type == CellType::kHex8) {
    CellFacetVerts<Hex8>(mesh.cell(f / Hex8::kFacets), f % Hex8::kFacets, out);
  } else {
    CellFacetVerts<Quad4>(mesh.cell(f / Quad4::kFacets), f % Quad4::kFacets, out);
  }
}

}  // namespace meshadapt::core
