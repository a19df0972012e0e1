// SPDX-License-Identifier: Apache-2.0
// Compressed sparse rows: the one-to-many map type (vert2cells, bucket2facets, ...).
#ifndef MESHADAPT_CORE_CSR_H_
#define MESHADAPT_CORE_CSR_H_

#include <vector>

#include "absl/types/span.h"
#include "core/ids.h"

namespace meshadapt::core {

//   offsets: nrows() + 1 entries, offsets[0] == 0
//   values:  offsets.back() entries; row r is values[offsets[r], offsets[r+1])
struct Csr {
  std::vector<Id> offsets = {0};
  std::vector<Id> values;

  Id nrows() const { return static_cast<Id>(offsets.size()) - 1; }
  absl::Span<const Id> row(Id r) const {
    return absl::MakeConstSpan(values.data() + offsets[r], offsets[r + 1] - offsets[r]);
  }
  bool operator==(const Csr&) const = default;
};

// Inverts a map by counting sort: item i (0 <= i < item2row.size()) goes to row item2row[i]; rows with
// kNone are skipped. Each row lists its items in increasing order, so the result is deterministic.
// Precondition: every item2row[i] is kNone or in [0, nrows).
Csr InvertMap(absl::Span<const Id> item2row, Id nrows);

}  // namespace meshadapt::core

#endif  // MESHADAPT_CORE_CSR_H_
