// SPDX-License-Identifier: Apache-2.0
// Cell quality: the scaled Jacobian as Sandia's Verdict library defines it, and mesh summaries.
#ifndef MESHADAPT_CORE_QUALITY_H_
#define MESHADAPT_CORE_QUALITY_H_

#include <array>
#include <vector>

#include "core/ids.h"
#include "core/mesh.h"

namespace meshadapt::core {

// Normalised corner Jacobians of cell c: for each corner lc with edge neighbours (a, b[, c]) from
// reference_cell.h kCorner2Verts, det[a-lc, b-lc(, c-lc)] / (|a-lc| |b-lc| (|c-lc|)). QUAD4 uses the z
// component of the 2D cross product, so a clockwise quad is negative. A corner with a zero-length edge
// gives 0. Writes VertsPerCell values to out.
void CornerScaledJacobians(const Mesh& mesh, Id c, double* out);

// Verdict's scaled Jacobian of cell c: the minimum of the corner values above and, for HEX8, the normalised
// Jacobian at the centre (from the three principal axes). 1 for a square or cube, <= 0 for an inverted or
// degenerate cell, in [-1, 1]. Unlike Verdict, a cell with a zero-length edge scores 0, not DBL_MAX, so a
// collapsed cell never looks perfect.
double ScaledJacobian(const Mesh& mesh, Id c);

// The same from the cell's CornerScaledJacobians, already computed (validation has them).
double ScaledJacobianFromCorners(const Mesh& mesh, Id c, const double* corners);

// ncells() values of ScaledJacobian, on up to `threads` threads (core/parallel.h: the same values for any
// count). Precondition: vertex ids in range.
std::vector<double> ScaledJacobians(const Mesh& mesh, int threads = 1);

// Summary of per-cell values in [-1, 1]: min, mean, the cell holding the min, and a histogram of
// kBins equal bins over [-1, 1] (bin i covers [-1 + i*w, -1 + (i+1)*w), the last bin includes 1).
struct QualitySummary {
  static constexpr int kBins = 20;
  double min = 0;
  double mean = 0;
  double max = 0;
  Id min_cell = kNone;
  std::array<int64_t, kBins> histogram{};
};
QualitySummary Summarize(const std::vector<double>& cell_values);

}  // namespace meshadapt::core

#endif  // MESHADAPT_CORE_QUALITY_H_
