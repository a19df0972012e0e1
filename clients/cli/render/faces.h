// SPDX-License-Identifier: Apache-2.0
// What `meshadapt render` fills: a mesh's visible faces projected to the screen, farthest first.
#ifndef MESHADAPT_CLIENTS_CLI_RENDER_FACES_H_
#define MESHADAPT_CLIENTS_CLI_RENDER_FACES_H_

#include <array>
#include <vector>

#include "absl/status/statusor.h"
#include "clients/cli/render/view.h"
#include "core/ids.h"
#include "core/mesh.h"

namespace meshadapt::render {

struct ScreenFace {
  std::array<double, 8> xy{};   // 4 corners (x, y) in the camera's right / up coordinates
  double depth = 0;             // centroid . toward (larger: nearer)
  double light = 1;             // flat-shading factor from the face normal, in (0, 1]
  core::Id cell = core::kNone;  // the mesh cell the face belongs to
};

// QUAD4: every cell (both sides visible). HEX8: the boundary faces (facets no other cell shares) that face
// the camera; the others are back faces of a closed surface and culled. Sorted by depth, farthest first (a
// stable sort: equal depths keep cell order, so the drawing is deterministic). INVALID_ARGUMENT for a HEX8
// mesh whose facets cannot be matched (core::BuildFacetAdjacency).
absl::StatusOr<std::vector<ScreenFace>> VisibleFaces(const core::Mesh& mesh, const Camera& camera);

}  // namespace meshadapt::render

#endif  // MESHADAPT_CLIENTS_CLI_RENDER_FACES_H_
