// SPDX-License-Identifier: Apache-2.0
#include "core/csr.h"

namespace meshadapt::core {

Csr InvertMap(absl::Span<const Id> item2row, Id nrows) {
  Csr csr;
  csr.offsets.assign(static_cast<size_t>(nrows) + 1, 0);
  for (Id r : item2row) {
    if (r != kNone) ++csr.offsets[r + 1];
  }
  for (Id r = 0; r < nrows; ++r) csr.offsets[r + 1] += csr.offsets[r];
  csr.values.resize(csr.offsets.back());
  std::vector<Id> fill(csr.offsets.begin(), csr.offsets.end() - 1);
  const Id n = static_cast<Id>(item2row.size());
  for (Id i = 0; i < n; ++i) {
    if (item2row[i] != kNone) csr.values[fill[item2row[i]]++] = i;
  }
  return csr;
}

}  // namespace meshadapt::core
