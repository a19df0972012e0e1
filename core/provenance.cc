// SPDX-License-Identifier: Apache-2.0
#include "core/provenance.h"

namespace meshadapt::core {

std::vector<Id> OutputNodeSources(const Mesh& input, const Mesh& output, const std::vector<Id>& old2new,
                                  const std::vector<Id>& new_cells2old_cells) {
  std::vector<Id> out(output.nverts(), kNone);
  for (Id v = 0; v < static_cast<Id>(old2new.size()); ++v) {
    const Id w = old2new[v];
    if (w != kNone && w < output.nverts() && out[w] == kNone) out[w] = v;
  }
  const int k = output.verts_per_cell();
  for (Id c = 0; c < output.ncells() && c < static_cast<Id>(new_cells2old_cells.size()); ++c) {
    const Id old = new_cells2old_cells[c];
    if (old < 0 || old >= input.ncells()) continue;
    for (int i = 0; i < k; ++i) {
      const Id w = output.cell(c)[i];
      if (out[w] != kNone) continue;
      const double* x = &output.coords[3 * static_cast<int64_t>(w)];
      double best = -1;
      for (int j = 0; j < k; ++j) {
        const Id v = input.cell(old)[j];
        const double* y = &input.coords[3 * static_cast<int64_t>(v)];
        const double d = (x[0] - y[0]) * (x[0] - y[0]) + (x[1] - y[1]) * (x[1] - y[1]) + (x[2] - y[2]) * (x[2] - y[2]);
        if (best < 0 || d < best) {
          best = d;
          out[w] = v;
        }
      }
    }
  }
  return out;
}

std::vector<uint8_t> ChangedCells(const Mesh& input, const Mesh& output, const std::vector<Id>& old2new,
                                  const std::vector<Id>& new_cells2old_cells) {
  std::vector<uint8_t> changed(output.ncells(), 1);
  const int k = output.verts_per_cell();
  for (Id c = 0; c < output.ncells() && c < static_cast<Id>(new_cells2old_cells.size()); ++c) {
    const Id old = new_cells2old_cells[c];
    if (old < 0 || old >= input.ncells() || input.cell_type != output.cell_type) continue;
    bool same = true;
    for (int i = 0; i < k && same; ++i) {
      const Id v = input.cell(old)[i];
      const Id w = output.cell(c)[i];
      same = v < static_cast<Id>(old2new.size()) && old2new[v] == w;
      for (int d = 0; d < 3 && same; ++d) {
        same = input.coords[3 * static_cast<int64_t>(v) + d] == output.coords[3 * static_cast<int64_t>(w) + d];
      }
    }
    changed[c] = same ? 0 : 1;
  }
  return changed;
}

}  // namespace meshadapt::core
