// SPDX-License-Identifier: Apache-2.0
#include "tests/testing/size_checks.h"

#include <numeric>
#include <utility>

#include "absl/strings/str_format.h"

namespace meshadapt::testing {

std::string SizeShares::ToString() const {
  return absl::StrFormat("%d cells: %.1f%% within 2x, %.1f%% within [0.7, 1.4]; %d masked: %.1f%%, %.1f%%", cells,
                         100 * within_2x, 100 * within_band, masked_cells, 100 * masked_within_2x,
                         100 * masked_within_band);
}

SizeShares MeasureSizeShares(const core::Mesh& input, const core::SizeField& field, const core::Mesh& mesh,
                             const std::vector<core::Id>& cell2input, const std::vector<uint8_t>& input_mask) {
  const std::vector<double> targets = core::TargetSizes(field, input, mesh, cell2input);
  SizeShares s;
  int64_t in2 = 0, band = 0, m_in2 = 0, m_band = 0;
  for (core::Id c = 0; c < mesh.ncells(); ++c) {
    const double r = core::CellSize(mesh, c) / targets[c];
    const bool a = r >= 0.5 && r <= 2.0, b = r >= 0.7 && r <= 1.4;
    ++s.cells;
    in2 += a;
    band += b;
    if (!input_mask.empty() && input_mask[cell2input[c]]) {
      ++s.masked_cells;
      m_in2 += a;
      m_band += b;
    }
  }
  const auto share = [](int64_t k, int64_t n) { return n == 0 ? 0.0 : static_cast<double>(k) / static_cast<double>(n); };
  s.within_2x = share(in2, s.cells);
  s.within_band = share(band, s.cells);
  s.masked_within_2x = share(m_in2, s.masked_cells);
  s.masked_within_band = share(m_band, s.masked_cells);
  return s;
}

core::SizeField MakeThreshold(core::ThresholdField::Source source, std::vector<double> points, double dist_min,
                              double dist_max, double size_min, double size_max, std::array<double, 3> lo,
                              std::array<double, 3> hi) {
  core::SizeField f;
  f.kind = core::SizeField::Kind::kThreshold;
  f.threshold.source = source;
  f.threshold.points = std::move(points);
  f.threshold.lo = lo;
  f.threshold.hi = hi;
  f.threshold.dist_min = dist_min;
  f.threshold.dist_max = dist_max;
  f.threshold.size_min = size_min;
  f.threshold.size_max = size_max;
  return f;
}

SizeShares MeasureInputShares(const core::Mesh& input, const core::SizeField& field) {
  std::vector<core::Id> identity(input.ncells());
  std::iota(identity.begin(), identity.end(), 0);
  return MeasureSizeShares(input, field, input, identity);
}

}  // namespace meshadapt::testing
