// SPDX-License-Identifier: Apache-2.0
#include "core/field_transfer.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <limits>
#include <map>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "core/provenance.h"

namespace meshadapt::core {
namespace {

constexpr int kMaxVerts = 8;

// Reference coordinates of the local vertices (Gmsh / VTK order, reference_cell.h) in [-1, 1]^dim.
constexpr double kQuadRef[4][2] = {{-1, -1}, {1, -1}, {1, 1}, {-1, 1}};
constexpr double kHexRef[8][3] = {{-1, -1, -1}, {1, -1, -1}, {1, 1, -1}, {-1, 1, -1},
                                  {-1, -1, 1},  {1, -1, 1},  {1, 1, 1},  {-1, 1, 1}};

// Shape functions and their reference derivatives at xi.
void Shape(int dim, const double* xi, double* n, double (*dn)[3]) {
  if (dim == 2) {
    for (int a = 0; a < 4; ++a) {
      const double sx = kQuadRef[a][0], sy = kQuadRef[a][1];
      n[a] = 0.25 * (1 + sx * xi[0]) * (1 + sy * xi[1]);
      if (dn != nullptr) {
        dn[a][0] = 0.25 * sx * (1 + sy * xi[1]);
        dn[a][1] = 0.25 * sy * (1 + sx * xi[0]);
        dn[a][2] = 0;
      }
    }
    return;
  }
  for (int a = 0; a < 8; ++a) {
    const double sx = kHexRef[a][0], sy = kHexRef[a][1], sz = kHexRef[a][2];
    const double fx = 1 + sx * xi[0], fy = 1 + sy * xi[1], fz = 1 + sz * xi[2];
    n[a] = 0.125 * fx * fy * fz;
    if (dn != nullptr) {
      dn[a][0] = 0.125 * sx * fy * fz;
      dn[a][1] = 0.125 * sy * fx * fz;
      dn[a][2] = 0.125 * sz * fx * fy;
    }
  }
}

// The cell's vertex coordinates, dim per vertex.
void CellCoords(const Mesh& mesh, Id c, int dim, double (*x)[3]) {
  const Id* v = mesh.cell(c);
  for (int a = 0; a < mesh.verts_per_cell(); ++a) {
    for (int d = 0; d < dim; ++d) x[a][d] = mesh.coords[3 * static_cast<int64_t>(v[a]) + d];
  }
}

// det and inverse of the dim x dim Jacobian j[d][r] = d x_d / d xi_r.
double Invert(int dim, const double (*j)[3], double (*inv)[3]) {
  if (dim == 2) {
    const double det = j[0][0] * j[1][1] - j[0][1] * j[1][0];
    if (det == 0) return 0;
    inv[0][0] = j[1][1] / det;
    inv[0][1] = -j[0][1] / det;
    inv[1][0] = -j[1][0] / det;
    inv[1][1] = j[0][0] / det;
    return det;
  }
  const double det = j[0][0] * (j[1][1] * j[2][2] - j[1][2] * j[2][1]) -
                     j[0][1] * (j[1][0] * j[2][2] - j[1][2] * j[2][0]) +
                     j[0][2] * (j[1][0] * j[2][1] - j[1][1] * j[2][0]);
  if (det == 0) return 0;
  inv[0][0] = (j[1][1] * j[2][2] - j[1][2] * j[2][1]) / det;
  inv[0][1] = (j[0][2] * j[2][1] - j[0][1] * j[2][2]) / det;
  inv[0][2] = (j[0][1] * j[1][2] - j[0][2] * j[1][1]) / det;
  inv[1][0] = (j[1][2] * j[2][0] - j[1][0] * j[2][2]) / det;
  inv[1][1] = (j[0][0] * j[2][2] - j[0][2] * j[2][0]) / det;
  inv[1][2] = (j[0][2] * j[1][0] - j[0][0] * j[1][2]) / det;
  inv[2][0] = (j[1][0] * j[2][1] - j[1][1] * j[2][0]) / det;
  inv[2][1] = (j[0][1] * j[2][0] - j[0][0] * j[2][1]) / det;
  inv[2][2] = (j[0][0] * j[1][1] - j[0][1] * j[1][0]) / det;
  return det;
}

// Position and Jacobian of the cell map at xi (and the inverse Jacobian into `inv`, if given); returns det J.
double MapAt(int dim, int nv, const double (*x)[3], const double* xi, double* p, double (*j)[3],
             double (*inv)[3] = nullptr) {
  double n[kMaxVerts], dn[kMaxVerts][3];
  Shape(dim, xi, n, dn);
  for (int d = 0; d < dim; ++d) {
    p[d] = 0;
    for (int r = 0; r < dim; ++r) j[d][r] = 0;
  }
  for (int a = 0; a < nv; ++a) {
    for (int d = 0; d < dim; ++d) {
      p[d] += n[a] * x[a][d];
      for (int r = 0; r < dim; ++r) j[d][r] += dn[a][r] * x[a][d];
    }
  }
  double local[3][3];
  return Invert(dim, j, inv != nullptr ? inv : local);
}

// Newton on the cell map: the reference coordinates of point q; false when it does not converge.
bool InverseMap(int dim, int nv, const double (*x)[3], const double* q, double* xi) {
  for (int d = 0; d < 3; ++d) xi[d] = 0;
  for (int it = 0; it < 30; ++it) {
    double p[3], j[3][3], inv[3][3];
    if (MapAt(dim, nv, x, xi, p, j, inv) == 0) return false;
    double step = 0;
    for (int r = 0; r < dim; ++r) {
      double s = 0;
      for (int d = 0; d < dim; ++d) s += inv[r][d] * (q[d] - p[d]);
      xi[r] += s;
      step = std::max(step, std::abs(s));
    }
    if (!std::isfinite(step) || std::abs(xi[0]) > 1e6) return false;
    if (step < 1e-14) return true;
  }
  // Converged as far as the arithmetic allows when the residual is round-off against the cell's size.
  double p[3], j[3][3], size = 0, residual = 0;
  MapAt(dim, nv, x, xi, p, j);
  for (int d = 0; d < dim; ++d) {
    residual = std::max(residual, std::abs(p[d] - q[d]));
    for (int r = 0; r < dim; ++r) size = std::max(size, std::abs(j[d][r]));
  }
  return residual <= 1e-10 * size;
}

// How far xi lies outside [-1, 1]^dim (0 inside).
double Outside(int dim, const double* xi) {
  double o = 0;
  for (int d = 0; d < dim; ++d) o = std::max(o, std::abs(xi[d]) - 1);
  return o;
}

// Gauss-Legendre points and weights on [-1, 1].
void Gauss(int n, double* pts, double* wts) {
  if (n == 3) {
    const double a = std::sqrt(0.6);
    pts[0] = -a, pts[1] = 0, pts[2] = a;
    wts[0] = 5.0 / 9, wts[1] = 8.0 / 9, wts[2] = 5.0 / 9;
    return;
  }
  // n == 4
  const double a = std::sqrt(3.0 / 7 - 2.0 / 7 * std::sqrt(1.2));
  const double b = std::sqrt(3.0 / 7 + 2.0 / 7 * std::sqrt(1.2));
  const double wa = (18 + std::sqrt(30.0)) / 36, wb = (18 - std::sqrt(30.0)) / 36;
  pts[0] = -b, pts[1] = -a, pts[2] = a, pts[3] = b;
  wts[0] = wb, wts[1] = wa, wts[2] = wa, wts[3] = wb;
}

// Quadrature points (reference coordinates, weights) of the cell: 4 x 4 for quads, 3 x 3 x 3 for hexes.
struct Rule {
  std::vector<std::array<double, 3>> xi;
  std::vector<double> w;
};
Rule MakeRule(int dim) {
  const int n = dim == 2 ? 4 : 3;
  double p[4], w[4];
  Gauss(n, p, w);
  Rule rule;
  for (int k = 0; k < (dim == 3 ? n : 1); ++k) {
    for (int j = 0; j < n; ++j) {
      for (int i = 0; i < n; ++i) {
        rule.xi.push_back({p[i], p[j], dim == 3 ? p[k] : 0.0});
        rule.w.push_back(w[i] * w[j] * (dim == 3 ? w[k] : 1.0));
      }
    }
  }
  return rule;
}

// Uniform bins over the bounding boxes of a set of cells; a query tries the cells of the point's bin
// (in id order, so ties go the same way every run), then rings of bins around it.
class CellLocator {
 public:
  CellLocator(const Mesh& mesh, const std::vector<Id>& cells) : mesh_(mesh), cells_(cells) {
    dim_ = Dim(mesh.cell_type);
    nv_ = mesh.verts_per_cell();
    if (cells.empty()) return;
    lo_.fill(std::numeric_limits<double>::infinity());
    hi_.fill(-std::numeric_limits<double>::infinity());
    std::vector<std::array<double, 6>> boxes(cells.size());
    double size_sum = 0;
    for (size_t i = 0; i < cells.size(); ++i) {
      auto& b = boxes[i];
      for (int d = 0; d < 3; ++d) b[d] = std::numeric_limits<double>::infinity(), b[3 + d] = -b[d];
      const Id* v = mesh.cell(cells[i]);
      for (int a = 0; a < nv_; ++a) {
        for (int d = 0; d < dim_; ++d) {
          const double c = mesh.coords[3 * static_cast<int64_t>(v[a]) + d];
          b[d] = std::min(b[d], c);
          b[3 + d] = std::max(b[3 + d], c);
        }
      }
      double size = 0;
      for (int d = 0; d < dim_; ++d) {
        lo_[d] = std::min(lo_[d], b[d]);
        hi_[d] = std::max(hi_[d], b[3 + d]);
        size = std::max(size, b[3 + d] - b[d]);
      }
      size_sum += size;
    }
    // Cell boxes, grown by a little, so most candidates are rejected without Newton.
    boxes_.resize(cells.size());
    for (size_t i = 0; i < cells.size(); ++i) {
      auto& b = boxes[i];
      double pad = 0;
      for (int d = 0; d < dim_; ++d) pad = std::max(pad, b[3 + d] - b[d]);
      pad *= 1e-6;
      for (int d = 0; d < 3; ++d) {
        boxes_[i][d] = d < dim_ ? b[d] - pad : -std::numeric_limits<double>::infinity();
        boxes_[i][3 + d] = d < dim_ ? b[3 + d] + pad : std::numeric_limits<double>::infinity();
      }
    }
    const double h = std::max(size_sum / static_cast<double>(cells.size()), 1e-300);
    int64_t total = 1;
    for (int d = 0; d < 3; ++d) {
      n_[d] = 1;
      if (d < dim_) {
        const double want = std::ceil((hi_[d] - lo_[d]) / h);
        n_[d] = static_cast<int>(std::clamp(want, 1.0, 2048.0));
      }
      total *= n_[d];
    }
    while (total > 4 * static_cast<int64_t>(cells.size()) + 8) {  // keep the bins O(cells)
      total = 1;
      for (int d = 0; d < dim_; ++d) n_[d] = std::max(1, n_[d] / 2), total *= n_[d];
    }
    for (int d = 0; d < dim_; ++d) inv_h_[d] = n_[d] / std::max(hi_[d] - lo_[d], 1e-300);
    // (bin, cell index) pairs, sorted: CSR by bin.
    std::vector<std::pair<int64_t, Id>> pairs;
    for (size_t i = 0; i < cells.size(); ++i) {
      int b0[3], b1[3];
      for (int d = 0; d < 3; ++d) {
        b0[d] = d < dim_ ? Bin(d, boxes[i][d]) : 0;
        b1[d] = d < dim_ ? Bin(d, boxes[i][3 + d]) : 0;
      }
      for (int k = b0[2]; k <= b1[2]; ++k) {
        for (int j = b0[1]; j <= b1[1]; ++j) {
          for (int ii = b0[0]; ii <= b1[0]; ++ii) pairs.push_back({Flat(ii, j, k), static_cast<Id>(i)});
        }
      }
    }
    std::sort(pairs.begin(), pairs.end());
    offsets_.assign(static_cast<size_t>(total) + 1, 0);
    bin_cells_.resize(pairs.size());
    for (size_t p = 0; p < pairs.size(); ++p) {
      ++offsets_[static_cast<size_t>(pairs[p].first) + 1];
      bin_cells_[p] = pairs[p].second;
    }
    for (size_t b = 1; b < offsets_.size(); ++b) offsets_[b] += offsets_[b - 1];
  }

  // The cell containing q, or the one it is least outside of (extrapolated: inside = false). `hint`: an
  // index into the cells to try first (the previous answer for a nearby point), updated; null for none.
  void Locate(const double* q, Id* cell, double* xi, bool* inside, Id* hint = nullptr) const {
    *cell = kNone;
    *inside = false;
    if (cells_.empty()) return;
    auto try_inside = [&](Id cell_index) {
      const auto& b = boxes_[cell_index];
      for (int d = 0; d < dim_; ++d) {
        if (q[d] < b[d] || q[d] > b[3 + d]) return false;
      }
      double x[kMaxVerts][3], t[3];
      CellCoords(mesh_, cells_[cell_index], dim_, x);
      if (!InverseMap(dim_, nv_, x, q, t) || Outside(dim_, t) > 1e-9) return false;
      *cell = cells_[cell_index];
      for (int d = 0; d < 3; ++d) xi[d] = t[d];
      *inside = true;
      if (hint != nullptr) *hint = cell_index;
      return true;
    };
    if (hint != nullptr && *hint != kNone && try_inside(*hint)) return;
    {
      // The point's own bin: the cells whose box holds it, in id order.
      int c[3] = {0, 0, 0};
      for (int d = 0; d < dim_; ++d) c[d] = Bin(d, q[d]);
      const int64_t b = Flat(c[0], c[1], c[2]);
      for (int64_t p = offsets_[b]; p < offsets_[b + 1]; ++p) {
        if (try_inside(bin_cells_[p])) return;
      }
    }
    int c[3] = {0, 0, 0};
    for (int d = 0; d < dim_; ++d) c[d] = Bin(d, q[d]);
    double best = std::numeric_limits<double>::infinity();
    const int max_ring = std::max({n_[0], n_[1], n_[2]});
    int found_ring = -1;
    for (int r = 0; r <= max_ring; ++r) {
      for (int k = c[2] - r; k <= c[2] + r; ++k) {
        for (int j = c[1] - r; j <= c[1] + r; ++j) {
          for (int i = c[0] - r; i <= c[0] + r; ++i) {
            if (i < 0 || j < 0 || k < 0 || i >= n_[0] || j >= n_[1] || k >= n_[2]) continue;
            if (std::max({std::abs(i - c[0]), std::abs(j - c[1]), std::abs(k - c[2])}) != r) continue;
            const int64_t b = Flat(i, j, k);
            for (int64_t p = offsets_[b]; p < offsets_[b + 1]; ++p) {
              const Id cell_index = bin_cells_[p];
              double x[kMaxVerts][3], t[3];
              CellCoords(mesh_, cells_[cell_index], dim_, x);
              if (!InverseMap(dim_, nv_, x, q, t)) continue;
              const double o = Outside(dim_, t);
              if (o <= 1e-9) {  // inside: the first (lowest ring, bin and id) wins
                *cell = cells_[cell_index];
                for (int d = 0; d < 3; ++d) xi[d] = t[d];
                *inside = true;
                return;
              }
              if (o < best) {
                best = o;
                *cell = cells_[cell_index];
                for (int d = 0; d < 3; ++d) xi[d] = t[d];
              }
            }
          }
        }
      }
      if (*cell != kNone && found_ring < 0) found_ring = r;
      if (found_ring >= 0 && r >= found_ring + 1) return;  // one more ring for a nearer cell
    }
  }

 private:
  int Bin(int d, double x) const {
    const double t = (x - lo_[d]) * inv_h_[d];
    if (!(t > 0)) return 0;
    return std::min(n_[d] - 1, static_cast<int>(t));
  }
  int64_t Flat(int i, int j, int k) const { return (static_cast<int64_t>(k) * n_[1] + j) * n_[0] + i; }

  const Mesh& mesh_;
  const std::vector<Id>& cells_;
  int dim_ = 2, nv_ = 4;
  std::array<double, 3> lo_{}, hi_{};
  double inv_h_[3] = {1, 1, 1};
  int n_[3] = {1, 1, 1};
  std::vector<int64_t> offsets_;
  std::vector<Id> bin_cells_;
  std::vector<std::array<double, 6>> boxes_;  // per cell: lo, hi (padded)
};

bool SameBits(const double* a, const double* b, int n) {
  for (int i = 0; i < n; ++i) {
    if (std::memcmp(&a[i], &b[i], sizeof(double)) != 0) return false;
  }
  return true;
}

// Interpolates `values` (components per node) of `mesh` in cell c at xi into out.
void Interpolate(const Mesh& mesh, Id c, const double* xi, absl::Span<const double> values, int components,
                 double* out) {
  const int dim = Dim(mesh.cell_type);
  double n[kMaxVerts];
  Shape(dim, xi, n, nullptr);
  const Id* v = mesh.cell(c);
  // Relative to the first vertex's value, so a constant comes out exactly.
  for (int k = 0; k < components; ++k) {
    const double ref = values[static_cast<int64_t>(v[0]) * components + k];
    double sum = 0;
    for (int a = 1; a < mesh.verts_per_cell(); ++a) {
      sum += n[a] * (values[static_cast<int64_t>(v[a]) * components + k] - ref);
    }
    out[k] = ref + sum;
  }
}

absl::Status CheckFinite(absl::Span<const double> values, int components, const char* what) {
  for (size_t i = 0; i < values.size(); ++i) {
    if (!std::isfinite(values[i])) {
      return absl::InvalidArgumentError(absl::StrFormat("field value of %s %d (component %d) is %f", what,
                                                        static_cast<int64_t>(i) / components,
                                                        static_cast<int>(i % components), values[i]));
    }
  }
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<FieldTransfer> FieldTransfer::Build(const Mesh& input, const Mesh& output,
                                                   const std::vector<Id>& old_verts2new_verts,
                                                   const std::vector<Id>& new_cells2old_cells) {
  if (input.cell_type != output.cell_type) {
    return absl::InvalidArgumentError("field transfer: input and output meshes have different cell types");
  }
  if (old_verts2new_verts.size() != static_cast<size_t>(input.nverts())) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "field transfer: input_node map has %d entries for %d input nodes", old_verts2new_verts.size(),
        input.nverts()));
  }
  if (new_cells2old_cells.size() != static_cast<size_t>(output.ncells())) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "field transfer: input_cell map has %d entries for %d output cells", new_cells2old_cells.size(),
        output.ncells()));
  }
  for (Id i = 0; i < input.nverts(); ++i) {
    const Id n = old_verts2new_verts[i];
    if (n != kNone && (n < 0 || n >= output.nverts())) {
      return absl::InvalidArgumentError(
          absl::StrFormat("field transfer: input node %d maps to output node %d of %d", i, n, output.nverts()));
    }
  }
  for (Id c = 0; c < output.ncells(); ++c) {
    const Id s = new_cells2old_cells[c];
    if (s < 0 || s >= input.ncells()) {
      return absl::InvalidArgumentError(
          absl::StrFormat("field transfer: output cell %d comes from input cell %d of %d", c, s, input.ncells()));
    }
  }

  FieldTransfer t;
  t.input_ = &input;
  t.output_ = &output;
  t.ninput_verts_ = input.nverts();
  t.ninput_cells_ = input.ncells();
  t.noutput_verts_ = output.nverts();
  t.noutput_cells_ = output.ncells();
  const int dim = Dim(input.cell_type), nv = input.verts_per_cell();

  // Unmoved nodes: the smallest input node that became the output node without moving.
  t.node_source_.assign(output.nverts(), kNone);
  for (Id i = 0; i < input.nverts(); ++i) {
    const Id n = old_verts2new_verts[i];
    if (n == kNone || t.node_source_[n] != kNone) continue;
    if (SameBits(&input.coords[3 * static_cast<int64_t>(i)], &output.coords[3 * static_cast<int64_t>(n)], dim)) {
      t.node_source_[n] = i;
    }
  }
  // Unchanged cells (core::ChangedCells, what --quality-field marks): copied from their source cell.
  const std::vector<uint8_t> changed = ChangedCells(input, output, old_verts2new_verts, new_cells2old_cells);
  t.cell_source_.assign(output.ncells(), kNone);
  std::vector<uint8_t> input_kept(input.ncells(), 0);
  for (Id c = 0; c < output.ncells(); ++c) {
    const Id s = new_cells2old_cells[c];
    if (!changed[c] && !input_kept[s]) {
      t.cell_source_[c] = s;
      input_kept[s] = 1;
    } else {
      t.changed_out_.push_back(c);
    }
  }
  for (Id s = 0; s < input.ncells(); ++s) {
    if (!input_kept[s]) t.changed_in_.push_back(s);
  }

  const Rule rule = MakeRule(dim);
  t.changed_in_volume_.reserve(t.changed_in_.size());
  for (Id s : t.changed_in_) {
    double x[kMaxVerts][3], p[3], j[3][3];
    CellCoords(input, s, dim, x);
    double v = 0;
    for (size_t q = 0; q < rule.w.size(); ++q) v += std::abs(MapAt(dim, nv, x, rule.xi[q].data(), p, j)) * rule.w[q];
    t.changed_in_volume_.push_back(v);
  }

  const CellLocator locator(input, t.changed_in_);
  Id hint = kNone;  // consecutive queries lie near each other: the last cell found is tried first
  for (Id n = 0; n < output.nverts(); ++n) {
    if (t.node_source_[n] != kNone) continue;
    Location at;
    locator.Locate(&output.coords[3 * static_cast<int64_t>(n)], &at.cell, at.xi, &at.inside, &hint);
    if (at.cell == kNone) {
      return absl::InternalError(absl::StrFormat("field transfer: output node %d lies in no input cell", n));
    }
    t.located_node_.push_back(n);
    t.node_at_.push_back(at);
  }
  t.qp_offsets_.reserve(t.changed_out_.size() + 1);
  t.qp_offsets_.push_back(0);
  t.changed_out_volume_.reserve(t.changed_out_.size());
  for (Id c : t.changed_out_) {
    double x[kMaxVerts][3];
    CellCoords(output, c, dim, x);
    double v = 0;
    for (size_t q = 0; q < rule.w.size(); ++q) {
      double p[3] = {0, 0, 0}, j[3][3];
      QuadPoint qp;
      qp.weight = std::abs(MapAt(dim, nv, x, rule.xi[q].data(), p, j)) * rule.w[q];
      locator.Locate(p, &qp.at.cell, qp.at.xi, &qp.at.inside, &hint);
      if (qp.at.cell == kNone) {
        return absl::InternalError(absl::StrFormat("field transfer: output cell %d lies in no input cell", c));
      }
      v += qp.weight;
      t.qp_.push_back(qp);
    }
    t.qp_offsets_.push_back(static_cast<int64_t>(t.qp_.size()));
    t.changed_out_volume_.push_back(v);
  }
  return t;
}

absl::StatusOr<std::vector<double>> FieldTransfer::PointField(absl::Span<const double> values, int components,
                                                              FieldTransferReport* report) const {
  if (components < 1 || values.size() != static_cast<size_t>(ninput_verts_) * components) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "point field has %d values for %d input nodes x %d components", values.size(), ninput_verts_, components));
  }
  if (absl::Status s = CheckFinite(values, components, "node"); !s.ok()) return s;
  std::vector<double> out(static_cast<size_t>(noutput_verts_) * components, 0.0);
  FieldTransferReport r;
  for (Id n = 0; n < noutput_verts_; ++n) {
    const Id s = node_source_[n];
    if (s == kNone) continue;
    for (int k = 0; k < components; ++k) {
      out[static_cast<size_t>(n) * components + k] = values[static_cast<size_t>(s) * components + k];
    }
  }
  for (size_t i = 0; i < located_node_.size(); ++i) {
    const Location& at = node_at_[i];
    Interpolate(*input_, at.cell, at.xi, values, components, &out[static_cast<size_t>(located_node_[i]) * components]);
    if (!at.inside) ++r.extrapolated;
  }
  if (report != nullptr) {
    // Integrals of the interpolated field over the changed part, before and after.
    const int dim = Dim(input_->cell_type), nv = input_->verts_per_cell();
    const Rule rule = MakeRule(dim);
    auto integrate = [&](const Mesh& mesh, const std::vector<Id>& cells, absl::Span<const double> f) {
      double sum = 0;
      std::vector<double> val(components);
      for (Id c : cells) {
        double x[kMaxVerts][3], p[3], j[3][3];
        CellCoords(mesh, c, dim, x);
        for (size_t q = 0; q < rule.w.size(); ++q) {
          const double w = std::abs(MapAt(dim, nv, x, rule.xi[q].data(), p, j)) * rule.w[q];
          Interpolate(mesh, c, rule.xi[q].data(), f, components, val.data());
          for (int k = 0; k < components; ++k) sum += w * val[k];
        }
      }
      return sum;
    };
    for (double v : changed_in_volume_) r.volume_before += v;
    for (double v : changed_out_volume_) r.volume_after += v;
    r.integral_before = integrate(*input_, changed_in_, values);
    r.integral_after = integrate(*output_, changed_out_, out);
    for (Id n = 0; n < noutput_verts_; ++n) {
      const Id s = node_source_[n];
      if (s == kNone) continue;
      for (int k = 0; k < components; ++k) {
        r.max_change_unmoved =
            std::max(r.max_change_unmoved, std::abs(out[static_cast<size_t>(n) * components + k] -
                                                    values[static_cast<size_t>(s) * components + k]));
      }
    }
    *report = r;
  }
  return out;
}

absl::StatusOr<std::vector<double>> FieldTransfer::CellField(absl::Span<const double> values, int components,
                                                             CellFieldKind kind, FieldTransferReport* report) const {
  if (components < 1 || values.size() != static_cast<size_t>(ninput_cells_) * components) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "cell field has %d values for %d input cells x %d components", values.size(), ninput_cells_, components));
  }
  if (absl::Status s = CheckFinite(values, components, "cell"); !s.ok()) return s;
  if (kind == CellFieldKind::kCategorical) {
    if (components != 1) return absl::InvalidArgumentError("a categorical cell field has one component");
    for (size_t i = 0; i < values.size(); ++i) {
      if (values[i] != std::floor(values[i])) {
        return absl::InvalidArgumentError(
            absl::StrFormat("categorical field value of cell %d is %g, not an integer", i, values[i]));
      }
    }
  }
  std::vector<double> out(static_cast<size_t>(noutput_cells_) * components, 0.0);
  for (Id c = 0; c < noutput_cells_; ++c) {
    const Id s = cell_source_[c];
    if (s == kNone) continue;
    for (int k = 0; k < components; ++k) {
      out[static_cast<size_t>(c) * components + k] = values[static_cast<size_t>(s) * components + k];
    }
  }
  FieldTransferReport r;
  std::vector<double> before(components, 0.0), after(components, 0.0);
  for (size_t i = 0; i < changed_in_.size(); ++i) {
    for (int k = 0; k < components; ++k) {
      before[k] += changed_in_volume_[i] * values[static_cast<size_t>(changed_in_[i]) * components + k];
    }
  }
  for (size_t i = 0; i < changed_out_.size(); ++i) {
    double* o = &out[static_cast<size_t>(changed_out_[i]) * components];
    const int64_t q0 = qp_offsets_[i], q1 = qp_offsets_[i + 1];
    for (int64_t q = q0; q < q1; ++q) r.extrapolated += qp_[q].at.inside ? 0 : 1;
    if (kind == CellFieldKind::kCategorical) {
      std::map<double, double> cover;  // value -> volume; ordered, so ties go to the smallest value
      for (int64_t q = q0; q < q1; ++q) cover[values[qp_[q].at.cell]] += qp_[q].weight;
      double best = -1;
      for (const auto& [v, w] : cover) {
        if (w > best) best = w, o[0] = v;
      }
      continue;
    }
    for (int k = 0; k < components; ++k) {
      // Relative to the first point's value, so a constant field gives that constant exactly.
      const double ref = values[static_cast<size_t>(qp_[q0].at.cell) * components + k];
      double sum = 0;
      for (int64_t q = q0; q < q1; ++q) {
        sum += qp_[q].weight * (values[static_cast<size_t>(qp_[q].at.cell) * components + k] - ref);
      }
      o[k] = ref + sum / changed_out_volume_[i];
    }
  }
  if (kind == CellFieldKind::kConservative && !changed_out_.empty()) {
    double volume = 0;
    for (double v : changed_out_volume_) volume += v;
    for (int k = 0; k < components; ++k) {
      double now = 0, scale = 0;
      for (size_t i = 0; i < changed_out_.size(); ++i) {
        const double v = out[static_cast<size_t>(changed_out_[i]) * components + k];
        now += changed_out_volume_[i] * v;
        scale = std::max(scale, std::abs(v));
      }
      const double shift = (before[k] - now) / volume;
      // A shift at the round-off of the sums would only move a constant off its value.
      const double roundoff = 4 * std::numeric_limits<double>::epsilon() *
                              static_cast<double>(changed_in_.size() + changed_out_.size()) * scale;
      if (std::abs(shift) <= roundoff) continue;
      for (Id c : changed_out_) out[static_cast<size_t>(c) * components + k] += shift;
    }
  }
  for (size_t i = 0; i < changed_out_.size(); ++i) {
    for (int k = 0; k < components; ++k) {
      after[k] += changed_out_volume_[i] * out[static_cast<size_t>(changed_out_[i]) * components + k];
    }
  }
  if (report != nullptr) {
    for (int k = 0; k < components; ++k) r.integral_before += before[k], r.integral_after += after[k];
    for (double v : changed_in_volume_) r.volume_before += v;
    for (double v : changed_out_volume_) r.volume_after += v;
    for (Id c = 0; c < noutput_cells_; ++c) {
      const Id s = cell_source_[c];
      if (s == kNone) continue;
      for (int k = 0; k < components; ++k) {
        r.max_change_unmoved = std::max(r.max_change_unmoved, std::abs(out[static_cast<size_t>(c) * components + k] -
                                                                       values[static_cast<size_t>(s) * components + k]));
      }
    }
    *report = r;
  }
  return out;
}

absl::Status CheckField(const Field& field, Id nverts, Id ncells) {
  auto error = [&](const std::string& what) {
    return absl::InvalidArgumentError(absl::StrCat("field '", field.name, "': ", what));
  };
  if (field.name.empty()) return absl::InvalidArgumentError("a field has no name");
  if (field.components < 1 || field.components > 9) {
    return error(absl::StrCat(field.components, " components; give 1 to 9"));
  }
  const bool point = field.association == FieldAssociation::kPoint;
  const size_t want = static_cast<size_t>(field.components) * static_cast<size_t>(point ? nverts : ncells);
  if (field.values.size() != want) {
    return error(absl::StrCat(field.values.size(), " values for ", point ? nverts : ncells, point ? " nodes" : " cells",
                              " x ", field.components, " components"));
  }
  if (absl::Status s = CheckFinite(field.values, field.components, point ? "node" : "cell"); !s.ok()) {
    return error(std::string(s.message()));
  }
  if (!point && field.kind == CellFieldKind::kCategorical) {
    if (field.components != 1) return error("a categorical field has one component");
    for (size_t i = 0; i < field.values.size(); ++i) {
      if (field.values[i] != std::floor(field.values[i])) {
        return error(absl::StrFormat("categorical field value of cell %d is %g, not an integer", i, field.values[i]));
      }
    }
  }
  return absl::OkStatus();
}

absl::StatusOr<std::vector<Field>> TransferFields(const FieldTransfer& transfer, const std::vector<Field>& fields,
                                                  std::vector<FieldTransferReport>* reports) {
  std::vector<Field> out;
  out.reserve(fields.size());
  if (reports != nullptr) reports->assign(fields.size(), FieldTransferReport{});
  for (size_t i = 0; i < fields.size(); ++i) {
    const Field& f = fields[i];
    FieldTransferReport* report = reports != nullptr ? &(*reports)[i] : nullptr;
    absl::StatusOr<std::vector<double>> values =
        f.association == FieldAssociation::kPoint ? transfer.PointField(f.values, f.components, report)
                                                  : transfer.CellField(f.values, f.components, f.kind, report);
    if (!values.ok()) {
      return absl::Status(values.status().code(), absl::StrCat("field '", f.name, "': ", values.status().message()));
    }
    Field moved = f;
    moved.values = *std::move(values);
    out.push_back(std::move(moved));
  }
  return out;
}

}  // namespace meshadapt::core
