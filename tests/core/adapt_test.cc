// SPDX-License-Identifier: Apache-2.0
// Adaptation to a size field in both directions (issue 19): refine where too coarse, coarsen where too fine.
#include "core/adapt.h"

#include <iostream>
#include <memory>

#include "core/adjacency.h"
#include "gtest/gtest.h"
#include "tests/testing/coarsen_checks.h"
#include "tests/testing/mesh_builders.h"
#include "tests/testing/status_matchers.h"

namespace meshadapt::core {
namespace {

using ::meshadapt::testing::CellsInBox;
using ::meshadapt::testing::StatusIs;

TEST(AdaptTest, Grid64FinerLeftQuarterCoarserElsewhere) {
  const Mesh mesh = testing::QuadGrid(64, 64);
  auto field = std::make_shared<SizeField>();
  field->kind = SizeField::Kind::kBox;
  field->lo = {0, 0, 0};
  field->hi = {16, 64, 0};
  field->v_in = 0.4;
  field->v_out = 2.5;
  field->thickness = 0;
  AdaptOptions options;
  options.size_field = field;
  absl::StatusOr<AdaptResult> r = Adapt(mesh, options);
  ASSERT_TRUE(r.ok()) << r.status();
  const AdaptDiagnostics& d = r->diagnostics;
  const double left = static_cast<double>(CellsInBox(r->mesh, 0, 0, 16, 64)) / CellsInBox(mesh, 0, 0, 16, 64);
  const double right = static_cast<double>(CellsInBox(r->mesh, 32, 0, 64, 64)) / CellsInBox(mesh, 32, 0, 64, 64);
  std::cout << "adapt: left quarter x" << left << ", right half x" << right << ", within factor 2 "
            << d.fit_before.within_factor_2 << " -> " << d.fit_after.within_factor_2 << ", rounds "
            << d.rounds.size() << ", min SJ " << d.min_scaled_jacobian_after << "\n";
  // Measured: left quarter x8.90 (the issue asks >= 3), right half x0.25 (<= 0.6), cells within a factor of 2
  // of their target 0% -> 97.0% in 3 rounds, min scaled Jacobian 0.348.
  EXPECT_GE(left, 8.85);
  EXPECT_LE(right, 0.26);
  EXPECT_GE(d.fit_after.within_factor_2, 0.92);
  EXPECT_GE(d.min_scaled_jacobian_after, 0.30);
  EXPECT_TRUE(BuildFacetAdjacency(r->mesh).ok());
  ASSERT_EQ(r->new_cells2old_cells.size(), static_cast<size_t>(r->mesh.ncells()));
}

TEST(AdaptTest, Errors) {
  AdaptOptions options;
  EXPECT_THAT(Adapt(testing::QuadGrid(4, 4), options), StatusIs(absl::StatusCode::kInvalidArgument, "size field"));
}

}  // namespace
}  // namespace meshadapt::core
