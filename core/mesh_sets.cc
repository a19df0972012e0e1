// SPDX-License-Identifier: Apache-2.0
#include "core/mesh_sets.h"

#include <algorithm>
#include <array>
#include <numeric>

#include "absl/container/flat_hash_map.h"
#include "absl/container/flat_hash_set.h"
#include "absl/strings/str_cat.h"
#include "core/adjacency.h"

namespace meshadapt::core {

FacetKey SortedKey(const Id* v, int n) {
  FacetKey k = {kNone, kNone, kNone, kNone};
  for (int i = 0; i < n; ++i) {  // insertion sort: n <= 4 (std::sort trips gcc's -Warray-bounds here)
    Id x = v[i];
    int j = i;
    for (; j > 0 && k[j - 1] > x; --j) k[j] = k[j - 1];
    k[j] = x;
  }
  return k;
}

namespace {

// Boundary facets by their sorted nodes; empty if the mesh has no valid facet adjacency.
absl::flat_hash_map<FacetKey, Id> BoundaryFacets(const Mesh& mesh) {
  absl::flat_hash_map<FacetKey, Id> out;
  const absl::StatusOr<std::vector<Id>> facet2opp = BuildFacetAdjacency(mesh);
  if (!facet2opp.ok()) return out;
  const int nf = VertsPerFacet(mesh.cell_type);
  Id fv[4];
  for (Id f = 0; f < static_cast<Id>(facet2opp->size()); ++f) {
    if ((*facet2opp)[f] != kNone) continue;
    FacetVerts(mesh, f, fv);
    out.emplace(SortedKey(fv, nf), f);
  }
  return out;
}

}  // namespace

absl::Status ValidateSets(const Mesh& mesh, const MeshSets& sets) {
  const int nfacets = FacetsPerCell(mesh.cell_type);
  absl::StatusOr<std::vector<Id>> facet2opp = std::vector<Id>();
  bool need_adjacency = false;
  for (const SideSet& s : sets.side_sets) need_adjacency |= s.size() > 0;
  if (need_adjacency) {
    facet2opp = BuildFacetAdjacency(mesh);
    if (!facet2opp.ok()) return facet2opp.status();
  }
  for (const SideSet& s : sets.side_sets) {
    if (s.cells.size() != s.local_facets.size()) {
      return absl::InvalidArgumentError(
          absl::StrCat("side set ", s.id, ": ", s.cells.size(), " cells but ", s.local_facets.size(), " local facets"));
    }
    absl::flat_hash_set<int64_t> seen;
    for (Id k = 0; k < s.size(); ++k) {
      const Id c = s.cells[k];
      const int lf = s.local_facets[k];
      if (c < 0 || c >= mesh.ncells()) {
        return absl::InvalidArgumentError(absl::StrCat("side set ", s.id, " entry ", k, ": cell ", c, " out of range"));
      }
      if (lf < 0 || lf >= nfacets) {
        return absl::InvalidArgumentError(
            absl::StrCat("side set ", s.id, " entry ", k, ": local facet ", lf, " out of range"));
      }
      const int64_t f = static_cast<int64_t>(c) * nfacets + lf;
      if ((*facet2opp)[f] != kNone) {
        return absl::InvalidArgumentError(absl::StrCat("side set ", s.id, " entry ", k, ": facet ", lf, " of cell ", c,
                                                       " is not on the mesh boundary"));
      }
      if (!seen.insert(f).second) {
        return absl::InvalidArgumentError(
            absl::StrCat("side set ", s.id, " entry ", k, ": facet ", lf, " of cell ", c, " is listed twice"));
      }
    }
  }
  for (const NodeSet& s : sets.node_sets) {
    absl::flat_hash_set<Id> seen;
    for (Id k = 0; k < s.size(); ++k) {
      const Id v = s.nodes[k];
      if (v < 0 || v >= mesh.nverts()) {
        return absl::InvalidArgumentError(absl::StrCat("node set ", s.id, " entry ", k, ": node ", v, " out of range"));
      }
      if (!seen.insert(v).second) {
        return absl::InvalidArgumentError(absl::StrCat("node set ", s.id, " entry ", k, ": node ", v, " listed twice"));
      }
    }
  }
  return absl::OkStatus();
}

MeshSets SetsFromLowerCells(const Mesh& mesh, const LowerDimCells& lower, const PhysicalNames& names,
                            LowerDimCells* rest) {
  MeshSets sets;
  const int dim = Dim(mesh.cell_type);
  for (const auto& [key, name] : names) {
    if (key.first == dim) sets.block_names[key.second] = name;
  }
  auto name_of = [&names](int d, int32_t tag) {
    const auto it = names.find({d, tag});
    return it == names.end() ? std::string() : it->second;
  };
  // Facet-dimension cells that are boundary facets; the others (an interface line) stay lower cells.
  const absl::flat_hash_map<FacetKey, Id> boundary =
      lower.ncells() > 0 ? BoundaryFacets(mesh) : absl::flat_hash_map<FacetKey, Id>();
  const int nfacet_verts = VertsPerFacet(mesh.cell_type);
  std::vector<Id> facet_of(lower.ncells(), kNone);
  for (Id c = 0; c < lower.ncells(); ++c) {
    const LowerCellType t = lower.types[c];
    const int32_t tag = lower.tags[c];
    if (tag == 0 || LowerCellDim(t) != dim - 1) continue;
    const int n = VertsPerLowerCell(t);
    bool ok = n == nfacet_verts;
    for (int i = 0; ok && i < n; ++i) {
      const Id v = lower.verts[lower.offsets[c] + i];
      ok = v >= 0 && v < mesh.nverts();
    }
    if (ok) {
      const auto it = boundary.find(SortedKey(lower.verts.data() + lower.offsets[c], n));
      ok = it != boundary.end();
      if (ok) facet_of[c] = it->second;
    }
  }
  std::map<int32_t, SideSet> sides;
  std::map<int32_t, NodeSet> nodes;
  std::map<int32_t, absl::flat_hash_set<int64_t>> side_seen;
  std::map<int32_t, absl::flat_hash_set<Id>> node_seen;
  const int nfacets = FacetsPerCell(mesh.cell_type);
  LowerDimCells kept;
  for (Id c = 0; c < lower.ncells(); ++c) {
    const LowerCellType t = lower.types[c];
    const int32_t tag = lower.tags[c];
    const Id* v = lower.verts.data() + lower.offsets[c];
    if (facet_of[c] != kNone) {
      SideSet& s = sides[tag];
      s.id = tag;
      if (side_seen[tag].insert(facet_of[c]).second) {
        s.cells.push_back(facet_of[c] / nfacets);
        s.local_facets.push_back(static_cast<int8_t>(facet_of[c] % nfacets));
      }
      continue;
    }
    if (tag != 0 && t == LowerCellType::kVertex && v[0] >= 0 && v[0] < mesh.nverts()) {
      NodeSet& s = nodes[tag];
      s.id = tag;
      if (node_seen[tag].insert(v[0]).second) s.nodes.push_back(v[0]);
      continue;
    }
    kept.Add(t, v, tag);
  }
  for (auto& [tag, s] : sides) {
    s.name = name_of(dim - 1, tag);
    sets.side_sets.push_back(std::move(s));
  }
  for (auto& [tag, s] : nodes) {
    s.name = name_of(0, tag);
    sets.node_sets.push_back(std::move(s));
  }
  if (rest) *rest = std::move(kept);
  return sets;
}

LowerDimCells LowerCellsFromSets(const Mesh& mesh, const MeshSets& sets, PhysicalNames* names) {
  LowerDimCells out;
  const int dim = Dim(mesh.cell_type);
  const int nfacets = FacetsPerCell(mesh.cell_type);
  const LowerCellType facet_type = mesh.cell_type == CellType::kHex8 ? LowerCellType::kQuad : LowerCellType::kLine;
  Id fv[4];
  for (const SideSet& s : sets.side_sets) {
    for (Id k = 0; k < s.size(); ++k) {
      FacetVerts(mesh, s.cells[k] * nfacets + s.local_facets[k], fv);
      out.Add(facet_type, fv, s.id);
    }
    if (names && !s.name.empty()) (*names)[{dim - 1, s.id}] = s.name;
  }
  for (const NodeSet& s : sets.node_sets) {
    for (Id v : s.nodes) out.Add(LowerCellType::kVertex, &v, s.id);
    if (names && !s.name.empty()) (*names)[{0, s.id}] = s.name;
  }
  if (names) {
    for (const auto& [id, name] : sets.block_names) (*names)[{dim, id}] = name;
  }
  return out;
}

std::map<int32_t, int64_t> CountBlocks(const Mesh& mesh) {
  std::map<int32_t, int64_t> counts;
  for (int32_t b : mesh.cell_blocks) ++counts[b];
  return counts;
}

void NormalizeSets(MeshSets* sets) {
  for (SideSet& s : sets->side_sets) {
    std::vector<std::pair<Id, int8_t>> facets(s.cells.size());
    for (size_t k = 0; k < facets.size(); ++k) facets[k] = {s.cells[k], s.local_facets[k]};
    std::sort(facets.begin(), facets.end());
    facets.erase(std::unique(facets.begin(), facets.end()), facets.end());
    s.cells.resize(facets.size());
    s.local_facets.resize(facets.size());
    for (size_t k = 0; k < facets.size(); ++k) std::tie(s.cells[k], s.local_facets[k]) = facets[k];
  }
  for (NodeSet& s : sets->node_sets) {
    std::sort(s.nodes.begin(), s.nodes.end());
    s.nodes.erase(std::unique(s.nodes.begin(), s.nodes.end()), s.nodes.end());
  }
}

}  // namespace meshadapt::core
