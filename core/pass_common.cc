// SPDX-License-Identifier: Apache-2.0
#include "core/pass_common.h"

#include <algorithm>
#include <numeric>

#include "core/undo_union_find.h"

namespace meshadapt::core {

PassResult CompactMerged(const MergedMesh& in, const std::function<Id(const std::vector<Id>&)>& pick) {
  const Mesh& mesh = *in.mesh;
  const UndoableUnionFind& uf = *in.uf;
  const int nk = mesh.verts_per_cell();
  const int nf = FacetsPerCell(mesh.cell_type);
  PassResult out;
  const Id nverts = mesh.nverts();
  std::vector<Id> old2new(nverts, kNone);
  std::vector<uint8_t> used(nverts, 0);
  for (Id c = 0; c < mesh.ncells(); ++c) {
    if ((*in.dead)[c]) continue;
    for (int i = 0; i < nk; ++i) used[uf.Find(mesh.cell(c)[i])] = 1;
  }
  for (Id v = 0; v < nverts; ++v) {
    if (!used[v] || uf.Find(v) != v) continue;
    old2new[v] = static_cast<Id>(out.mesh.coords.size() / 3);
    const std::vector<Id>& m = uf.Members(v);
    uint8_t locked = 0;
    Id origin = kNone;
    for (Id w : m) {
      locked |= (*in.locked)[w];
      if (w < in.input_nverts && (origin == kNone || ((*in.locked)[w] && !(*in.locked)[origin]))) origin = w;
    }
    out.vert_locked.push_back(locked);
    out.vert2input.push_back(origin);
    double pos[3] = {0, 0, 0};
    const Id at = pick(m);
    if (at != kNone) {
      for (int k = 0; k < 3; ++k) pos[k] = mesh.coords[3 * static_cast<int64_t>(at) + k];
    } else {
      for (Id w : m) {
        for (int k = 0; k < 3; ++k)
          pos[k] += mesh.coords[3 * static_cast<int64_t>(w) + k] / static_cast<double>(m.size());
      }
      // A planar mesh keeps its plane exactly.
      if (mesh.cell_type == CellType::kQuad4) pos[2] = mesh.coords[3 * static_cast<int64_t>(m[0]) + 2];
    }
    out.mesh.coords.insert(out.mesh.coords.end(), pos, pos + 3);
  }
  out.mesh.cell_type = mesh.cell_type;
  for (Id c = 0; c < mesh.ncells(); ++c) {
    if ((*in.dead)[c]) continue;
    for (int i = 0; i < nk; ++i) out.mesh.cell2verts.push_back(old2new[uf.Find(mesh.cell(c)[i])]);
    out.mesh.cell_blocks.push_back(mesh.cell_blocks[c]);
    out.cell_roles.push_back((*in.roles)[c]);
    out.cell2input.push_back(c < in.first_pillow ? c : (*in.pillow2facet)[c - in.first_pillow] / nf);
  }
  out.input2output.resize(in.input_nverts);
  for (Id v = 0; v < in.input_nverts; ++v) out.input2output[v] = old2new[uf.Find(v)];
  for (const auto& [key, nodes] : *in.touched) {
    std::vector<Id> mapped;
    for (Id v : nodes) {
      if (const Id w = old2new[uf.Find(v)]; w != kNone) mapped.push_back(w);
    }
    std::sort(mapped.begin(), mapped.end());
    mapped.erase(std::unique(mapped.begin(), mapped.end()), mapped.end());
    out.pair_nodes.push_back({key, std::move(mapped)});
  }
  return out;
}

PassResult UnchangedPass(const Mesh& mesh, const std::vector<CellRole>& cell_roles,
                         const std::vector<uint8_t>& vert_locked) {
  PassResult none;
  none.mesh = mesh;
  none.cell_roles = cell_roles;
  none.vert_locked = vert_locked;
  none.vert2input.resize(mesh.nverts());
  std::iota(none.vert2input.begin(), none.vert2input.end(), 0);
  none.input2output = none.vert2input;
  none.cell2input.resize(mesh.ncells());
  std::iota(none.cell2input.begin(), none.cell2input.end(), 0);
  return none;
}

}  // namespace meshadapt::core
