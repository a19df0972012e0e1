// SPDX-License-Identifier: Apache-2.0
#include "core/size_field.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <numeric>
#include <queue>
#include <string>
#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "core/adjacency.h"
#include "core/reference_cell.h"

namespace meshadapt::core {
namespace {

using Vec = std::array<double, 3>;

Vec Sub(const Vec& a, const Vec& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
double Dot(const Vec& a, const Vec& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
Vec Cross(const Vec& a, const Vec& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}

Vec Point(const Mesh& mesh, Id v) {
  const double* p = &mesh.coords[3 * static_cast<int64_t>(v)];
  return {p[0], p[1], p[2]};
}

Vec Centroid(const Mesh& mesh, Id c) {
  Vec x{};
  const int k = mesh.verts_per_cell();
  for (int i = 0; i < k; ++i) {
    const Vec p = Point(mesh, mesh.cell(c)[i]);
    for (int d = 0; d < 3; ++d) x[d] += p[d] / k;
  }
  return x;
}

// Euclidean distance from x to the box [lo, hi] over the first `dim` axes; 0 inside.
double BoxDistance(const Vec& x, const Vec& lo, const Vec& hi, int dim) {
  double d2 = 0;
  for (int k = 0; k < dim; ++k) {
    const double e = x[k] < lo[k] ? lo[k] - x[k] : x[k] > hi[k] ? x[k] - hi[k] : 0.0;
    d2 += e * e;
  }
  return std::sqrt(d2);
}

double PointDistance(const Vec& x, const Vec& p, int dim) {
  double d2 = 0;
  for (int k = 0; k < dim; ++k) d2 += (x[k] - p[k]) * (x[k] - p[k]);
  return std::sqrt(d2);
}

double SegmentDistance(const Vec& x, const Vec& a, const Vec& b, int dim) {
  Vec ab = Sub(b, a), ax = Sub(x, a);
  if (dim == 2) ab[2] = ax[2] = 0;
  const double len2 = Dot(ab, ab);
  const double t = len2 > 0 ? std::clamp(Dot(ax, ab) / len2, 0.0, 1.0) : 0.0;
  const Vec q = {a[0] + t * ab[0], a[1] + t * ab[1], a[2] + t * ab[2]};
  return PointDistance(x, q, dim);
}

// Closest point on triangle abc (Ericson, Real-Time Collision Detection, 5.1.5).
double TriangleDistance(const Vec& p, const Vec& a, const Vec& b, const Vec& c) {
  const Vec ab = Sub(b, a), ac = Sub(c, a), ap = Sub(p, a);
  const double d1 = Dot(ab, ap), d2 = Dot(ac, ap);
  if (d1 <= 0 && d2 <= 0) return PointDistance(p, a, 3);
  const Vec bp = Sub(p, b);
  const double d3 = Dot(ab, bp), d4 = Dot(ac, bp);
  if (d3 >= 0 && d4 <= d3) return PointDistance(p, b, 3);
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return SegmentDistance(p, a, b, 3);
  const Vec cp = Sub(p, c);
  const double d5 = Dot(ab, cp), d6 = Dot(ac, cp);
  if (d6 >= 0 && d5 <= d6) return PointDistance(p, c, 3);
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return SegmentDistance(p, a, c, 3);
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && d4 - d3 >= 0 && d5 - d6 >= 0) return SegmentDistance(p, b, c, 3);
  const Vec n = Cross(ab, ac);
  const double n2 = Dot(n, n);
  if (n2 <= 0) return std::min({SegmentDistance(p, a, b, 3), SegmentDistance(p, a, c, 3)});
  return std::abs(Dot(ap, n)) / std::sqrt(n2);
}

// The Threshold source as primitives (points, segments or triangles) in a uniform bucket grid, so a
// distance query looks at the buckets near the point only (rings around it until nothing closer can exist,
// or until past dist_max, beyond which the field is constant).
class DistanceSource {
 public:
  DistanceSource(const ThresholdField& t, const Mesh& input, int dim) : dim_(dim) {
    if (t.source == ThresholdField::Source::kPoints) {
      per_ = 1;
      for (size_t i = 0; i + 2 < t.points.size(); i += 3) prims_.push_back({t.points[i], t.points[i + 1], t.points[i + 2]});
    } else {
      const int fv = VertsPerFacet(input.cell_type);
      for (size_t f = 0; f + fv <= t.facet_nodes.size(); f += fv) {
        if (fv == 2) {
          prims_.push_back(Point(input, t.facet_nodes[f]));
          prims_.push_back(Point(input, t.facet_nodes[f + 1]));
        } else {
          for (int tri : {1, 2}) {  // (0, 1, 2) and (0, 2, 3)
            prims_.push_back(Point(input, t.facet_nodes[f]));
            prims_.push_back(Point(input, t.facet_nodes[f + tri]));
            prims_.push_back(Point(input, t.facet_nodes[f + tri + 1]));
          }
        }
      }
      per_ = fv == 2 ? 2 : 3;
    }
    if (dim_ == 2) {
      for (Vec& p : prims_) p[2] = 0;
    }
    cutoff_ = t.dist_max;
    Build();
  }

  // Distance to the nearest primitive; any value > cutoff_ once it is known to exceed it.
  double Distance(const Vec& x) const {
    const int64_t n = static_cast<int64_t>(prims_.size()) / per_;
    if (n == 0) return std::numeric_limits<double>::infinity();
    std::array<int64_t, 3> b{};
    for (int k = 0; k < 3; ++k) b[k] = std::clamp<int64_t>(static_cast<int64_t>(std::floor((x[k] - lo_[k]) / cell_)), 0, dims_[k] - 1);
    double best = std::numeric_limits<double>::infinity();
    const int64_t max_ring = std::max({dims_[0], dims_[1], dims_[2]});
    for (int64_t r = 0; r <= max_ring; ++r) {
      std::array<int64_t, 3> lo, hi;
      for (int k = 0; k < 3; ++k) {
        lo[k] = std::max<int64_t>(0, b[k] - r);
        hi[k] = std::min<int64_t>(dims_[k] - 1, b[k] + r);
      }
      for (int64_t k = lo[2]; k <= hi[2]; ++k) {
        for (int64_t j = lo[1]; j <= hi[1]; ++j) {
          for (int64_t i = lo[0]; i <= hi[0]; ++i) {
            // Only the shell of the ring: the inside was searched before.
            if (std::max({std::abs(i - b[0]), std::abs(j - b[1]), std::abs(k - b[2])}) != r) continue;
            const int64_t bucket = i + dims_[0] * (j + dims_[1] * k);
            for (int64_t q = bucket_offsets_[bucket]; q < bucket_offsets_[bucket + 1]; ++q) {
              best = std::min(best, PrimDistance(x, bucket_items_[q]));
            }
          }
        }
      }
      // Anything in a bucket beyond ring r is at least r cells away.
      if (best <= static_cast<double>(r) * cell_ || static_cast<double>(r) * cell_ > cutoff_) break;
    }
    return best;
  }

 private:
  double PrimDistance(const Vec& x, int64_t i) const {
    const Vec* p = &prims_[static_cast<size_t>(i * per_)];
    if (per_ == 1) return PointDistance(x, p[0], dim_);
    if (per_ == 2) return SegmentDistance(x, p[0], p[1], dim_);
    return TriangleDistance(x, p[0], p[1], p[2]);
  }

  void Build() {
    const int64_t n = static_cast<int64_t>(prims_.size()) / per_;
    Vec lo = {1e300, 1e300, 1e300}, hi = {-1e300, -1e300, -1e300};
    for (const Vec& p : prims_) {
      for (int k = 0; k < 3; ++k) {
        lo[k] = std::min(lo[k], p[k]);
        hi[k] = std::max(hi[k], p[k]);
      }
    }
    if (n == 0) lo = hi = Vec{};
    lo_ = lo;
    double extent = 0;
    for (int k = 0; k < 3; ++k) extent = std::max(extent, hi[k] - lo[k]);
    // About one primitive per bucket, at most 10^6 buckets.
    const double per_axis = std::min(std::ceil(std::pow(static_cast<double>(std::max<int64_t>(n, 1)), 1.0 / dim_)),
                                     dim_ == 2 ? 1000.0 : 100.0);
    cell_ = extent > 0 ? extent / per_axis : 1.0;
    for (int k = 0; k < 3; ++k) dims_[k] = static_cast<int64_t>(std::floor((hi[k] - lo[k]) / cell_)) + 1;
    const int64_t nb = dims_[0] * dims_[1] * dims_[2];
    // Each primitive goes into every bucket its bounding box touches.
    std::vector<std::pair<int64_t, int64_t>> entries;
    for (int64_t i = 0; i < n; ++i) {
      std::array<int64_t, 3> blo{}, bhi{};
      for (int k = 0; k < 3; ++k) {
        double a = 1e300, z = -1e300;
        for (int v = 0; v < per_; ++v) {
          a = std::min(a, prims_[static_cast<size_t>(i * per_ + v)][k]);
          z = std::max(z, prims_[static_cast<size_t>(i * per_ + v)][k]);
        }
        blo[k] = std::clamp<int64_t>(static_cast<int64_t>(std::floor((a - lo_[k]) / cell_)), 0, dims_[k] - 1);
        bhi[k] = std::clamp<int64_t>(static_cast<int64_t>(std::floor((z - lo_[k]) / cell_)), 0, dims_[k] - 1);
      }
      for (int64_t k = blo[2]; k <= bhi[2]; ++k) {
        for (int64_t j = blo[1]; j <= bhi[1]; ++j) {
          for (int64_t ii = blo[0]; ii <= bhi[0]; ++ii) entries.emplace_back(ii + dims_[0] * (j + dims_[1] * k), i);
        }
      }
    }
    bucket_offsets_.assign(static_cast<size_t>(nb) + 1, 0);
    for (const auto& [bucket, i] : entries) ++bucket_offsets_[bucket + 1];
    for (int64_t b = 0; b < nb; ++b) bucket_offsets_[b + 1] += bucket_offsets_[b];
    bucket_items_.resize(entries.size());
    std::vector<int64_t> at(bucket_offsets_.begin(), bucket_offsets_.end() - 1);
    for (const auto& [bucket, i] : entries) bucket_items_[at[bucket]++] = i;
  }

  int dim_;
  int per_ = 1;
  std::vector<Vec> prims_;
  double cutoff_ = 0;
  Vec lo_{};
  double cell_ = 1;
  std::array<int64_t, 3> dims_{1, 1, 1};
  std::vector<int64_t> bucket_offsets_, bucket_items_;
};

double ThresholdValue(const ThresholdField& t, double d) {
  if (!(t.dist_max > t.dist_min)) return d <= t.dist_min ? t.size_min : t.size_max;
  const double r = std::clamp((d - t.dist_min) / (t.dist_max - t.dist_min), 0.0, 1.0);
  if (t.sigmoid) {
    const double s = std::exp(12 * r - 6) / (1 + std::exp(12 * r - 6));
    return t.size_min * (1 - s) + t.size_max * s;
  }
  return t.size_min * (1 - r) + t.size_max * r;
}

// A step or a linear ramp over `thickness` outside the shape, d the distance outside it.
double InOut(double v_in, double v_out, double thickness, double d) {
  if (thickness > 0 && d <= thickness) return v_in + (d / thickness) * (v_out - v_in);
  return v_out;
}

absl::Status CheckSize(absl::string_view what, double v) {
  if (std::isfinite(v) && v > 0) return absl::OkStatus();
  return absl::InvalidArgumentError(absl::StrCat("size_field.", what, " = ", v, " must be finite and positive"));
}

absl::Status CheckFinite(absl::string_view what, double v) {
  if (std::isfinite(v)) return absl::OkStatus();
  return absl::InvalidArgumentError(absl::StrCat("size_field.", what, " = ", v, " is not finite"));
}

absl::Status CheckBox(absl::string_view prefix, const Vec& lo, const Vec& hi, int dim) {
  for (int k = 0; k < dim; ++k) {
    if (absl::Status s = CheckFinite(absl::StrCat(prefix, "lo[", k, "]"), lo[k]); !s.ok()) return s;
    if (absl::Status s = CheckFinite(absl::StrCat(prefix, "hi[", k, "]"), hi[k]); !s.ok()) return s;
    if (lo[k] > hi[k]) {
      return absl::InvalidArgumentError(absl::StrCat("size_field.", prefix, "lo[", k, "] = ", lo[k],
                                                     " is greater than size_field.", prefix, "hi[", k, "] = ", hi[k]));
    }
  }
  return absl::OkStatus();
}

}  // namespace

absl::string_view SizeFieldKindName(SizeField::Kind kind) {
  switch (kind) {
    case SizeField::Kind::kNodeValues:
      return "node_values";
    case SizeField::Kind::kCellValues:
      return "cell_values";
    case SizeField::Kind::kBox:
      return "box";
    case SizeField::Kind::kBall:
      return "ball";
    case SizeField::Kind::kThreshold:
      return "threshold";
  }
  return "unknown";
}

namespace {

absl::Status CheckFieldKind(const Mesh& input, const SizeField& field) {
  const int dim = Dim(input.cell_type);
  switch (field.kind) {
    case SizeField::Kind::kNodeValues:
    case SizeField::Kind::kCellValues: {
      const bool nodes = field.kind == SizeField::Kind::kNodeValues;
      const size_t want = nodes ? static_cast<size_t>(input.nverts()) : static_cast<size_t>(input.ncells());
      if (field.values.size() != want) {
        return absl::InvalidArgumentError(absl::StrCat("size_field.values has ", field.values.size(),
                                                       " values, but the mesh has ", want,
                                                       nodes ? " nodes" : " cells"));
      }
      for (size_t i = 0; i < want; ++i) {
        if (!(std::isfinite(field.values[i]) && field.values[i] > 0)) {
          return absl::InvalidArgumentError(absl::StrCat("size_field.values[", i, "] = ", field.values[i], " (",
                                                         nodes ? "node " : "cell ", i,
                                                         ") must be finite and positive"));
        }
      }
      return absl::OkStatus();
    }
    case SizeField::Kind::kBox:
    case SizeField::Kind::kBall: {
      if (field.kind == SizeField::Kind::kBox) {
        if (absl::Status s = CheckBox("", field.lo, field.hi, dim); !s.ok()) return s;
      } else {
        for (int k = 0; k < dim; ++k) {
          if (absl::Status s = CheckFinite(absl::StrCat("centre[", k, "]"), field.centre[k]); !s.ok()) return s;
        }
        if (absl::Status s = CheckSize("radius", field.radius); !s.ok()) return s;
      }
      if (absl::Status s = CheckSize("v_in", field.v_in); !s.ok()) return s;
      if (absl::Status s = CheckSize("v_out", field.v_out); !s.ok()) return s;
      if (!(std::isfinite(field.thickness) && field.thickness >= 0)) {
        return absl::InvalidArgumentError(
            absl::StrCat("size_field.thickness = ", field.thickness, " must be finite and non-negative"));
      }
      return absl::OkStatus();
    }
    case SizeField::Kind::kThreshold: {
      const ThresholdField& t = field.threshold;
      if (absl::Status s = CheckSize("threshold.size_min", t.size_min); !s.ok()) return s;
      if (absl::Status s = CheckSize("threshold.size_max", t.size_max); !s.ok()) return s;
      if (!(std::isfinite(t.dist_min) && t.dist_min >= 0 && std::isfinite(t.dist_max) && t.dist_max >= t.dist_min)) {
        return absl::InvalidArgumentError(absl::StrCat("size_field.threshold: dist_min = ", t.dist_min,
                                                       " and dist_max = ", t.dist_max,
                                                       " must be finite with 0 <= dist_min <= dist_max"));
      }
      switch (t.source) {
        case ThresholdField::Source::kPoints:
          if (t.points.empty() || t.points.size() % 3 != 0) {
            return absl::InvalidArgumentError(absl::StrCat("size_field.threshold.points has ", t.points.size(),
                                                           " values: give x y z for at least one point"));
          }
          for (size_t i = 0; i < t.points.size(); ++i) {
            if (absl::Status s = CheckFinite(absl::StrCat("threshold.points[", i, "]"), t.points[i]); !s.ok()) return s;
          }
          return absl::OkStatus();
        case ThresholdField::Source::kBox:
          return CheckBox("threshold.", t.lo, t.hi, dim);
        case ThresholdField::Source::kFacets: {
          const size_t fv = static_cast<size_t>(VertsPerFacet(input.cell_type));
          if (t.facet_nodes.empty() || t.facet_nodes.size() % fv != 0) {
            return absl::InvalidArgumentError(absl::StrCat("size_field.threshold.facet_nodes has ",
                                                           t.facet_nodes.size(), " node ids: give ", fv,
                                                           " per facet, at least one facet"));
          }
          for (size_t i = 0; i < t.facet_nodes.size(); ++i) {
            if (t.facet_nodes[i] < 0 || t.facet_nodes[i] >= input.nverts()) {
              return absl::InvalidArgumentError(absl::StrCat("size_field.threshold.facet_nodes[", i, "] = ",
                                                             t.facet_nodes[i], " is out of range: the mesh has ",
                                                             input.nverts(), " nodes"));
            }
          }
          return absl::OkStatus();
        }
      }
      return absl::InvalidArgumentError("size_field.threshold: unknown source");
    }
  }
  return absl::InvalidArgumentError("size_field: unknown kind");
}

}  // namespace

absl::Status CheckSizeField(const Mesh& input, const SizeField& field) {
  if (absl::Status s = CheckFieldKind(input, field); !s.ok()) return s;
  if (field.hgrad != 0 && !(std::isfinite(field.hgrad) && field.hgrad > 1)) {
    return absl::InvalidArgumentError(
        absl::StrCat("size_field.hgrad = ", field.hgrad, " must be finite and > 1 (0: no gradation)"));
  }
  if (!field.cell_limits.empty() && field.cell_limits.size() != static_cast<size_t>(input.ncells())) {
    return absl::InvalidArgumentError(absl::StrCat("size_field.cell_limits has ", field.cell_limits.size(),
                                                   " values, but the mesh has ", input.ncells(), " cells"));
  }
  return absl::OkStatus();
}

absl::StatusOr<std::vector<Id>> SideSetFacetNodes(const Mesh& mesh, const SideSet& set) {
  const bool hex = mesh.cell_type == CellType::kHex8;
  const int nf = hex ? Hex8::kFacets : Quad4::kFacets;
  std::vector<Id> nodes;
  nodes.reserve(set.cells.size() * (hex ? 4 : 2));
  for (size_t k = 0; k < set.cells.size(); ++k) {
    const Id c = set.cells[k];
    const int lf = k < set.local_facets.size() ? set.local_facets[k] : -1;
    if (c < 0 || c >= mesh.ncells() || lf < 0 || lf >= nf) {
      return absl::InvalidArgumentError(absl::StrCat("side set ", set.id, (set.name.empty() ? "" : " (" + set.name + ")"),
                                                     ": entry ", k, " (cell ", c, ", facet ", lf, ") is out of range"));
    }
    const Id* v = mesh.cell(c);
    if (hex) {
      for (int8_t i : Hex8::kFacet2Verts[lf]) nodes.push_back(v[i]);
    } else {
      for (int8_t i : Quad4::kFacet2Verts[lf]) nodes.push_back(v[i]);
    }
  }
  return nodes;
}

double EvaluateSizeField(const SizeField& field, const Vec& x, int dim) {
  switch (field.kind) {
    case SizeField::Kind::kBox: {
      bool inside = true;
      for (int k = 0; k < dim; ++k) inside = inside && x[k] >= field.lo[k] && x[k] <= field.hi[k];
      if (inside) return field.v_in;
      return InOut(field.v_in, field.v_out, field.thickness, BoxDistance(x, field.lo, field.hi, dim));
    }
    case SizeField::Kind::kBall: {
      const double d = PointDistance(x, field.centre, dim);
      if (d < field.radius) return field.v_in;
      return InOut(field.v_in, field.v_out, field.thickness, d - field.radius);
    }
    case SizeField::Kind::kThreshold: {
      const ThresholdField& t = field.threshold;
      double d = std::numeric_limits<double>::infinity();
      if (t.source == ThresholdField::Source::kBox) {
        d = BoxDistance(x, t.lo, t.hi, dim);
      } else if (t.source == ThresholdField::Source::kPoints) {
        for (size_t i = 0; i + 2 < t.points.size(); i += 3) {
          d = std::min(d, PointDistance(x, {t.points[i], t.points[i + 1], t.points[i + 2]}, dim));
        }
      }
      return ThresholdValue(t, d);
    }
    case SizeField::Kind::kNodeValues:
    case SizeField::Kind::kCellValues:
      break;
  }
  return std::numeric_limits<double>::quiet_NaN();
}

namespace {

// An analytic field (kBox, kBall, kThreshold) at each point of `points`.
std::vector<double> AnalyticValues(const SizeField& field, const Mesh& input, int dim, std::vector<Vec> points) {
  std::vector<double> value(points.size());
  if (dim == 2) {
    for (Vec& x : points) x[2] = 0;
  }
  if (field.kind == SizeField::Kind::kThreshold && field.threshold.source != ThresholdField::Source::kBox) {
    // Points and facets go through the bucket grid: a query costs the buckets near it, not the source.
    const DistanceSource source(field.threshold, input, dim);
    for (size_t i = 0; i < points.size(); ++i) value[i] = ThresholdValue(field.threshold, source.Distance(points[i]));
    return value;
  }
  for (size_t i = 0; i < points.size(); ++i) value[i] = EvaluateSizeField(field, points[i], dim);
  return value;
}

std::vector<Id> IdentityMap(Id n) {
  std::vector<Id> map(n);
  std::iota(map.begin(), map.end(), 0);
  return map;
}

bool IsAnalytic(const SizeField& field) {
  return field.kind != SizeField::Kind::kNodeValues && field.kind != SizeField::Kind::kCellValues;
}

}  // namespace

std::vector<double> TargetSizes(const SizeField& field, const Mesh& input, const Mesh& mesh,
                                const std::vector<Id>& cell2input) {
  const Id n = mesh.ncells();
  std::vector<double> target(n);
  if (field.kind == SizeField::Kind::kCellValues) {
    for (Id c = 0; c < n; ++c) target[c] = field.values[cell2input[c]];
  } else if (field.kind == SizeField::Kind::kNodeValues) {
    const int k = input.verts_per_cell();
    for (Id c = 0; c < n; ++c) {
      const Id* v = input.cell(cell2input[c]);
      double sum = 0;
      for (int i = 0; i < k; ++i) sum += field.values[v[i]];
      target[c] = sum / k;
    }
  } else {
    std::vector<Vec> centroids(n);
    for (Id c = 0; c < n; ++c) centroids[c] = Centroid(mesh, c);
    target = AnalyticValues(field, input, Dim(mesh.cell_type), std::move(centroids));
  }
  if (!field.cell_limits.empty()) {
    for (Id c = 0; c < n; ++c) target[c] = std::min(target[c], field.cell_limits[cell2input[c]]);
  }
  return target;
}

double CellSize(const Mesh& mesh, Id c) {
  const Id* v = mesh.cell(c);
  if (mesh.cell_type == CellType::kQuad4) {
    double a = 0;
    for (int i = 0; i < 4; ++i) {
      const Vec p = Point(mesh, v[i]), q = Point(mesh, v[(i + 1) % 4]);
      a += p[0] * q[1] - q[0] * p[1];
    }
    return std::sqrt(std::abs(a) / 2);
  }
  // Six tetrahedra (0, a, b, 6) around the 0-6 diagonal, a-b running round the diagonal's ring 1 2 3 7 4 5.
  static constexpr int kRing[6] = {1, 2, 3, 7, 4, 5};
  const Vec p0 = Point(mesh, v[0]), p6 = Point(mesh, v[6]);
  const Vec d = Sub(p6, p0);
  double vol = 0;
  for (int i = 0; i < 6; ++i) {
    const Vec a = Sub(Point(mesh, v[kRing[i]]), p0), b = Sub(Point(mesh, v[kRing[(i + 1) % 6]]), p0);
    vol += Dot(Cross(a, b), d) / 6;
  }
  return std::cbrt(std::abs(vol));
}

std::vector<double> CellSizes(const Mesh& mesh) {
  std::vector<double> sizes(mesh.ncells());
  for (Id c = 0; c < mesh.ncells(); ++c) sizes[c] = CellSize(mesh, c);
  return sizes;
}

int SizeRatioBin(double ratio) {
  if (ratio < 0.25) return 0;
  if (ratio < 0.5) return 1;
  if (ratio < 1) return 2;
  if (ratio <= 2) return 3;
  if (ratio <= 4) return 4;
  return 5;
}

void FillSizeFit(const std::vector<double>& sizes, const std::vector<double>& targets,
                 const std::vector<uint8_t>& coarsened, SizeFit* fit) {
  fit->histogram.fill(0);
  fit->coarsened_histogram.fill(0);
  fit->cells = fit->coarsened_cells = 0;
  for (size_t c = 0; c < sizes.size(); ++c) {
    const int bin = SizeRatioBin(sizes[c] / targets[c]);
    ++fit->histogram[bin];
    ++fit->cells;
    if (coarsened[c]) {
      ++fit->coarsened_histogram[bin];
      ++fit->coarsened_cells;
    }
  }
  auto within = [](const std::array<int64_t, SizeFit::kBins>& h, int64_t n) {
    return n > 0 ? static_cast<double>(h[2] + h[3]) / static_cast<double>(n) : 0.0;
  };
  fit->within_factor_2 = within(fit->histogram, fit->cells);
  fit->coarsened_within_factor_2 = within(fit->coarsened_histogram, fit->coarsened_cells);
}

int SizeFitBin(double ratio) {
  if (ratio < 0.25) return 0;
  if (ratio < 0.5) return 1;
  if (ratio < 0.7) return 2;
  if (ratio <= 1.4) return 3;
  if (ratio <= 2) return 4;
  if (ratio <= 4) return 5;
  return 6;
}

SizeFitCounts CountSizeFit(const std::vector<double>& achieved, const std::vector<double>& target,
                           const std::vector<uint8_t>& mask) {
  SizeFitCounts n;
  for (size_t i = 0; i < achieved.size(); ++i) {
    if (!mask.empty() && !mask[i]) continue;
    ++n.histogram[SizeFitBin(achieved[i] / target[i])];
    ++n.count;
  }
  if (n.count > 0) {
    const auto& h = n.histogram;
    n.within_07_14 = static_cast<double>(h[3]) / static_cast<double>(n.count);
    n.within_factor_2 = static_cast<double>(h[2] + h[3] + h[4]) / static_cast<double>(n.count);
  }
  return n;
}

void ReportSizeFit(const SizeField& field, const Mesh& input, const Mesh& output, const std::vector<Id>& cell2input,
                   const std::vector<uint8_t>& coarsened, SizeFit* fit) {
  const std::vector<double> sizes = CellSizes(output);
  const std::vector<double> targets = TargetSizes(field, input, output, cell2input);
  FillSizeFit(sizes, targets, coarsened, fit);
  fit->cell_fit = CountSizeFit(sizes, targets);

  // Asked to coarsen: judged on the input, where the field is defined.
  const std::vector<double> input_targets = TargetSizes(field, input, input, IdentityMap(input.ncells()));
  std::vector<uint8_t> asked_input(input.ncells());
  fit->asked_input_cells = 0;
  for (Id c = 0; c < input.ncells(); ++c) {
    asked_input[c] = input_targets[c] >= std::sqrt(2.0) * CellSize(input, c);
    fit->asked_input_cells += asked_input[c];
  }
  std::vector<uint8_t> asked(output.ncells());
  for (Id c = 0; c < output.ncells(); ++c) asked[c] = asked_input[cell2input[c]];
  fit->asked_cell_fit = CountSizeFit(sizes, targets, asked);

  // Edges: length against the target at the edge (see SizeFit).
  const EdgeTable edges = BuildEdgeTable(output);
  const Id ne = edges.nedges();
  const int epc = EdgesPerCell(output.cell_type);
  std::vector<double> length(ne), target(ne, 0), limit(ne, std::numeric_limits<double>::infinity());
  std::vector<int32_t> around(ne, 0);
  std::vector<uint8_t> asked_edge(ne, 0);
  for (Id c = 0; c < output.ncells(); ++c) {
    for (int le = 0; le < epc; ++le) {
      const Id e = edges.cell_edge2edge[static_cast<int64_t>(c) * epc + le];
      target[e] += targets[c];
      ++around[e];
      if (asked[c]) asked_edge[e] = 1;
      if (!field.cell_limits.empty()) limit[e] = std::min(limit[e], field.cell_limits[cell2input[c]]);
    }
  }
  std::vector<Vec> midpoints(ne);
  for (Id e = 0; e < ne; ++e) {
    const Vec a = Point(output, edges.edge2verts[2 * e]), b = Point(output, edges.edge2verts[2 * e + 1]);
    Vec d = Sub(b, a);
    if (output.cell_type == CellType::kQuad4) d[2] = 0;
    length[e] = std::sqrt(Dot(d, d));
    midpoints[e] = {(a[0] + b[0]) / 2, (a[1] + b[1]) / 2, (a[2] + b[2]) / 2};
  }
  if (IsAnalytic(field)) {
    target = AnalyticValues(field, input, Dim(output.cell_type), std::move(midpoints));
    for (Id e = 0; e < ne; ++e) target[e] = std::min(target[e], limit[e]);
  } else {
    for (Id e = 0; e < ne; ++e) target[e] /= around[e];  // the cells' targets are capped already
  }
  fit->edge_fit = CountSizeFit(length, target);
  fit->asked_edge_fit = CountSizeFit(length, target, asked_edge);
}

SizeGradation GradeTargets(const Mesh& mesh, double hgrad, std::vector<double>* targets) {
  SizeGradation g;
  g.hgrad = hgrad;
  std::vector<double>& t = *targets;
  const Csr vert2cells = BuildVertexToCells(mesh);
  const int k = mesh.verts_per_cell();
  // The cells sharing a node with c, each once, in increasing order (c itself left out).
  std::vector<Id> nbrs;
  auto neighbours = [&](Id c) {
    nbrs.clear();
    for (int i = 0; i < k; ++i) {
      for (Id d : vert2cells.row(mesh.cell(c)[i])) {
        if (d != c) nbrs.push_back(d);
      }
    }
    std::sort(nbrs.begin(), nbrs.end());
    nbrs.erase(std::unique(nbrs.begin(), nbrs.end()), nbrs.end());
  };
  for (Id c = 0; c < mesh.ncells(); ++c) {
    neighbours(c);
    for (Id d : nbrs) {
      if (d < c) continue;
      const bool c_small = t[c] <= t[d];
      const double ratio = c_small ? t[d] / t[c] : t[c] / t[d];
      if (ratio > g.max_ratio) {
        g.max_ratio = ratio;
        g.max_ratio_cells = c_small ? std::array<Id, 2>{c, d} : std::array<Id, 2>{d, c};
      }
    }
  }
  if (hgrad == 0) return g;
  const std::vector<double> raw = t;
  // Min-heap on (target, cell): the smallest target is final when popped; ties by id keep it deterministic.
  using Entry = std::pair<double, Id>;
  std::priority_queue<Entry, std::vector<Entry>, std::greater<Entry>> heap;
  for (Id c = 0; c < mesh.ncells(); ++c) heap.push({t[c], c});
  while (!heap.empty()) {
    const auto [value, c] = heap.top();
    heap.pop();
    if (value != t[c]) continue;  // a stale entry: c was lowered after this push
    neighbours(c);
    const double cap = value * hgrad;
    for (Id d : nbrs) {
      if (t[d] > cap) {
        t[d] = cap;
        heap.push({cap, d});
      }
    }
  }
  for (Id c = 0; c < mesh.ncells(); ++c) g.cells_lowered += t[c] < raw[c];
  return g;
}

SizeGradation GradeSizeField(const Mesh& input, SizeField* field) {
  field->cell_limits.clear();
  const std::vector<double> raw = TargetSizes(*field, input, input, IdentityMap(input.ncells()));
  std::vector<double> graded = raw;
  const SizeGradation g = GradeTargets(input, field->hgrad, &graded);
  if (g.cells_lowered > 0) {
    field->cell_limits.assign(raw.size(), std::numeric_limits<double>::infinity());
    for (size_t c = 0; c < raw.size(); ++c) {
      if (graded[c] < raw[c]) field->cell_limits[c] = graded[c];
    }
  }
  return g;
}

std::string GradationNote(const SizeGradation& g) {
  // With the gradation off, a jump is worth a note where the default limit (2) would have acted.
  if (g.max_ratio_cells[0] == kNone || g.max_ratio <= (g.hgrad != 0 ? g.hgrad : 2)) return "";
  const std::string asked = absl::StrFormat("the field asked for x%.3g between cells %d and %d", g.max_ratio,
                                            g.max_ratio_cells[0], g.max_ratio_cells[1]);
  if (g.hgrad == 0) return absl::StrCat(asked, " (gradation off)");
  return absl::StrFormat("%s; limited to %g (%d cells' targets lowered)", asked, g.hgrad, g.cells_lowered);
}

}  // namespace meshadapt::core
