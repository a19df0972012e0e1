// SPDX-License-Identifier: Apache-2.0
#include "core/boundary_model.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <utility>

#include "absl/strings/str_cat.h"
#include "core/adjacency.h"

namespace meshadapt::core {
namespace {

using P3 = std::array<double, 3>;

P3 Sub(const P3& a, const P3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
P3 Add(const P3& a, const P3& b) { return {a[0] + b[0], a[1] + b[1], a[2] + b[2]}; }
P3 Scale(double s, const P3& a) { return {s * a[0], s * a[1], s * a[2]}; }
double Dot(const P3& a, const P3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
P3 Cross(const P3& a, const P3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
double Norm(const P3& a) { return std::sqrt(Dot(a, a)); }

// The angle between u and w in radians (0 when either is zero).
double Angle(const P3& u, const P3& w) {
  const double l = Norm(u) * Norm(w);
  if (!(l > 0)) return 0;
  return std::acos(std::clamp(Dot(u, w) / l, -1.0, 1.0));
}

// Closest point to p on segment ab.
P3 ClosestOnSegment(const P3& p, const P3& a, const P3& b) {
  const P3 d = Sub(b, a);
  const double dd = Dot(d, d);
  const double t = dd > 0 ? std::clamp(Dot(Sub(p, a), d) / dd, 0.0, 1.0) : 0.0;
  return Add(a, Scale(t, d));
}

// Closest point to p on triangle abc, by the Voronoi regions of its vertices, edges and face.
P3 ClosestOnTriangle(const P3& p, const P3& a, const P3& b, const P3& c) {
  const P3 ab = Sub(b, a), ac = Sub(c, a), ap = Sub(p, a);
  const double d1 = Dot(ab, ap), d2 = Dot(ac, ap);
  if (d1 <= 0 && d2 <= 0) return a;
  const P3 bp = Sub(p, b);
  const double d3 = Dot(ab, bp), d4 = Dot(ac, bp);
  if (d3 >= 0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return Add(a, Scale(d1 / (d1 - d3), ab));
  const P3 cp = Sub(p, c);
  const double d5 = Dot(ab, cp), d6 = Dot(ac, cp);
  if (d6 >= 0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return Add(a, Scale(d2 / (d2 - d6), ac));
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    return Add(b, Scale((d4 - d3) / ((d4 - d3) + (d5 - d6)), Sub(c, b)));
  }
  const double denom = va + vb + vc;
  if (!(denom > 0)) return ClosestOnSegment(p, a, b);  // degenerate triangle
  return Add(a, Add(Scale(vb / denom, ab), Scale(vc / denom, ac)));
}

P3 Closest(const BoundaryModel::Prim& q, const P3& p) {
  return q.segment ? ClosestOnSegment(p, q.a, q.b) : ClosestOnTriangle(p, q.a, q.b, q.c);
}

// Chains of marked edges between stop nodes: edge ids per chain. edges: (a, b) node pairs; stop[v] ends a
// chain. A closed chain with no stop node is one chain. Returns edge -> chain id and the chain count.
std::pair<std::vector<int32_t>, int32_t> Chains(const std::vector<std::array<Id, 2>>& edges, Id nverts,
                                                const std::vector<uint8_t>& stop) {
  std::vector<Id> off(nverts + 1, 0);
  for (const auto& e : edges) {
    ++off[e[0] + 1];
    ++off[e[1] + 1];
  }
  for (Id v = 0; v < nverts; ++v) off[v + 1] += off[v];
  std::vector<Id> at(off.begin(), off.end() - 1), inc(off[nverts]);
  for (Id e = 0; e < static_cast<Id>(edges.size()); ++e) {
    inc[at[edges[e][0]]++] = e;
    inc[at[edges[e][1]]++] = e;
  }
  std::vector<int32_t> chain(edges.size(), -1);
  int32_t n = 0;
  auto grow = [&](Id e0, int32_t id) {
    // Walk both ways from e0 through non-stop nodes of degree 2.
    chain[e0] = id;
    for (int dir = 0; dir < 2; ++dir) {
      Id e = e0, v = edges[e0][dir];
      while (!stop[v] && off[v + 1] - off[v] == 2) {
        const Id f = inc[off[v]] == e ? inc[off[v] + 1] : inc[off[v]];
        if (chain[f] >= 0) break;
        chain[f] = id;
        v = edges[f][0] == v ? edges[f][1] : edges[f][0];
        e = f;
      }
    }
  };
  for (Id e = 0; e < static_cast<Id>(edges.size()); ++e) {
    if (chain[e] < 0) grow(e, n++);
  }
  return {std::move(chain), n};
}

// Per id, whether all primitives with that id lie on one line (segments) or plane (triangles), to 1e-12
// relative to their extent.
std::vector<uint8_t> FlatIds(const std::vector<BoundaryModel::Prim>& prims, int32_t nids) {
  std::vector<uint8_t> flat(nids, 1);
  std::vector<int64_t> first(nids, -1);
  std::vector<P3> dir(nids);
  for (int64_t i = 0; i < static_cast<int64_t>(prims.size()); ++i) {
    const BoundaryModel::Prim& q = prims[i];
    if (first[q.id] < 0) {
      first[q.id] = i;
      const P3 d = q.segment ? Sub(q.b, q.a) : Cross(Sub(q.b, q.a), Sub(q.c, q.a));
      const double l = Norm(d);
      dir[q.id] = l > 0 ? Scale(1 / l, d) : d;
    }
  }
  for (const BoundaryModel::Prim& q : prims) {
    const BoundaryModel::Prim& f = prims[first[q.id]];
    const P3& d = dir[q.id];
    for (const P3* x : {&q.a, &q.b, &q.c}) {
      const P3 e = Sub(*x, f.a);
      const double off = q.segment ? Norm(Sub(e, Scale(Dot(e, d), d))) : std::abs(Dot(e, d));
      if (off > 1e-12 * std::max(Norm(e), f.size)) flat[q.id] = 0;
    }
  }
  return flat;
}

}  // namespace

double BoundaryModel::OnTolerance(double size) const {
  // Nodes a pass merged or a pillow placed are off the input until projected, by about the noise or the
  // sagitta; hausd bounds both, and stays below the distance (about a cell) of the next layer of nodes.
  const double h = options_.hausd > 0 ? options_.hausd : kDefaultHausdFactor * size;
  return std::min(h, 0.25 * size);
}

bool BoundaryModel::IsFlat(const BoundaryClass& c) const {
  if (c.kind == BoundaryKind::kSmooth) return c.id >= 0 && c.id < nparts_ && part_flat_[c.id];
  if (c.kind == BoundaryKind::kFeature) return c.id >= 0 && c.id < ncurves_ && curve_straight_[c.id];
  return false;
}

void BoundaryModel::Index::Build(std::vector<Prim> p, int dim) {
  prims = std::move(p);
  max_size = 0;
  for (const Prim& q : prims) max_size = std::max(max_size, q.size);
  lo = {0, 0, 0};
  dims = {1, 1, 1};
  cell = {1, 1, 1};
  off.assign(2, 0);
  items.clear();
  if (prims.empty()) return;
  P3 mn, mx;
  mn.fill(std::numeric_limits<double>::infinity());
  mx.fill(-std::numeric_limits<double>::infinity());
  double mean = 0;
  for (const Prim& q : prims) {
    for (const P3* x : {&q.a, &q.b, &q.c}) {
      for (int k = 0; k < 3; ++k) {
        mn[k] = std::min(mn[k], (*x)[k]);
        mx[k] = std::max(mx[k], (*x)[k]);
      }
    }
    mean += std::max({Norm(Sub(q.b, q.a)), Norm(Sub(q.c, q.a)), Norm(Sub(q.c, q.b))});
  }
  mean /= static_cast<double>(prims.size());
  double extent = 0;
  for (int k = 0; k < 3; ++k) extent = std::max(extent, mx[k] - mn[k]);
  double size = std::max(mean, 1e-3 * extent);
  if (!(size > 0)) size = 1;
  // At most about 4 grid cells per primitive.
  for (;;) {
    double total = 1;
    for (int k = 0; k < dim; ++k) total *= std::floor((mx[k] - mn[k]) / size) + 1;
    if (total <= 4.0 * static_cast<double>(prims.size()) + 8) break;
    size *= 1.5;
  }
  lo = mn;
  for (int k = 0; k < 3; ++k) {
    dims[k] = k < dim ? static_cast<int32_t>((mx[k] - mn[k]) / size) + 1 : 1;
    cell[k] = size;
  }
  const int64_t ncells = static_cast<int64_t>(dims[0]) * dims[1] * dims[2];
  auto range = [&](const Prim& q, int k, int32_t* a, int32_t* b) {
    const double l = std::min({q.a[k], q.b[k], q.c[k]}), h = std::max({q.a[k], q.b[k], q.c[k]});
    *a = std::clamp(static_cast<int32_t>(std::floor((l - lo[k]) / cell[k])), 0, dims[k] - 1);
    *b = std::clamp(static_cast<int32_t>(std::floor((h - lo[k]) / cell[k])), 0, dims[k] - 1);
  };
  off.assign(ncells + 1, 0);
  for (int pass = 0; pass < 2; ++pass) {
    std::vector<Id> fill;
    if (pass == 1) {
      for (int64_t c = 0; c < ncells; ++c) off[c + 1] += off[c];
      items.resize(off[ncells]);
      fill.assign(off.begin(), off.end() - 1);
    }
    for (Id i = 0; i < static_cast<Id>(prims.size()); ++i) {
      int32_t a[3], b[3];
      for (int k = 0; k < 3; ++k) range(prims[i], k, &a[k], &b[k]);
      for (int32_t z = a[2]; z <= b[2]; ++z) {
        for (int32_t y = a[1]; y <= b[1]; ++y) {
          for (int32_t x = a[0]; x <= b[0]; ++x) {
            const int64_t c = x + static_cast<int64_t>(dims[0]) * (y + static_cast<int64_t>(dims[1]) * z);
            if (pass == 0) {
              ++off[c + 1];
            } else {
              items[fill[c]++] = i;
            }
          }
        }
      }
    }
  }
}

int64_t BoundaryModel::Index::Nearest(const double* p, int32_t only, std::array<double, 3>* at, double* dist,
                                      double max_dist) const {
  const P3 x = {p[0], p[1], p[2]};
  int64_t best = -1;
  double best_d = std::numeric_limits<double>::infinity();
  P3 best_at = x;
  if (prims.empty()) {
    if (at) *at = x;
    if (dist) *dist = best_d;
    return -1;
  }
  int32_t c[3];
  for (int k = 0; k < 3; ++k) {
    c[k] = std::clamp(static_cast<int32_t>(std::floor((x[k] - lo[k]) / cell[k])), 0, dims[k] - 1);
  }
  const double step = std::min({cell[0], cell[1], cell[2]});
  const int32_t rmax = std::max({dims[0], dims[1], dims[2]});
  for (int32_t r = 0; r <= rmax; ++r) {
    if (r > 0 && (r - 1) * step > max_dist) break;  // every cell of this ring is further than the bound
    for (int32_t z = std::max(0, c[2] - r); z <= std::min(dims[2] - 1, c[2] + r); ++z) {
      for (int32_t y = std::max(0, c[1] - r); y <= std::min(dims[1] - 1, c[1] + r); ++y) {
        for (int32_t xx = std::max(0, c[0] - r); xx <= std::min(dims[0] - 1, c[0] + r); ++xx) {
          if (std::max({std::abs(z - c[2]), std::abs(y - c[1]), std::abs(xx - c[0])}) != r) continue;
          // Skip grid cells farther than the best primitive so far.
          const int32_t gc[3] = {xx, y, z};
          double box2 = 0;
          for (int k = 0; k < 3; ++k) {
            const double l = lo[k] + gc[k] * cell[k], h = l + cell[k];
            const double e = x[k] < l ? l - x[k] : (x[k] > h ? x[k] - h : 0.0);
            box2 += e * e;
          }
          if ((best >= 0 && box2 > best_d * best_d) || box2 > max_dist * max_dist) continue;
          const int64_t g = xx + static_cast<int64_t>(dims[0]) * (y + static_cast<int64_t>(dims[1]) * z);
          for (Id s = off[g]; s < off[g + 1]; ++s) {
            const Id i = items[s];
            if (only >= 0 && prims[i].id != only) continue;
            const P3 q = Closest(prims[i], x);
            const double d = Norm(Sub(q, x));
            if (d > max_dist) continue;
            if (d < best_d || (d == best_d && i < best)) {
              best_d = d;
              best = i;
              best_at = q;
            }
          }
        }
      }
    }
    // Every primitive not seen yet lies in grid cells at least r cells away from x's cell.
    if (best >= 0 && best_d <= r * step) break;
  }
  if (at) *at = best_at;
  if (dist) *dist = best_d;
  return best;
}

absl::StatusOr<BoundaryModel> BoundaryModel::Build(const Mesh& mesh, const BoundaryModelOptions& options,
                                                   const std::vector<Id>* given_facet2opp) {
  if (!(options.feature_angle_deg >= 0 && options.feature_angle_deg <= 180)) {
    return absl::InvalidArgumentError(
        absl::StrCat("feature angle must be in [0, 180] degrees, got ", options.feature_angle_deg));
  }
  if (!(options.hausd >= 0) || !std::isfinite(options.hausd)) {
    return absl::InvalidArgumentError(absl::StrCat("hausd must be a finite distance >= 0, got ", options.hausd));
  }
  absl::StatusOr<std::vector<Id>> adj = given_facet2opp ? std::vector<Id>() : BuildFacetAdjacency(mesh);
  if (!adj.ok()) return adj.status();
  const std::vector<Id>& facet2opp = given_facet2opp ? *given_facet2opp : *adj;
  BoundaryModel model;
  model.type_ = mesh.cell_type;
  model.options_ = options;
  const double angle = options.feature_angle_deg * std::numbers::pi / 180.0;
  const Id n = mesh.nverts();
  const bool is2d = mesh.cell_type == CellType::kQuad4;
  auto pos = [&](Id v) -> P3 {
    const double* c = mesh.coords.data() + 3 * static_cast<int64_t>(v);
    return {c[0], c[1], is2d ? 0.0 : c[2]};
  };
  model.input_class_.assign(n, BoundaryClass{});
  std::vector<uint8_t> corner(n, 0);
  std::vector<Prim> surface;
  const int nf = FacetsPerCell(mesh.cell_type);
  // Nodes of facets between two blocks: where such a facet reaches the boundary, an interface meets it.
  std::vector<uint8_t> interface(n, 0);
  for (Id f = 0; is2d && f < static_cast<Id>(facet2opp.size()); ++f) {
    const Id g = facet2opp[f];
    if (g == kNone || mesh.cell_blocks[f / nf] == mesh.cell_blocks[g / nf]) continue;
    Id fv[4];
    FacetVerts(mesh, f, fv);
    for (int k = 0; k < VertsPerFacet(mesh.cell_type); ++k) interface[fv[k]] = 1;
  }
  auto multi_block = [&](Id v) { return interface[v] != 0; };

  if (is2d) {
    std::vector<std::array<Id, 2>> edges;
    std::vector<Id> out(n, kNone), in(n, kNone);
    std::vector<int> deg(n, 0);
    for (Id f = 0; f < static_cast<Id>(facet2opp.size()); ++f) {
      if (facet2opp[f] != kNone) continue;
      Id v[2];
      FacetVerts(mesh, f, v);
      edges.push_back({v[0], v[1]});
      out[v[0]] = v[1];
      in[v[1]] = v[0];
      ++deg[v[0]];
      ++deg[v[1]];
    }
    for (Id v = 0; v < n; ++v) {
      if (deg[v] == 0) continue;
      corner[v] = deg[v] != 2 || out[v] == kNone || in[v] == kNone || multi_block(v) ||
                  Angle(Sub(pos(v), pos(in[v])), Sub(pos(out[v]), pos(v))) > angle;
    }
    auto [part, nparts] = Chains(edges, n, corner);
    model.nparts_ = nparts;
    for (Id e = 0; e < static_cast<Id>(edges.size()); ++e) {
      const P3 a = pos(edges[e][0]), b = pos(edges[e][1]);
      surface.push_back({a, b, b, part[e], Norm(Sub(b, a)), true});
      for (Id v : edges[e]) {
        if (!corner[v]) model.input_class_[v] = {BoundaryKind::kSmooth, part[e]};
      }
    }
  } else {
    // Boundary faces, their normals, and the boundary edges with the faces on them.
    std::vector<std::array<Id, 4>> faces;
    std::vector<P3> normal;
    std::vector<int32_t> face_block;
    for (Id f = 0; f < static_cast<Id>(facet2opp.size()); ++f) {
      if (facet2opp[f] != kNone) continue;
      std::array<Id, 4> v;
      FacetVerts(mesh, f, v.data());
      faces.push_back(v);
      P3 nrm = Cross(Sub(pos(v[2]), pos(v[0])), Sub(pos(v[3]), pos(v[1])));
      const double l = Norm(nrm);
      normal.push_back(l > 0 ? Scale(1 / l, nrm) : nrm);
      face_block.push_back(mesh.cell_blocks[f / nf]);
    }
    struct EdgeUse {
      Id lo, hi;
      Id face;
      bool operator<(const EdgeUse& o) const {
        return lo != o.lo ? lo < o.lo : (hi != o.hi ? hi < o.hi : face < o.face);
      }
    };
    std::vector<EdgeUse> uses;
    for (Id f = 0; f < static_cast<Id>(faces.size()); ++f) {
      for (int k = 0; k < 4; ++k) {
        const Id a = faces[f][k], b = faces[f][(k + 1) % 4];
        uses.push_back({std::min(a, b), std::max(a, b), f});
      }
    }
    std::sort(uses.begin(), uses.end());
    // Faces joined across non-feature edges form the parts (union-find by smallest root).
    std::vector<Id> root(faces.size());
    for (Id f = 0; f < static_cast<Id>(faces.size()); ++f) root[f] = f;
    auto find = [&](Id f) {
      while (root[f] != f) f = root[f] = root[root[f]];
      return f;
    };
    std::vector<std::array<Id, 2>> feature_edges;
    for (size_t i = 0; i < uses.size();) {
      size_t j = i;
      while (j < uses.size() && uses[j].lo == uses[i].lo && uses[j].hi == uses[i].hi) ++j;
      const bool feature = j - i != 2 || face_block[uses[i].face] != face_block[uses[i + 1].face] ||
                           Angle(normal[uses[i].face], normal[uses[i + 1].face]) > angle;
      if (feature) {
        feature_edges.push_back({uses[i].lo, uses[i].hi});
      } else {
        const Id a = find(uses[i].face), b = find(uses[i + 1].face);
        if (a != b) root[std::max(a, b)] = std::min(a, b);
      }
      i = j;
    }
    std::vector<int32_t> face_part(faces.size(), -1);
    std::vector<int32_t> root2part(faces.size(), -1);
    for (Id f = 0; f < static_cast<Id>(faces.size()); ++f) {
      const Id r = find(f);
      if (root2part[r] < 0) root2part[r] = model.nparts_++;
      face_part[f] = root2part[r];
    }
    // Feature curves and corners.
    std::vector<int> fdeg(n, 0);
    std::vector<Id> fnbr(2 * static_cast<size_t>(n), kNone);
    for (const auto& e : feature_edges) {
      for (int s = 0; s < 2; ++s) {
        const Id v = e[s];
        if (fdeg[v] < 2) fnbr[2 * static_cast<size_t>(v) + fdeg[v]] = e[1 - s];
        ++fdeg[v];
      }
    }
    for (Id v = 0; v < n; ++v) {
      if (fdeg[v] == 0) continue;
      if (fdeg[v] != 2) {
        corner[v] = 1;
        continue;
      }
      const Id a = fnbr[2 * static_cast<size_t>(v)], b = fnbr[2 * static_cast<size_t>(v) + 1];
      corner[v] = Angle(Sub(pos(v), pos(a)), Sub(pos(b), pos(v))) > angle;
    }
    auto [curve, ncurves] = Chains(feature_edges, n, corner);
    model.ncurves_ = ncurves;
    std::vector<Prim> curve_prims;
    for (Id e = 0; e < static_cast<Id>(feature_edges.size()); ++e) {
      const P3 a = pos(feature_edges[e][0]), b = pos(feature_edges[e][1]);
      curve_prims.push_back({a, b, b, curve[e], Norm(Sub(b, a)), true});
      for (Id v : feature_edges[e]) {
        if (!corner[v]) model.input_class_[v] = {BoundaryKind::kFeature, curve[e]};
      }
    }
    model.curves_.Build(std::move(curve_prims), 3);
    for (Id f = 0; f < static_cast<Id>(faces.size()); ++f) {
      const auto& v = faces[f];
      const double size = std::sqrt(0.5 * Norm(Cross(Sub(pos(v[2]), pos(v[0])), Sub(pos(v[3]), pos(v[1])))));
      surface.push_back({pos(v[0]), pos(v[1]), pos(v[2]), face_part[f], size, false});
      surface.push_back({pos(v[0]), pos(v[2]), pos(v[3]), face_part[f], size, false});
      for (Id x : v) {
        if (!corner[x] && fdeg[x] == 0) model.input_class_[x] = {BoundaryKind::kSmooth, face_part[f]};
      }
    }
  }
  std::vector<Prim> corner_prims;
  for (Id v = 0; v < n; ++v) {
    if (!corner[v]) continue;
    model.input_class_[v] = {BoundaryKind::kCorner, -1};
    const P3 p = pos(v);
    corner_prims.push_back({p, p, p, static_cast<int32_t>(corner_prims.size()), 0, true});
    ++model.ncorner_nodes_;
  }
  for (const BoundaryClass& c : model.input_class_) model.nfeature_nodes_ += c.kind == BoundaryKind::kFeature;
  model.corner_index_.Build(std::move(corner_prims), is2d ? 2 : 3);
  model.part_flat_ = FlatIds(surface, model.nparts_);
  model.surface_.Build(std::move(surface), is2d ? 2 : 3);
  model.curve_straight_ = FlatIds(model.curves_.prims, model.ncurves_);
  return model;
}

namespace {
P3 Flat(const double* p, bool is2d) { return {p[0], p[1], is2d ? 0.0 : p[2]}; }
}  // namespace

int32_t BoundaryModel::NearestPart(const double* p, double* distance) const {
  const P3 x = Flat(p, type_ == CellType::kQuad4);
  const int64_t i = surface_.Nearest(x.data(), -1, nullptr, distance);
  return i < 0 ? -1 : surface_.prims[i].id;
}

std::array<double, 3> BoundaryModel::Project(const BoundaryClass& c, const double* p) const {
  const bool is2d = type_ == CellType::kQuad4;
  const P3 x = Flat(p, is2d);
  P3 at = {p[0], p[1], p[2]};
  if (c.kind == BoundaryKind::kSmooth || c.kind == BoundaryKind::kFeature) {
    const Index& index = c.kind == BoundaryKind::kSmooth ? surface_ : curves_;
    P3 q;
    if (index.Nearest(x.data(), c.id, &q, nullptr) >= 0) {
      at[0] = q[0];
      at[1] = q[1];
      if (!is2d) at[2] = q[2];
    }
  }
  return at;
}

double BoundaryModel::Distance(const double* p) const {
  double d = std::numeric_limits<double>::infinity();
  NearestPart(p, &d);
  return d;
}

double BoundaryModel::LocalSize(const double* p) const {
  const P3 x = Flat(p, type_ == CellType::kQuad4);
  const int64_t i = surface_.Nearest(x.data(), -1, nullptr, nullptr);
  return i < 0 ? 0.0 : surface_.prims[i].size;
}

double BoundaryModel::Hausd(const double* p) const {
  return options_.hausd > 0 ? options_.hausd : kDefaultHausdFactor * LocalSize(p);
}

std::vector<BoundaryClass> BoundaryModel::Classify(const Mesh& mesh, const std::vector<Id>& facet2opp,
                                                   std::vector<int32_t>* facet_part) const {
  const bool is2d = type_ == CellType::kQuad4;
  const Id n = mesh.nverts();
  const int fverts = VertsPerFacet(mesh.cell_type);
  std::vector<BoundaryClass> cls(n);
  if (facet_part) facet_part->assign(facet2opp.size(), -1);
  auto at = [&](Id v) { return mesh.coords.data() + 3 * static_cast<int64_t>(v); };
  // Per node: on the input boundary (-1 unknown, 0 no, 1 yes), and the part seen on its facets
  // (-2: none yet, -1: a cut facet or several parts).
  std::vector<int8_t> on(n, -1);
  std::vector<int32_t> part(n, -2);
  const double near = 0.25 * surface_.max_size;  // no tolerance below is larger
  auto node_on = [&](Id v) {
    if (on[v] < 0) {
      double d = 0;
      const int64_t i = surface_.Nearest(Flat(at(v), is2d).data(), -1, nullptr, &d, near);
      on[v] = i >= 0 && d <= OnTolerance(surface_.prims[i].size);
    }
    return on[v] == 1;
  };
  Id fv[4];
  for (Id f = 0; f < static_cast<Id>(facet2opp.size()); ++f) {
    if (facet2opp[f] != kNone) continue;
    FacetVerts(mesh, f, fv);
    bool all_on = true;
    P3 c = {0, 0, 0};
    for (int k = 0; k < fverts; ++k) {
      all_on &= node_on(fv[k]);
      c = Add(c, Flat(at(fv[k]), is2d));
    }
    c = Scale(1.0 / fverts, c);
    int32_t p = -1;
    if (all_on) {
      double d = 0;
      const int64_t i = surface_.Nearest(c.data(), -1, nullptr, &d, 0.3 * surface_.max_size);
      if (i >= 0 && d <= 0.3 * surface_.prims[i].size) p = surface_.prims[i].id;
    }
    if (facet_part) (*facet_part)[f] = p;
    for (int k = 0; k < fverts; ++k) {
      int32_t& q = part[fv[k]];
      q = q == -2 ? p : (q == p ? q : -1);
    }
  }
  for (Id v = 0; v < n; ++v) {
    if (part[v] == -2) continue;  // interior
    const P3 x = Flat(at(v), is2d);
    double d = 0;
    const int64_t s = surface_.Nearest(x.data(), -1, nullptr, &d, near);
    const double tol = s >= 0 ? 1e-6 * surface_.prims[s].size : 0;
    double dc = std::numeric_limits<double>::infinity();
    corner_index_.Nearest(x.data(), -1, nullptr, &dc, tol);
    if (dc <= tol) {
      cls[v] = {BoundaryKind::kCorner, -1};
      continue;
    }
    if (!is2d) {
      double df = std::numeric_limits<double>::infinity();
      const int64_t e = curves_.Nearest(x.data(), -1, nullptr, &df, 0.25 * curves_.max_size);
      if (e >= 0 && df <= OnTolerance(curves_.prims[e].size)) {
        cls[v] = {BoundaryKind::kFeature, curves_.prims[e].id};
        continue;
      }
    }
    cls[v] = part[v] >= 0 ? BoundaryClass{BoundaryKind::kSmooth, part[v]} : BoundaryClass{BoundaryKind::kCorner, -1};
  }
  return cls;
}

double CellMeasure(const Mesh& mesh, Id c) {
  auto pos = [&mesh](Id node) -> P3 {
    const double* x = mesh.coords.data() + 3 * static_cast<int64_t>(node);
    return {x[0], x[1], x[2]};
  };
  const Id* v = mesh.cell(c);
  if (mesh.cell_type == CellType::kQuad4) {
    double a = 0;
    for (int i = 0; i < 4; ++i) {
      const P3 p = pos(v[i]), q = pos(v[(i + 1) % 4]);
      a += p[0] * q[1] - p[1] * q[0];
    }
    return 0.5 * a;
  }
  // Divergence theorem over the six faces, each split into four triangles at its centroid.
  static constexpr int kFaces[6][4] = {{0, 3, 2, 1}, {4, 5, 6, 7}, {0, 1, 5, 4},
                                       {1, 2, 6, 5}, {2, 3, 7, 6}, {3, 0, 4, 7}};
  double vol = 0;
  for (const auto& f : kFaces) {
    P3 m = {0, 0, 0};
    for (int k : f) m = Add(m, Scale(0.25, pos(v[k])));
    for (int k = 0; k < 4; ++k) vol += Dot(m, Cross(pos(v[f[k]]), pos(v[f[(k + 1) % 4]])));
  }
  return vol / 6;
}

double MeshMeasure(const Mesh& mesh) {
  double total = 0;
  for (Id c = 0; c < mesh.ncells(); ++c) total += CellMeasure(mesh, c);
  return total;
}

double BoundaryModel::FacetDeviation(const std::array<double, 3>* pts, int n, double* max_distance) const {
  double fmax = 0, fratio = 0, d = 0, r = 0;
  auto measure = [&](const P3& x) {
    const int64_t i = surface_.Nearest(x.data(), -1, nullptr, &d);
    const double allowed = options_.hausd > 0 ? options_.hausd : (i < 0 ? 0 : kDefaultHausdFactor * surface_.prims[i].size);
    r = allowed > 0 ? d / allowed : (d > 0 ? std::numeric_limits<double>::infinity() : 0);
  };
  for (int k = 0; k < n; ++k) {
    const P3 a = pts[k], b = pts[(k + 1) % n];
    // Corners are on the boundary (the pipeline projects them); 2D: the quarter points as well.
    const P3 at[3] = {Scale(0.5, Add(a, b)), Add(Scale(0.75, a), Scale(0.25, b)), Add(Scale(0.25, a), Scale(0.75, b))};
    for (int j = 0; j < (n == 2 ? 3 : 1); ++j) {
      const P3& x = at[j];
      measure(x);
      fmax = std::max(fmax, d);
      fratio = std::max(fratio, r);
    }
    if (n == 2) break;  // one segment
  }
  if (n == 4) {
    // The centres of the two triangles of the face split along either diagonal: the better split counts
    // (an unchanged warped face lies on the input's own split, whichever its vertex order now).
    double best_d = std::numeric_limits<double>::infinity(), best_r = best_d;
    for (int s = 0; s < 2; ++s) {
      const P3 a = pts[s], b = pts[s + 1], c = pts[s + 2], e = pts[(s + 3) % 4];
      double sd = 0, sr = 0;
      for (const P3& x : {Scale(1.0 / 3, Add(a, Add(b, c))), Scale(1.0 / 3, Add(a, Add(c, e)))}) {
        measure(x);
        sd = std::max(sd, d);
        sr = std::max(sr, r);
      }
      if (sr < best_r) {
        best_r = sr;
        best_d = sd;
      }
    }
    fmax = std::max(fmax, best_d);
    fratio = std::max(fratio, best_r);
  }
  if (max_distance) *max_distance = fmax;
  return fratio;
}

Deviation BoundaryDeviation(const BoundaryModel& model, const Mesh& mesh, const std::vector<Id>& facet2opp,
                            const std::vector<uint8_t>& facet_mask, std::vector<uint8_t>* bad_facet) {
  Deviation dev;
  const bool is2d = mesh.cell_type == CellType::kQuad4;
  const int fverts = VertsPerFacet(mesh.cell_type);
  if (bad_facet) bad_facet->assign(facet2opp.size(), 0);
  Id fv[4];
  P3 pts[4];
  for (Id f = 0; f < static_cast<Id>(facet2opp.size()); ++f) {
    if (facet2opp[f] != kNone || (!facet_mask.empty() && !facet_mask[f])) continue;
    FacetVerts(mesh, f, fv);
    for (int k = 0; k < fverts; ++k) {
      const double* c = mesh.coords.data() + 3 * static_cast<int64_t>(fv[k]);
      pts[k] = {c[0], c[1], is2d ? 0.0 : c[2]};
    }
    double d = 0;
    const double ratio = model.FacetDeviation(pts, fverts, &d);
    dev.max = std::max(dev.max, d);
    dev.max_ratio = std::max(dev.max_ratio, ratio);
    if (bad_facet && ratio > 1) (*bad_facet)[f] = 1;
  }
  return dev;
}

}  // namespace meshadapt::core
