// SPDX-License-Identifier: Apache-2.0
// Hex refinement templates (placeholder until the templates land).
#include "absl/status/status.h"
#include "core/refine_templates.h"

namespace meshadapt::core {

absl::StatusOr<TemplateRefinement> RefineHexCells(const Mesh& mesh, std::span<const Id> cells) {
  (void)mesh;
  (void)cells;
  return absl::UnimplementedError("hex refinement templates are not built yet");
}

}  // namespace meshadapt::core
