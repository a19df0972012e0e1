// SPDX-License-Identifier: Apache-2.0
// Local conforming refinement by templates: the cell-level step under `meshadapt refine` and `adapt`.
// One call refines the given cells once (3-refinement: a fully refined cell becomes 3^dim cells) and closes
// the marking with transition templates so the result is conforming with no hanging nodes. The driver
// (levels, boundary projection, sets, provenance, fields) sits on top and is shared by quads and hexes.
#ifndef MESHADAPT_CORE_REFINE_TEMPLATES_H_
#define MESHADAPT_CORE_REFINE_TEMPLATES_H_

#include <cstdint>
#include <span>
#include <vector>

#include "absl/status/statusor.h"
#include "core/ids.h"
#include "core/mesh.h"

namespace meshadapt::core {

struct TemplateRefinement {
  Mesh mesh;  // the refined mesh; unchanged input cells and nodes first, in input order
  // output cell -> the input cell it lies in
  std::vector<Id> cell_parent;
  // output node -> the input node it is, or kNone for a node the templates made
  std::vector<Id> node_parent;
  // FacetsPerCell * ncells: for each output cell facet, the local facet of the parent cell it lies on,
  // or -1 when it is inside the parent (side sets follow their facets through this)
  std::vector<int8_t> facet_on_parent;
  Id cells_refined = 0;    // input cells fully refined (3^dim children)
  Id cells_templated = 0;  // input cells replaced by a transition template
};

// `cells`: input cells to refine (any order, no duplicates). INVALID_ARGUMENT naming the cell for an id out of
// range; the mesh must be valid (validate.h).
absl::StatusOr<TemplateRefinement> RefineQuadCells(const Mesh& mesh, std::span<const Id> cells);
absl::StatusOr<TemplateRefinement> RefineHexCells(const Mesh& mesh, std::span<const Id> cells);

}  // namespace meshadapt::core

#endif  // MESHADAPT_CORE_REFINE_TEMPLATES_H_
