// SPDX-License-Identifier: Apache-2.0
#include "core/smooth.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/adjacency.h"
#include "core/csr.h"
#include "core/quality.h"
#include "core/reference_cell.h"

namespace meshadapt::core {
namespace {

// A free boundary node slides in [kSlideMin, kSlideMax] of the segment between its boundary neighbours, so it
// never reaches them and the boundary polyline keeps its order.
constexpr double kSlideMin = 0.05, kSlideMax = 0.95;
// Relative tolerance on |cross| / (|e1| |e2|) for "three boundary nodes are collinear".
constexpr double kCollinearTol = 1e-12;
// A Laplacian target closer than this (relative to the local edge length) is not a move.
constexpr double kTinyMove = 1e-12;
// An optimiser move must raise the node's objective by more than this to count.
constexpr double kMinGain = 1e-9;
// Ascent steps per node visit. Few on purpose: solving each node's max-min exactly leaves ties that the
// Gauss-Seidel sweeps then only creep out of (jittered gmsh mesh, optimiser alone, 20 sweeps: 12 steps
// stalled at 0.19, 3 reached 0.50).
constexpr int kMaxIters = 3;

struct Vec2 {
  double x = 0, y = 0;
};
Vec2 operator+(Vec2 a, Vec2 b) { return {a.x + b.x, a.y + b.y}; }
Vec2 operator-(Vec2 a, Vec2 b) { return {a.x - b.x, a.y - b.y}; }
Vec2 operator*(double s, Vec2 a) { return {s * a.x, s * a.y}; }
double Dot(Vec2 a, Vec2 b) { return a.x * b.x + a.y * b.y; }
double Cross(Vec2 a, Vec2 b) { return a.x * b.y - a.y * b.x; }
Vec2 Perp(Vec2 a) { return {-a.y, a.x}; }  // d(w x v)/dv = Perp(w)

Vec2 Pos(const Mesh& mesh, Id v) {
  const double* p = mesh.coords.data() + 3 * static_cast<int64_t>(v);
  return {p[0], p[1]};
}
void SetPos(Mesh* mesh, Id v, Vec2 x) {
  double* p = mesh->coords.data() + 3 * static_cast<int64_t>(v);
  p[0] = x.x;
  p[1] = x.y;
}

enum class Kind : uint8_t { kFixed, kInterior, kSlide };

// The free nodes and the cells touching them, numbered locally so that the sweeps work on compact arrays.
struct Local {
  std::vector<Id> node2vert;  // free node -> mesh vertex, increasing
  std::vector<Id> vert2node;  // mesh vertex -> free node or kNone
  std::vector<Kind> kind;
  std::vector<Id> bprev, bnext;                    // boundary neighbours (mesh vertices) of slide nodes
  std::vector<Id> node_off;                        // node -> slots [node_off[i], node_off[i+1])
  std::vector<Id> slot_cell;                       // local cell of the slot
  std::vector<Id> slot_next, slot_opp, slot_prev;  // QUAD4: the other vertices of that cell, in order
  std::vector<Id> cell2mesh;                       // local cell -> mesh cell
  std::vector<double> sj;                          // ScaledJacobian of each local cell, kept current

  Id nnodes() const { return static_cast<Id>(node2vert.size()); }
  Id ncells() const { return static_cast<Id>(cell2mesh.size()); }
  double MinOver(Id i, const std::vector<double>& cell_values) const {
    double q = std::numeric_limits<double>::infinity();
    for (Id s = node_off[i]; s < node_off[i + 1]; ++s) q = std::min(q, cell_values[slot_cell[s]]);
    return q;
  }
  double MinQuality() const {
    double q = 1.0;  // the minimum over no cells: nothing to improve
    for (double c : sj) q = std::min(q, c);
    return q;
  }
};

// The cells touching free nodes, their current quality, and (QUAD4) each free node's kind.
bool BuildLocal(const Mesh& mesh, absl::Span<const uint8_t> vert_is_free, Local* local) {
  absl::StatusOr<std::vector<Id>> facet2opp = BuildFacetAdjacency(mesh);
  if (!facet2opp.ok()) return false;
  const Csr vert2cells = BuildVertexToCells(mesh);
  const int nk = mesh.verts_per_cell();
  local->vert2node.assign(mesh.nverts(), kNone);
  for (Id v = 0; v < mesh.nverts(); ++v) {
    if (!vert_is_free[v] || vert2cells.row(v).empty()) continue;
    local->vert2node[v] = local->nnodes();
    local->node2vert.push_back(v);
  }
  std::vector<Id> cell2local(mesh.ncells(), kNone);
  local->node_off.assign(1, 0);
  local->node_off.reserve(local->node2vert.size() + 1);
  int64_t nslots = 0;
  for (Id v : local->node2vert) nslots += vert2cells.row(v).size();
  local->slot_cell.reserve(nslots);
  if (nk == Quad4::kVerts) {
    local->slot_next.reserve(nslots);
    local->slot_opp.reserve(nslots);
    local->slot_prev.reserve(nslots);
  }
  for (Id v : local->node2vert) {
    for (Id c : vert2cells.row(v)) {
      if (cell2local[c] == kNone) {
        cell2local[c] = local->ncells();
        local->cell2mesh.push_back(c);
      }
      const Id* cell = mesh.cell(c);
      const int lv = static_cast<int>(std::find(cell, cell + nk, v) - cell);
      local->slot_cell.push_back(cell2local[c]);
      if (nk == Quad4::kVerts) {
        local->slot_next.push_back(cell[(lv + 1) % 4]);
        local->slot_opp.push_back(cell[(lv + 2) % 4]);
        local->slot_prev.push_back(cell[(lv + 3) % 4]);
      }
    }
    local->node_off.push_back(static_cast<Id>(local->slot_cell.size()));
  }
  local->sj.resize(local->ncells());
  for (Id c = 0; c < local->ncells(); ++c) local->sj[c] = ScaledJacobian(mesh, local->cell2mesh[c]);

  const Id nn = local->nnodes();
  local->kind.assign(nn, Kind::kFixed);
  local->bprev.assign(nn, kNone);
  local->bnext.assign(nn, kNone);
  if (mesh.cell_type != CellType::kQuad4) return true;  // HEX8: no moves yet (nodes stay kFixed)

  // Boundary edges run with the cell on their left: a -> b gives b's predecessor and a's successor.
  std::vector<int8_t> nin(nn, 0), nout(nn, 0);
  Id fv[2];
  for (Id f = 0; f < static_cast<Id>(facet2opp->size()); ++f) {
    if ((*facet2opp)[f] != kNone) continue;
    FacetVerts(mesh, f, fv);
    if (const Id a = local->vert2node[fv[0]]; a != kNone) {
      local->bnext[a] = fv[1];
      nout[a] = static_cast<int8_t>(std::min(nout[a] + 1, 2));
    }
    if (const Id b = local->vert2node[fv[1]]; b != kNone) {
      local->bprev[b] = fv[0];
      nin[b] = static_cast<int8_t>(std::min(nin[b] + 1, 2));
    }
  }
  for (Id i = 0; i < nn; ++i) {
    if (nin[i] == 0 && nout[i] == 0) {
      local->kind[i] = Kind::kInterior;
    } else if (nin[i] == 1 && nout[i] == 1) {  // else a node where two boundary loops touch: it stays
      const Vec2 a = Pos(mesh, local->bprev[i]), v = Pos(mesh, local->node2vert[i]), b = Pos(mesh, local->bnext[i]);
      const Vec2 e1 = v - a, e2 = b - v;
      const double lengths = std::sqrt(Dot(e1, e1) * Dot(e2, e2));
      if (lengths > 0 && std::abs(Cross(e1, e2)) <= kCollinearTol * lengths && Dot(e1, e2) > 0) {
        local->kind[i] = Kind::kSlide;
      }
    }
  }
  return true;
}

// The segment a free boundary node may use: a + s (b - a), s in [lo, hi].
struct Segment {
  Vec2 a, d;
  double lo = kSlideMin, hi = kSlideMax;
  double Param(Vec2 x) const { return Dot(x - a, d) / Dot(d, d); }
  Vec2 At(double s) const { return a + std::clamp(s, lo, hi) * d; }
  Vec2 Project(Vec2 x) const { return At(Param(x)); }
};

Segment SlideSegment(const Mesh& mesh, const Local& local, Id i) {
  const Vec2 a = Pos(mesh, local.bprev[i]);
  return {a, Pos(mesh, local.bnext[i]) - a};
}

// The Laplacian target of a node at x from its cells (x, n, o, p counter-clockwise): at a regular node (4
// cells inside, 2 on a straight side) the mean of its edge neighbours, elsewhere the mean of the cells'
// vertex centroids weighted by |area|. Measured (min scaled Jacobian): on perturbed grids the edge mean
// reaches 0.99 and the centroid 0.93-0.97; on split-triangle and gmsh meshes the edge mean can leave cells
// inverted where the centroid reaches 0.6; mixed, 0.99 on grids and 0.62-0.68 on those.
class LaplacianSum {
 public:
  void Add(Vec2 x, Vec2 n, Vec2 o, Vec2 p) {
    const double w = std::abs(Cross(o - x, p - n));  // twice the area, from the diagonals
    centroids_ = centroids_ + (0.25 * w) * (x + n + o + p);
    weight_ += w;
    edges_ = edges_ + n + p;
    ++ncells_;
  }
  Vec2 Target(Vec2 x, bool on_boundary) const {
    if (ncells_ == (on_boundary ? 2 : 4)) return (0.5 / ncells_) * edges_;
    return weight_ > 0 ? (1.0 / weight_) * centroids_ : x;
  }

 private:
  Vec2 centroids_, edges_;
  double weight_ = 0;
  int ncells_ = 0;
};

// Projected onto the slide segment for boundary nodes. scale2: mean squared length of the node's edges.
Vec2 LaplacianTarget(const Mesh& mesh, const Local& local, Id i, double* scale2) {
  const Vec2 x = Pos(mesh, local.node2vert[i]);
  LaplacianSum sum;
  double len2 = 0;
  for (Id s = local.node_off[i]; s < local.node_off[i + 1]; ++s) {
    const Vec2 n = Pos(mesh, local.slot_next[s]), p = Pos(mesh, local.slot_prev[s]);
    sum.Add(x, n, Pos(mesh, local.slot_opp[s]), p);
    len2 += Dot(n - x, n - x) + Dot(p - x, p - x);
  }
  *scale2 = len2 / (2.0 * (local.node_off[i + 1] - local.node_off[i]));
  const bool slide = local.kind[i] == Kind::kSlide;
  const Vec2 target = sum.Target(x, slide);
  return slide ? SlideSegment(mesh, local, i).Project(target) : target;
}

// Jacobi sweeps: every target comes from the previous sweep's positions; then the moves that would lower
// their node's minimum scaled Jacobian are undone, all at once and again until none is left, so the result
// does not depend on the node order. Returns the number of sweeps that moved something.
int RunLaplacian(Mesh* mesh, Local* local, int max_sweeps) {
  const Id nn = local->nnodes();
  std::vector<Vec2> old_pos(nn), target(nn);
  std::vector<uint8_t> moving(nn, 0);
  std::vector<double> sj_new = local->sj;
  std::vector<int> cell_stamp(local->ncells(), -1), node_stamp(nn, -1);
  int stamp = 0;
  std::vector<Id> movers, touched, work, failed;

  auto step_ok = [&](Id i) {
    // Strict: letting a step lower a good neighbourhood down to a floor (say 0.5) ends worse on grids.
    double old_min = std::numeric_limits<double>::infinity(), new_min = std::numeric_limits<double>::infinity();
    for (Id s = local->node_off[i]; s < local->node_off[i + 1]; ++s) {
      old_min = std::min(old_min, local->sj[local->slot_cell[s]]);
      new_min = std::min(new_min, sj_new[local->slot_cell[s]]);
    }
    if (new_min < old_min) return false;
    if (local->kind[i] != Kind::kSlide) return true;
    const Vec2 a = Pos(*mesh, local->bprev[i]), b = Pos(*mesh, local->bnext[i]);
    const Vec2 x = Pos(*mesh, local->node2vert[i]);
    return Dot(x - a, b - a) > 0 && Dot(b - x, b - a) > 0;  // still strictly between (they may move too)
  };

  int sweeps = 0;
  for (int sweep = 0; sweep < max_sweeps; ++sweep) {
    movers.clear();
    for (Id i = 0; i < nn; ++i) {
      if (local->kind[i] == Kind::kFixed) continue;
      double scale2 = 0;
      const Vec2 t = LaplacianTarget(*mesh, *local, i, &scale2);
      const Vec2 x = Pos(*mesh, local->node2vert[i]);
      if (Dot(t - x, t - x) <= kTinyMove * kTinyMove * scale2) continue;
      old_pos[i] = x;
      target[i] = t;
      movers.push_back(i);
    }
    if (movers.empty()) break;
    ++sweeps;
    for (Id i : movers) {
      SetPos(mesh, local->node2vert[i], target[i]);
      moving[i] = 1;
    }
    ++stamp;
    touched.clear();
    for (Id i : movers) {
      for (Id s = local->node_off[i]; s < local->node_off[i + 1]; ++s) {
        const Id c = local->slot_cell[s];
        if (cell_stamp[c] == stamp) continue;
        cell_stamp[c] = stamp;
        touched.push_back(c);
        sj_new[c] = ScaledJacobian(*mesh, local->cell2mesh[c]);
      }
    }
    work = movers;
    while (!work.empty()) {
      failed.clear();
      for (Id i : work) {
        if (moving[i] && !step_ok(i)) failed.push_back(i);
      }
      for (Id i : failed) {
        SetPos(mesh, local->node2vert[i], old_pos[i]);
        moving[i] = 0;
      }
      // Undoing a move changes its cells: recheck the movers that share them.
      ++stamp;
      work.clear();
      for (Id i : failed) {
        for (Id s = local->node_off[i]; s < local->node_off[i + 1]; ++s) {
          const Id c = local->slot_cell[s];
          if (cell_stamp[c] == stamp) continue;
          cell_stamp[c] = stamp;
          const Id mc = local->cell2mesh[c];
          sj_new[c] = ScaledJacobian(*mesh, mc);
          for (int k = 0; k < 4; ++k) {
            const Id j = local->vert2node[mesh->cell(mc)[k]];
            if (j != kNone && moving[j] && node_stamp[j] != stamp) {
              node_stamp[j] = stamp;
              work.push_back(j);
            }
          }
        }
      }
    }
    for (Id c : touched) local->sj[c] = sj_new[c];
    Id moved = 0;
    for (Id i : movers) {
      moved += moving[i];
      moving[i] = 0;
    }
    if (moved == 0) break;
  }
  return sweeps;
}

// Minimum-norm point of the convex hull of g[0..m): the steepest ascent direction of min_k (f_k) when the
// f_k with these gradients are active. Zero when the origin is in the hull (a local max-min point).
Vec2 MinNormPoint(const std::vector<Vec2>& g) {
  const int m = static_cast<int>(g.size());
  Vec2 best = g[0];
  double best2 = Dot(best, best);
  for (int i = 0; i < m; ++i) {
    if (Dot(g[i], g[i]) < best2) {
      best = g[i];
      best2 = Dot(best, best);
    }
    for (int j = i + 1; j < m; ++j) {
      const Vec2 e = g[j] - g[i];
      const double ee = Dot(e, e);
      if (ee <= 0) continue;
      const Vec2 q = g[i] + std::clamp(-Dot(g[i], e) / ee, 0.0, 1.0) * e;
      if (Dot(q, q) < best2) {
        best = q;
        best2 = Dot(q, q);
      }
    }
  }
  // The closest hull edge is the answer only if every gradient lies beyond it; else the origin is inside.
  for (const Vec2& gk : g) {
    if (Dot(gk, best) < best2 * (1 - 1e-9)) return {};
  }
  return best;
}

// One free node with its cells frozen around it: the max-min objective over the corners that depend on it.
class NodeProblem {
 public:
  void Load(const Mesh& mesh, const Local& local, Id i) {
    cells_.clear();
    double len2 = 0;
    for (Id s = local.node_off[i]; s < local.node_off[i + 1]; ++s) {
      PatchCell pc;
      pc.n = Pos(mesh, local.slot_next[s]);
      pc.o = Pos(mesh, local.slot_opp[s]);
      pc.p = Pos(mesh, local.slot_prev[s]);
      const double on2 = Dot(pc.o - pc.n, pc.o - pc.n), op2 = Dot(pc.o - pc.p, pc.o - pc.p);
      pc.lon = std::sqrt(on2);
      pc.lop = std::sqrt(op2);
      len2 += on2 + op2;
      cells_.push_back(pc);
    }
    // The outer ring's edges do not depend on the node: a fixed scale for the untangling measure.
    scale2_ = len2 / (2.0 * static_cast<double>(cells_.size()));
    slide_ = local.kind[i] == Kind::kSlide;
    if (slide_) {
      seg_ = SlideSegment(mesh, local, i);
      const double s0 = seg_.Param(Pos(mesh, local.node2vert[i]));
      seg_.lo = std::min(kSlideMin, s0);  // never force a node back into the band: only the search is bounded
      seg_.hi = std::max(kSlideMax, s0);
      const double len = std::sqrt(Dot(seg_.d, seg_.d));
      dir_ = (1.0 / len) * seg_.d;
    }
  }
  bool ok() const { return !cells_.empty() && scale2_ > 0; }
  double length() const { return std::sqrt(scale2_); }
  Vec2 Project(Vec2 x) const { return slide_ ? seg_.Project(x) : x; }

  Vec2 LaplacianPoint(Vec2 x) const {
    LaplacianSum sum;
    for (const PatchCell& c : cells_) sum.Add(x, c.n, c.o, c.p);
    return Project(sum.Target(x, slide_));
  }

  // Objective with one scale for both regimes: the minimum corner scaled Jacobian in (0, 1] when every
  // dependent corner is positive, else -1 + min(corner cross product) / scale^2 <= -1, which (unlike the
  // scaled Jacobian, flat at -1) keeps rising as an inverted corner opens up.
  double Objective(Vec2 x) const {
    double min_cross = std::numeric_limits<double>::infinity(), min_sj = min_cross;
    for (const PatchCell& c : cells_) {
      const Vec2 vn = c.n - x, vp = c.p - x;
      const double ln = std::sqrt(Dot(vn, vn)), lp = std::sqrt(Dot(vp, vp));
      const double cv = Cross(vn, vp), cn = Cross(c.o - c.n, x - c.n), cp = Cross(x - c.p, c.o - c.p);
      min_cross = std::min({min_cross, cv, cn, cp});
      if (min_cross > 0) min_sj = std::min({min_sj, cv / (ln * lp), cn / (c.lon * ln), cp / (lp * c.lop)});
    }
    return min_cross > 0 ? min_sj : -1.0 + min_cross / scale2_;
  }

  // Steepest ascent direction (unit, or zero) of the objective's regime at x, over the corners within
  // `active` of the minimum.
  Vec2 AscentDirection(Vec2 x, double active) {
    values_.clear();
    grads_.clear();
    bool tangled = false;
    for (const PatchCell& c : cells_) {
      tangled =
          tangled || Cross(c.n - x, c.p - x) <= 0 || Cross(c.o - c.n, x - c.n) <= 0 || Cross(x - c.p, c.o - c.p) <= 0;
    }
    for (const PatchCell& c : cells_) {
      const Vec2 vn = c.n - x, vp = c.p - x, nx = x - c.n, px = x - c.p;
      const double cv = Cross(vn, vp), cn = Cross(c.o - c.n, nx), cp = Cross(px, c.o - c.p);
      const Vec2 gv = Perp(c.p - c.n), gn = Perp(c.o - c.n), gp = -1.0 * Perp(c.o - c.p);
      if (tangled) {
        const double w = 1.0 / scale2_;
        values_.insert(values_.end(), {w * cv, w * cn, w * cp});
        grads_.insert(grads_.end(), {w * gv, w * gn, w * gp});
        continue;
      }
      const double ln2 = Dot(vn, vn), lp2 = Dot(vp, vp), ln = std::sqrt(ln2), lp = std::sqrt(lp2);
      const double fv = cv / (ln * lp), fn = cn / (c.lon * ln), fp = cp / (lp * c.lop);
      values_.insert(values_.end(), {fv, fn, fp});
      grads_.insert(grads_.end(),
                    {(1.0 / (ln * lp)) * gv + fv * ((1.0 / ln2) * vn + (1.0 / lp2) * vp),
                     (1.0 / (c.lon * ln)) * gn - (fn / ln2) * nx, (1.0 / (lp * c.lop)) * gp - (fp / lp2) * px});
    }
    const double vmin = *std::min_element(values_.begin(), values_.end());
    active_.clear();
    for (size_t k = 0; k < values_.size(); ++k) {
      if (values_[k] > vmin + active) continue;
      const Vec2 g = grads_[k];
      active_.push_back(slide_ ? Dot(g, dir_) * dir_ : g);
    }
    const Vec2 d = MinNormPoint(active_);
    const double len = std::sqrt(Dot(d, d));
    return len > 0 ? (1.0 / len) * d : Vec2{};
  }

  // Backtracking line search from x along unit direction d, first step *h; doubles while that keeps
  // improving. On success updates x, f and *h.
  bool LineSearch(Vec2 d, Vec2* x, double* f, double* h) const {
    const double h_min = 1e-7 * length();
    for (double t = *h; t >= h_min; t *= 0.25) {
      Vec2 y = Project(*x + t * d);
      double fy = Objective(y);
      if (!(fy > *f)) continue;
      for (int k = 0; k < 3; ++k) {
        const Vec2 z = Project(*x + 2 * t * d);
        const double fz = Objective(z);
        if (!(fz > fy)) break;
        y = z;
        fy = fz;
        t *= 2;
      }
      *x = y;
      *f = fy;
      *h = t;
      return true;
    }
    return false;
  }

  // Compass poll around x (both ways along the segment for a boundary node), for kinks the active set
  // misjudged. Takes the best improving point.
  bool Poll(Vec2* x, double* f, double* h) const {
    static constexpr double kDiag = 0.70710678118654752;
    static constexpr Vec2 kDirs[8] = {{1, 0},  {kDiag, kDiag},   {0, 1},  {-kDiag, kDiag},
                                      {-1, 0}, {-kDiag, -kDiag}, {0, -1}, {kDiag, -kDiag}};
    for (double t = *h; t >= 1e-4 * *h; t *= 0.1) {
      Vec2 best = *x;
      double fbest = *f;
      for (int k = 0; k < (slide_ ? 2 : 8); ++k) {
        const Vec2 d = slide_ ? (k == 0 ? dir_ : -1.0 * dir_) : kDirs[k];
        const Vec2 y = Project(*x + t * d);
        const double fy = Objective(y);
        if (fy > fbest) {
          best = y;
          fbest = fy;
        }
      }
      if (fbest > *f) {
        *x = best;
        *f = fbest;
        *h = t;
        return true;
      }
    }
    return false;
  }

  // Local max-min search from x0: the Laplacian point as a first guess, then active-set steepest ascent
  // with a poll when that stalls. Returns the best point and its objective.
  Vec2 Optimize(Vec2 x0, double* f_out) {
    Vec2 x = x0;
    double f = Objective(x0);
    const Vec2 lap = LaplacianPoint(x0);
    if (const double fl = Objective(lap); fl > f) {
      x = lap;
      f = fl;
    }
    double h = 0.05 * length();
    for (int it = 0; it < kMaxIters; ++it) {
      bool moved = false, stationary = false;
      for (const double active : {1e-6, 1e-2}) {
        const Vec2 d = AscentDirection(x, active);
        if (d.x == 0 && d.y == 0) {
          stationary = true;
          break;
        }
        if (LineSearch(d, &x, &f, &h)) {
          moved = true;
          break;
        }
      }
      if (stationary) break;
      if (!moved && !Poll(&x, &f, &h)) break;
    }
    *f_out = f;
    return x;
  }

 private:
  struct PatchCell {
    Vec2 n, o, p;     // next, opposite and previous vertex of the node in one cell
    double lon, lop;  // |o - n|, |o - p|
  };
  std::vector<PatchCell> cells_;
  double scale2_ = 0;
  bool slide_ = false;
  Segment seg_;
  Vec2 dir_;
  std::vector<double> values_;
  std::vector<Vec2> grads_, active_;
};

// Gauss-Seidel max-min sweeps in node order over the free nodes of poor cells. A node is revisited only
// after something around it moved. Returns the sweeps run.
int RunOptimizer(Mesh* mesh, Local* local, const SmoothOptions& options, int64_t* moves) {
  const Id nn = local->nnodes();
  std::vector<uint8_t> stale(nn, 1);
  std::vector<double> new_sj;
  NodeProblem problem;
  int sweeps = 0;
  for (int sweep = 0; sweep < options.optimize_sweeps; ++sweep) {
    ++sweeps;
    bool improved = false;
    for (Id i = 0; i < nn; ++i) {
      if (local->kind[i] == Kind::kFixed || !stale[i]) continue;
      stale[i] = 0;
      const double old_min = local->MinOver(i, local->sj);
      if (!(old_min < options.optimize_below || old_min <= 0)) continue;
      problem.Load(*mesh, *local, i);
      if (!problem.ok()) continue;
      const Id v = local->node2vert[i];
      const Vec2 x0 = Pos(*mesh, v);
      const double f0 = problem.Objective(x0);
      double f = f0;
      const Vec2 x = problem.Optimize(x0, &f);
      if (!(f > f0 + kMinGain)) continue;
      // Judge the move by the library's own measure before keeping it.
      SetPos(mesh, v, x);
      new_sj.clear();
      double new_min = std::numeric_limits<double>::infinity();
      for (Id s = local->node_off[i]; s < local->node_off[i + 1]; ++s) {
        new_sj.push_back(ScaledJacobian(*mesh, local->cell2mesh[local->slot_cell[s]]));
        new_min = std::min(new_min, new_sj.back());
      }
      if (old_min > 0 && new_min < old_min) {
        SetPos(mesh, v, x0);
        continue;
      }
      for (Id s = local->node_off[i]; s < local->node_off[i + 1]; ++s) {
        const Id c = local->slot_cell[s];
        local->sj[c] = new_sj[s - local->node_off[i]];
        const Id* cell = mesh->cell(local->cell2mesh[c]);
        for (int k = 0; k < 4; ++k) {
          if (const Id j = local->vert2node[cell[k]]; j != kNone && j != i) stale[j] = 1;
        }
      }
      ++*moves;
      improved = true;
    }
    if (!improved) break;
  }
  return sweeps;
}

}  // namespace

SmoothStats Smooth(Mesh* mesh, absl::Span<const uint8_t> vert_is_free, const SmoothOptions& options) {
  SmoothStats stats;
  if (mesh == nullptr || static_cast<int64_t>(vert_is_free.size()) != mesh->nverts() || mesh->ncells() == 0) {
    return stats;
  }
  Local local;
  if (!BuildLocal(*mesh, vert_is_free, &local)) return stats;
  stats.min_before = local.MinQuality();
  if (mesh->cell_type == CellType::kQuad4) {
    stats.laplacian_sweeps = RunLaplacian(mesh, &local, options.laplacian_sweeps);
    stats.optimize_sweeps = RunOptimizer(mesh, &local, options, &stats.moves);
  }
  stats.min_after = local.MinQuality();  // exact: every move updated its cells with ScaledJacobian
  return stats;
}

}  // namespace meshadapt::core
