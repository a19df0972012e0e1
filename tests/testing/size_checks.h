// SPDX-License-Identifier: Apache-2.0
// How well a coarsened mesh fits a size field, measured independently of the report (core::SizeFit).
#ifndef MESHADAPT_TESTS_TESTING_SIZE_CHECKS_H_
#define MESHADAPT_TESTS_TESTING_SIZE_CHECKS_H_

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "core/ids.h"
#include "core/mesh.h"
#include "core/size_field.h"

namespace meshadapt::testing {

// Per cell of `mesh` (derived from `input` through cell2input): achieved / target size, with the size as
// core::CellSize measures it and the target as core::TargetSizes gives it; the shares within [0.5, 2] and
// within [0.7, 1.4] (MMG's band), over all cells and over the cells made from an input cell with
// input_mask set (empty: none).
struct SizeShares {
  int64_t cells = 0;
  double within_2x = 0, within_band = 0;
  int64_t masked_cells = 0;
  double masked_within_2x = 0, masked_within_band = 0;
  std::string ToString() const;
};
SizeShares MeasureSizeShares(const core::Mesh& input, const core::SizeField& field, const core::Mesh& mesh,
                             const std::vector<core::Id>& cell2input, const std::vector<uint8_t>& input_mask = {});

// A Gmsh Threshold field (core::ThresholdField) on the distance to `points` (x y z each) or, with
// Source::kBox, to the box `lo`-`hi` (points ignored).
core::SizeField MakeThreshold(core::ThresholdField::Source source, std::vector<double> points, double dist_min,
                              double dist_max, double size_min, double size_max, std::array<double, 3> lo = {},
                              std::array<double, 3> hi = {});

// The same for `input` itself (each cell its own provenance).
SizeShares MeasureInputShares(const core::Mesh& input, const core::SizeField& field);

}  // namespace meshadapt::testing

#endif  // MESHADAPT_TESTS_TESTING_SIZE_CHECKS_H_
