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

// Counting sort of items by row (a vertex id): row r's items in increasing order. `row_of(i)` is
// recomputed in the second pass rather than stored, which keeps the scratch memory to one id per item.
template <typename RowOf>
void BucketByRow(int64_t nitems, Id nrows, RowOf row_of, std::vector<Id>* offsets, std::vector<Id>* items) {
  offsets->assign(static_cast<size_t>(nrows) + 1, 0);
  for (int64_t i = 0; i < nitems; ++i) ++(*offsets)[row_of(i) + 1];
  for (Id r = 0; r < nrows; ++r) (*offsets)[r + 1] += (*offsets)[r];
  items->resize(static_cast<size_t>(nitems));
  // Decrementing each row's end fills it without a second cursor array; afterwards offsets[r + 1] holds
  // row r's start, so shift down by one.
  for (int64_t i = nitems - 1; i >= 0; --i) (*items)[--(*offsets)[row_of(i) + 1]] = static_cast<Id>(i);
  for (Id r = 0; r < nrows; ++r) (*offsets)[r] = (*offsets)[r + 1];
  (*offsets)[nrows] = static_cast<Id>(nitems);
}

// Buckets hold a handful of records (about 6 faces or 12 edges per vertex of a hex mesh): insertion sort
// beats std::sort's call overhead there.
template <typename T>
void SmallSort(T* begin, T* end) {
  if (end - begin > 32) {
    std::sort(begin, end);
    return;
  }
  for (T* i = begin + 1; i < end; ++i) {
    T x = *i;
    T* j = i;
    for (; j > begin && x < j[-1]; --j) *j = j[-1];
    *j = x;
  }
}

std::string FacetText(const Id* verts, int n) {
  return absl::StrCat("(nodes ", absl::StrJoin(verts, verts + n, " "), ")");
}

// A facet seen from its smallest vertex m. A quad face (m, a, b, c) in cyclic order has key
// (b, min(a, c), max(a, c)) and flip = a > c; an edge (m, a) has key (a) and flip = 1 if it runs a -> m.
// Equal keys are the same facet; opposite flips are opposite orientations.
template <int kFV>
struct FacetRecord {
  std::array<Id, kFV - 1> key;
  uint32_t facet_flip;  // 2 * facet + flip (facets < 2^31 by CheckCounts)
  bool operator<(const FacetRecord& o) const { return key != o.key ? key < o.key : facet_flip < o.facet_flip; }
};

template <typename Cell>
void MakeFacetRecord(const Id* c2v, int64_t f, FacetRecord<Cell::kFacetVerts>* r) {
  constexpr int kFV = Cell::kFacetVerts;
  Id v[kFV];
  CellFacetVerts<Cell>(c2v + (f / Cell::kFacets) * Cell::kVerts, static_cast<int>(f % Cell::kFacets), v);
  int at = 0;
  for (int i = 1; i < kFV; ++i) {
    if (v[i] < v[at]) at = i;
  }
  uint32_t flip;
  if constexpr (kFV == 2) {
    r->key = {v[1 - at]};
    flip = at == 1;
  } else {
    const Id a = v[(at + 1) % 4], b = v[(at + 2) % 4], c = v[(at + 3) % 4];
    r->key = {b, std::min(a, c), std::max(a, c)};
    flip = a > c;
  }
  r->facet_flip = static_cast<uint32_t>(2 * f) + flip;
}

template <typename Cell>
absl::StatusOr<std::vector<Id>> MatchFacets(const Mesh& mesh) {
  constexpr int kF = Cell::kFacets;
  constexpr int kFV = Cell::kFacetVerts;
  using Record = FacetRecord<kFV>;
  const Id* c2v = mesh.cell2verts.data();
  const int64_t nfacets = static_cast<int64_t>(mesh.ncells()) * kF;
  auto min_vert = [c2v](int64_t f) {
    const Id* cell = c2v + (f / kF) * Cell::kVerts;
    const auto& lv = Cell::kFacet2Verts[f % kF];
    Id m = cell[lv[0]];
    for (int i = 1; i < kFV; ++i) m = std::min(m, cell[lv[i]]);
    return m;
  };
  // Buckets hold facet ids only and the keys are rebuilt per bucket: on meshes numbered with any locality
  // that is faster than scattering whole records, and it needs 4 bytes per facet.
  std::vector<Id> offsets, bucket2facets;
  BucketByRow(nfacets, mesh.nverts(), min_vert, &offsets, &bucket2facets);

  std::vector<Id> facet2opp(static_cast<size_t>(nfacets), kNone);
  std::vector<Record> records;
  for (Id v = 0; v < mesh.nverts(); ++v) {
    const Id k = offsets[v + 1] - offsets[v];
    if (k < 2) continue;
    records.resize(k);
    for (Id i = 0; i < k; ++i) MakeFacetRecord<Cell>(c2v, bucket2facets[offsets[v] + i], &records[i]);
    Record* const end = records.data() + k;
    SmallSort(records.data(), end);
    for (Record* run = records.data(); run < end;) {
      Record* next = run + 1;
      while (next < end && next->key == run->key) ++next;
      const Id f = static_cast<Id>(run->facet_flip >> 1);
      Id fv[kFV];
      if (next - run > 2) {
        CellFacetVerts<Cell>(mesh.cell(f / kF), f % kF, fv);
        std::vector<Id> cells;
        for (Record* r = run; r < next; ++r) cells.push_back(static_cast<Id>(r->facet_flip >> 1) / kF);
        return absl::InvalidArgumentError(absl::StrCat("non-manifold: facet ", FacetText(fv, kFV), " is shared by ",
                                                       cells.size(), " cells (", absl::StrJoin(cells, ", "),
                                                       "); at most two cells may share a facet"));
      }
      if (next - run == 2) {
        const Id g = static_cast<Id>(run[1].facet_flip >> 1);
        if ((run[0].facet_flip & 1) == (run[1].facet_flip & 1)) {
          CellFacetVerts<Cell>(mesh.cell(f / kF), f % kF, fv);
          return absl::InvalidArgumentError(absl::StrCat(
              "inconsistent orientation: cells ", f / kF, " and ", g / kF, " list their shared facet ",
              FacetText(fv, kFV), " in the same order; neighbours must traverse it in opposite directions"));
        }
        facet2opp[f] = g;
        facet2opp[g] = f;
      }
      run = next;
    }
  }
  return facet2opp;
}

struct EdgeRecord {
  Id hi;
  Id cell_edge;
  bool operator<(const EdgeRecord& o) const { return hi != o.hi ? hi < o.hi : cell_edge < o.cell_edge; }
};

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
  table.edge2verts.reserve(static_cast<size_t>(ncell_edges));  // interior edges are shared, so this is ample
  std::vector<EdgeRecord> records;
  for (Id v = 0; v < mesh.nverts(); ++v) {
    records.clear();
    for (Id i = offsets[v]; i < offsets[v + 1]; ++i) records.push_back({ends(bucket2edges[i]).second, bucket2edges[i]});
    EdgeRecord* const end = records.data() + records.size();
    SmallSort(records.data(), end);
    for (EdgeRecord* r = records.data(); r < end; ++r) {
      if (r == records.data() || r->hi != r[-1].hi) {
        table.edge2verts.push_back(v);
        table.edge2verts.push_back(r->hi);
      }
      table.cell_edge2edge[r->cell_edge] = table.nedges() - 1;
    }
  }
  table.edge2verts.shrink_to_fit();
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
