// SPDX-License-Identifier: Apache-2.0
// Side sets and node sets for tests: building them by geometry, and the guarantees a coarsening keeps.
#ifndef MESHADAPT_TESTS_TESTING_SET_CHECKS_H_
#define MESHADAPT_TESTS_TESTING_SET_CHECKS_H_

#include <array>
#include <cstdint>
#include <functional>
#include <string>

#include "core/coarsen.h"
#include "core/mesh.h"
#include "core/mesh_sets.h"
#include "gtest/gtest.h"

namespace meshadapt::testing {

using PointPredicate = std::function<bool(const std::array<double, 3>&)>;

// The boundary facets whose centroid satisfies `where`, in cell / facet order.
core::SideSet SideSetWhere(const core::Mesh& mesh, int32_t id, const std::string& name, const PointPredicate& where);

// The nodes whose position satisfies `where`.
core::NodeSet NodeSetWhere(const core::Mesh& mesh, int32_t id, const std::string& name, const PointPredicate& where);

// Checks `r` (a coarsening of `in` with `in_sets`): the output sets pass core::ValidateSets (side-set
// facets are boundary facets of the output, nodes exist, nothing listed twice), have the input's ids and
// names in the same order, none that was non-empty is empty, every side-set facet overlaps an input facet
// of the same set (one of its points at 1/4, 1/2, 3/4 lies on one), every node-set node is the image (old_verts2new_verts) of an input node of
// the same set, and the block counts in the diagnostics match the meshes.
::testing::AssertionResult MeetsSetGuarantees(const core::Mesh& in, const core::MeshSets& in_sets,
                                              const core::CoarsenResult& r);

}  // namespace meshadapt::testing

#endif  // MESHADAPT_TESTS_TESTING_SET_CHECKS_H_
