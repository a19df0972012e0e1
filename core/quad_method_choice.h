// SPDX-License-Identifier: Apache-2.0
// The QUAD4 driver's cheap look at a level's region before it coarsens (core/coarsen.cc, kAuto): which of
// the dual pass and local simplification to run first, so that only one runs where the answer is clear.
#ifndef MESHADAPT_CORE_QUAD_METHOD_CHOICE_H_
#define MESHADAPT_CORE_QUAD_METHOD_CHOICE_H_

#include <cstdint>
#include <vector>

#include "core/mesh.h"
#include "core/pass_common.h"

namespace meshadapt::core {

// Interior nodes of the non-outside cells (every cell of the node non-outside, the node not on the mesh
// boundary) and how many of them do not have valence 4.
struct RegionIrregularity {
  int64_t interior_nodes = 0;
  int64_t irregular_nodes = 0;
  double share() const {
    return interior_nodes == 0 ? 0.0 : static_cast<double>(irregular_nodes) / static_cast<double>(interior_nodes);
  }
};

// O(cells); QUAD4 only. Precondition: `roles` has one entry per cell of `mesh`.
RegionIrregularity MeasureRegionIrregularity(const Mesh& mesh, const std::vector<CellRole>& roles);

// The driver runs local simplification alone, and the dual pass only if that leaves nothing acceptable, on
// a region with at least kUnstructuredMinNodes interior nodes of which more than kUnstructuredIrregularShare
// are irregular. Measured at level 1 (tests/bench/coarsen_bench.cc regions): grids 0, uniform 2x
// subdivisions of unstructured quads 0.01-0.08, raw blossom quads 0.05 (L-bracket arm) to 0.20 (perforated
// plate), gmsh Algorithm 11 0.28; after a local level 0.42-0.63, after a dual level on a grid about 0. On
// every test case with more than 0.10 local simplification removed at least 10% more than the dual pass,
// except in small regions (a 29-node one went to the dual pass, 20 cells against 15): below 64 nodes both run.
inline constexpr double kUnstructuredIrregularShare = 0.10;
inline constexpr int64_t kUnstructuredMinNodes = 64;

}  // namespace meshadapt::core

#endif  // MESHADAPT_CORE_QUAD_METHOD_CHOICE_H_
