// SPDX-License-Identifier: Apache-2.0
#include "core/coarsen.h"

namespace meshadapt::core {

absl::StatusOr<CoarsenResult> Coarsen(const Mesh& mesh, const CoarsenOptions&) {
  CoarsenResult result;
  result.mesh = mesh;
  return result;
}

}  // namespace meshadapt::core
