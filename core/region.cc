// SPDX-License-Identifier: Apache-2.0
#include "core/region.h"

namespace meshadapt::core {

absl::StatusOr<std::vector<uint8_t>> SelectRegion(const Mesh& mesh, const Region&) {
  return std::vector<uint8_t>(mesh.ncells(), 0);
}

int64_t ShapeRegion(const Mesh&, const std::vector<Id>&, double, std::vector<uint8_t>*) { return 0; }

}  // namespace meshadapt::core
