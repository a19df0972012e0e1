// SPDX-License-Identifier: Apache-2.0
#include "core/quality.h"

#include <algorithm>
#include <cmath>

#include "core/parallel.h"
#include "core/reference_cell.h"

namespace meshadapt::core {
namespace {

struct Vec3 {
  double x, y, z;
};
Vec3 Sub(const double* a, const double* b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
double Norm(const Vec3& v) { return std::sqrt(v.x * v.x + v.y * v.y + v.z * v.z); }
double Det(const Vec3& a, const Vec3& b, const Vec3& c) {
  return a.x * (b.y * c.z - b.z * c.y) - a.y * (b.x * c.z - b.z * c.x) + a.z * (b.x * c.y - b.y * c.x);
}
double Normalised(double det, double len_product) { return len_product > 0 ? det / len_product : 0.0; }

// Verdict's principal axes of a hex (sum of the four parallel edges per direction), normalised determinant.
double HexCentreJacobian(const double* p[8]) {
  auto axis = [&p](int a0, int a1, int b0, int b1, int c0, int c1, int d0, int d1) {
    Vec3 v = Sub(p[a1], p[a0]);
    const Vec3 w[3] = {Sub(p[b1], p[b0]), Sub(p[c1], p[c0]), Sub(p[d1], p[d0])};
    for (const Vec3& u : w) v = {v.x + u.x, v.y + u.y, v.z + u.z};
    return v;
  };
  const Vec3 xi = axis(0, 1, 3, 2, 4, 5, 7, 6);
  const Vec3 eta = axis(0, 3, 1, 2, 4, 7, 5, 6);
  const Vec3 zeta = axis(0, 4, 1, 5, 2, 6, 3, 7);
  return Normalised(Det(xi, eta, zeta), Norm(xi) * Norm(eta) * Norm(zeta));
}

}  // namespace

void CornerScaledJacobians(const Mesh& mesh, Id c, double* out) {
  const Id* cell = mesh.cell(c);
  auto at = [&mesh, cell](int lv) { return mesh.coords.data() + 3 * static_cast<int64_t>(cell[lv]); };
  if (mesh.cell_type == CellType::kHex8) {
    for (int lc = 0; lc < Hex8::kVerts; ++lc) {
      const auto& n = Hex8::kCorner2Verts[lc];
      const Vec3 a = Sub(at(n[0]), at(lc)), b = Sub(at(n[1]), at(lc)), d = Sub(at(n[2]), at(lc));
      out[lc] = Normalised(Det(a, b, d), Norm(a) * Norm(b) * Norm(d));
    }
  } else {
    for (int lc = 0; lc < Quad4::kVerts; ++lc) {
      const auto& n = Quad4::kCorner2Verts[lc];
      const Vec3 a = Sub(at(n[0]), at(lc)), b = Sub(at(n[1]), at(lc));
      // sqrt of the product, not two hypot calls: this is the smoother's inner loop.
      out[lc] = Normalised(a.x * b.y - a.y * b.x, std::sqrt((a.x * a.x + a.y * a.y) * (b.x * b.x + b.y * b.y)));
    }
  }
}

double ScaledJacobian(const Mesh& mesh, Id c) {
  double corners[8];
  CornerScaledJacobians(mesh, c, corners);
  return ScaledJacobianFromCorners(mesh, c, corners);
}

double ScaledJacobianFromCorners(const Mesh& mesh, Id c, const double* corners) {
  double q = *std::min_element(corners, corners + mesh.verts_per_cell());
  if (mesh.cell_type == CellType::kHex8) {
    const Id* cell = mesh.cell(c);
    const double* p[8];
    for (int lv = 0; lv < 8; ++lv) p[lv] = mesh.coords.data() + 3 * static_cast<int64_t>(cell[lv]);
    q = std::min(q, HexCentreJacobian(p));
  }
  return std::clamp(q, -1.0, 1.0);
}

std::vector<double> ScaledJacobians(const Mesh& mesh, int threads) {
  std::vector<double> q(mesh.ncells());
  ParallelFor(mesh.ncells(), threads, [&](int64_t c) { q[c] = ScaledJacobian(mesh, static_cast<Id>(c)); });
  return q;
}

QualitySummary Summarize(const std::vector<double>& cell_values) {
  QualitySummary s;
  if (cell_values.empty()) return s;
  s.min = s.max = cell_values[0];
  s.min_cell = 0;
  double sum = 0;
  constexpr double kWidth = 2.0 / QualitySummary::kBins;
  for (size_t c = 0; c < cell_values.size(); ++c) {
    const double q = cell_values[c];
    sum += q;
    if (q < s.min) {
      s.min = q;
      s.min_cell = static_cast<Id>(c);
    }
    s.max = std::max(s.max, q);
    const int bin = std::clamp(static_cast<int>(std::floor((q + 1.0) / kWidth)), 0, QualitySummary::kBins - 1);
    ++s.histogram[bin];
  }
  s.mean = sum / static_cast<double>(cell_values.size());
  return s;
}

}  // namespace meshadapt::core
