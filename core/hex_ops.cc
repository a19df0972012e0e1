// SPDX-License-Identifier: Apache-2.0
#include "core/hex_ops.h"

#include <algorithm>
#include <numeric>

#include "absl/strings/str_cat.h"
#include "core/adjacency.h"
#include "core/reference_cell.h"
#include "core/validate.h"

namespace meshadapt::core {
namespace {

class UnionFind {
 public:
  explicit UnionFind(Id n) : parent_(n) { std::iota(parent_.begin(), parent_.end(), 0); }
  Id Find(Id v) {
    while (parent_[v] != v) v = parent_[v] = parent_[parent_[v]];
    return v;
  }
  void Union(Id a, Id b) {
    a = Find(a);
    b = Find(b);
    if (a != b) parent_[std::max(a, b)] = std::min(a, b);
  }

 private:
  std::vector<Id> parent_;
};

// Applies merges (class nodes go to their mean) and deletions, then renumbers in input order.
HexEdit Rebuild(const Mesh& mesh, UnionFind* uf, const std::vector<uint8_t>& dead) {
  HexEdit out;
  out.mesh.cell_type = mesh.cell_type;
  const int k = mesh.verts_per_cell();
  std::vector<double> sum(3 * static_cast<size_t>(mesh.nverts()), 0.0);
  std::vector<int> count(mesh.nverts(), 0);
  for (Id v = 0; v < mesh.nverts(); ++v) {
    const Id r = uf->Find(v);
    for (int d = 0; d < 3; ++d) sum[3 * r + d] += mesh.coords[3 * static_cast<int64_t>(v) + d];
    ++count[r];
  }
  std::vector<uint8_t> used(mesh.nverts(), 0);
  for (Id c = 0; c < mesh.ncells(); ++c) {
    if (dead[c]) continue;
    for (int i = 0; i < k; ++i) used[uf->Find(mesh.cell(c)[i])] = 1;
  }
  std::vector<Id> root2new(mesh.nverts(), kNone);
  for (Id v = 0; v < mesh.nverts(); ++v) {
    if (uf->Find(v) != v || !used[v]) continue;
    root2new[v] = out.mesh.nverts();
    for (int d = 0; d < 3; ++d) out.mesh.coords.push_back(sum[3 * v + d] / count[v]);
  }
  out.old_verts2new_verts.resize(mesh.nverts());
  for (Id v = 0; v < mesh.nverts(); ++v) out.old_verts2new_verts[v] = root2new[uf->Find(v)];
  for (Id c = 0; c < mesh.ncells(); ++c) {
    if (dead[c]) continue;
    for (int i = 0; i < k; ++i) out.mesh.cell2verts.push_back(root2new[uf->Find(mesh.cell(c)[i])]);
    out.mesh.cell_blocks.push_back(mesh.cell_blocks[c]);
    out.new_cells2old_cells.push_back(c);
  }
  return out;
}

}  // namespace

absl::StatusOr<HexEdit> ExtractSheet(const Mesh& mesh, const Sheet& sheet, const EdgeTable& edges) {
  if (sheet.self_intersecting || sheet.self_touching) {
    return absl::FailedPreconditionError("the sheet intersects or touches itself");
  }
  UnionFind uf(mesh.nverts());
  for (Id e : sheet.dual_edges) uf.Union(edges.edge2verts[2 * e], edges.edge2verts[2 * e + 1]);
  std::vector<uint8_t> dead(mesh.ncells(), 0);
  for (const SheetCell& sc : sheet.cells) dead[sc.cell] = 1;
  HexEdit out = Rebuild(mesh, &uf, dead);
  if (out.mesh.ncells() == 0) return absl::FailedPreconditionError("the sheet is the whole mesh");
  if (const absl::Status s = CheckValid(out.mesh); !s.ok()) {
    return absl::FailedPreconditionError(
        absl::StrCat("extracting the sheet would give an invalid mesh: ", s.message()));
  }
  return out;
}

absl::StatusOr<HexEdit> CollapseColumn(const Mesh& mesh, const Column& column, int diagonal) {
  if (column.self_intersecting) return absl::FailedPreconditionError("the column intersects itself");
  if (column.steps.empty()) return absl::InvalidArgumentError("empty column");
  UnionFind uf(mesh.nverts());
  std::vector<uint8_t> dead(mesh.ncells(), 0);
  // The diagonal is named by a node of the first entry face (its face-local corner 0 or 1) and carried
  // through each hex to its exit face: the exit-face node joined to it by an edge of the hex.
  const ColumnStep& first = column.steps.front();
  Id on_diag = mesh.cell(first.cell)[Hex8::kFacet2Verts[first.entry][diagonal & 1]];
  for (const ColumnStep& st : column.steps) {
    const Id* v = mesh.cell(st.cell);
    const auto& in = Hex8::kFacet2Verts[st.entry];
    const auto& out = Hex8::kFacet2Verts[kHexOppositeFace[st.entry]];
    int at = 0;
    while (at < 4 && v[in[at]] != on_diag) ++at;
    if (at == 4) return absl::FailedPreconditionError("the column's faces do not line up");
    uf.Union(v[in[at]], v[in[(at + 2) % 4]]);
    // The exit-face node across the hex edge from in[at].
    Id across = kNone;
    for (const auto& e : Hex8::kEdge2Verts) {
      for (int j = 0; j < 4; ++j) {
        if ((e[0] == in[at] && e[1] == out[j]) || (e[1] == in[at] && e[0] == out[j])) across = v[out[j]];
      }
    }
    const int jat =
        static_cast<int>(std::find_if(out.begin(), out.end(), [&](int8_t l) { return v[l] == across; }) - out.begin());
    uf.Union(v[out[jat]], v[out[(jat + 2) % 4]]);
    on_diag = across;
    dead[st.cell] = 1;
  }
  HexEdit result = Rebuild(mesh, &uf, dead);
  if (absl::StatusOr<std::vector<Id>> adj = BuildFacetAdjacency(result.mesh); !adj.ok()) {
    return absl::FailedPreconditionError(
        absl::StrCat("collapsing the column would not be conforming: ", adj.status().message()));
  }
  for (Id c = 0; c < result.mesh.ncells(); ++c) {
    const Id* v = result.mesh.cell(c);
    for (int i = 0; i < 8; ++i) {
      for (int j = i + 1; j < 8; ++j) {
        if (v[i] == v[j])
          return absl::FailedPreconditionError(absl::StrCat("collapsing the column degenerates cell ", c));
      }
    }
  }
  return result;
}

}  // namespace meshadapt::core
