// SPDX-License-Identifier: Apache-2.0
// The guarantees every coarsening result must meet, as one gtest assertion.
#ifndef MESHADAPT_TESTS_TESTING_COARSEN_CHECKS_H_
#define MESHADAPT_TESTS_TESTING_COARSEN_CHECKS_H_

#include <cstdint>
#include <vector>

#include "core/coarsen.h"
#include "core/mesh.h"
#include "gtest/gtest.h"

namespace meshadapt::testing {

// `in_region`: the input cells that were in the region. Checks on `out`:
//   valid (distinct nodes, conforming with opposite orientations, every corner's scaled Jacobian > 0);
//   every input cell sharing no node with a region cell is in `out` with the same node coordinates;
//   the boundary under core::BoundaryModel of `in` (feature angle 45 degrees, default hausd): every output
//   boundary node on the input boundary (1e-9 of the size) where its nearest input part is straight /
//   planar, else within hausd, and every output boundary facet within hausd; every input corner (turning by
//   more than 45 degrees, or where the boundary meets a block change) still a node at its place; the total
//   area / volume unchanged (relative 1e-9) when every part is straight / planar, else changed by at most
//   the hausd band (sum of curved input facet size x hausd);
//   the set of block ids is unchanged.
::testing::AssertionResult MeetsCoarsenGuarantees(const core::Mesh& in, const core::Mesh& out,
                                                  const std::vector<uint8_t>& in_region);

// A kBox region [x0, x1] x [y0, y1] x [z0, z1].
core::Region BoxRegion(double x0, double y0, double z0, double x1, double y1, double z1);

// Output cells whose centroid is in [lo, hi] (x-y).
int64_t CellsInBox(const core::Mesh& mesh, double x0, double y0, double x1, double y1);

// core::Coarsen over `region` with `levels` (and the QUAD4 method); an error fails the test and gives the
// mesh back unchanged.
core::CoarsenResult CoarsenIn(const core::Mesh& mesh, const core::Region& region, int levels = 1,
                              core::CoarsenOptions::QuadMethod method = core::CoarsenOptions::QuadMethod::kAuto);

// QUAD4 regions: the box [x0, x1] x [y0, y1] and the disc of `radius` around (x, y).
core::Region QuadBox(double x0, double y0, double x1, double y1);
core::Region Disc(double x, double y, double radius);
// The ball of `radius` around (cx, cy, cz) (HEX8).
core::Region SphereRegion(double cx, double cy, double cz, double radius);

// The input cells the region selects (SelectRegion, which must succeed).
std::vector<uint8_t> Selected(const core::Mesh& mesh, const core::Region& region);

// 1 - region cells after / before.
double Drop(const core::CoarsenDiagnostics& d);

// Diagnostics equal apart from wall times (the fields the service carries: CoarsenDiagnostics over the wire).
void ExpectSameDiagnostics(const core::CoarsenDiagnostics& a, const core::CoarsenDiagnostics& b);

}  // namespace meshadapt::testing

#endif  // MESHADAPT_TESTS_TESTING_COARSEN_CHECKS_H_
