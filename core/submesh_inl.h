// SPDX-License-Identifier: Apache-2.0
// Template body of Stitch (core/submesh.h).
#ifndef MESHADAPT_CORE_SUBMESH_INL_H_
#define MESHADAPT_CORE_SUBMESH_INL_H_

namespace meshadapt::core {

template <typename C, typename V>
Mesh Stitch(const Mesh& full, const Submesh& sub, const Mesh& result, const std::vector<Id>& result_vert2sub,
            const std::vector<C>& full_cell_data, const std::vector<C>& result_cell_data, std::vector<C>* out_cell_data,
            const std::vector<V>& full_vert_data, const std::vector<V>& result_vert_data, std::vector<V>* out_vert_data,
            std::vector<Id>* full2out_verts, std::vector<Id>* result2out_verts) {
  const int k = full.verts_per_cell();
  std::vector<uint8_t> cell_in_sub(full.ncells(), 0);
  for (Id c : sub.sub2full_cell) cell_in_sub[c] = 1;
  // Full nodes that survive: those of cells outside the submesh (cut nodes among them).
  std::vector<Id> full2out(full.nverts(), kNone);
  for (Id c = 0; c < full.ncells(); ++c) {
    if (cell_in_sub[c]) continue;
    for (int i = 0; i < k; ++i) full2out[full.cell(c)[i]] = 0;
  }
  // Result nodes that continue a cut node take its id; the others are new.
  std::vector<Id> result2full(result.nverts(), kNone);
  for (Id r = 0; r < result.nverts(); ++r) {
    const Id s = result_vert2sub[r];
    if (s != kNone && sub.vert_is_cut[s]) result2full[r] = sub.sub2full_vert[s];
  }
  Mesh out;
  out.cell_type = full.cell_type;
  out_cell_data->clear();
  out_vert_data->clear();
  Id n = 0;
  for (Id v = 0; v < full.nverts(); ++v) {
    if (full2out[v] == kNone) continue;
    full2out[v] = n++;
    out_vert_data->push_back(full_vert_data[v]);
    out.coords.insert(out.coords.end(), full.coords.begin() + 3 * static_cast<int64_t>(v),
                      full.coords.begin() + 3 * static_cast<int64_t>(v) + 3);
  }
  std::vector<Id> result2out(result.nverts());
  for (Id r = 0; r < result.nverts(); ++r) {
    if (result2full[r] != kNone) {
      result2out[r] = full2out[result2full[r]];
      continue;
    }
    result2out[r] = n++;
    out_vert_data->push_back(result_vert_data[r]);
    out.coords.insert(out.coords.end(), result.coords.begin() + 3 * static_cast<int64_t>(r),
                      result.coords.begin() + 3 * static_cast<int64_t>(r) + 3);
  }
  for (Id c = 0; c < full.ncells(); ++c) {
    if (cell_in_sub[c]) continue;
    for (int i = 0; i < k; ++i) out.cell2verts.push_back(full2out[full.cell(c)[i]]);
    out.cell_blocks.push_back(full.cell_blocks[c]);
    out_cell_data->push_back(full_cell_data[c]);
  }
  for (Id c = 0; c < result.ncells(); ++c) {
    for (int i = 0; i < k; ++i) out.cell2verts.push_back(result2out[result.cell(c)[i]]);
    out.cell_blocks.push_back(result.cell_blocks[c]);
    out_cell_data->push_back(result_cell_data[c]);
  }
  *full2out_verts = std::move(full2out);
  *result2out_verts = std::move(result2out);
  return out;
}

}  // namespace meshadapt::core

#endif  // MESHADAPT_CORE_SUBMESH_INL_H_
