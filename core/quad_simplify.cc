// SPDX-License-Identifier: Apache-2.0
#include "core/quad_simplify.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <string>
#include <tuple>

#include "absl/strings/str_cat.h"
#include "core/adjacency.h"

namespace meshadapt::core {
namespace {

constexpr int kRounds = 8;       // queue drains, each followed by smoothing sweeps
constexpr int kRoundSweeps = 3;  // Gauss-Seidel sweeps between rounds
constexpr int kLocalSweeps = 2;  // smoothing of the merged node's ring inside an operation
// No cell may grow past this times its target area (without given targets): the budget of removed cells
// then goes to the cells still below their target instead of making a few cells far too large.
constexpr double kMaxGrowth = 1.6;

// The candidates: one slot per diagonal (slot 2c + k: k = 0 joins corners 0-2, k = 1 corners 1-3), keyed by
// squared length over the cell's target area, smallest first, ties by slot. An indexed binary heap, so an
// update replaces the slot's entry instead of leaving stale ones behind (the queue is the engine's main cost).
class CandidateQueue {
 public:
  void Reset(size_t slots) {
    heap_.clear();
    pos_.assign(slots, -1);
    key_.assign(slots, 0);
  }
  bool empty() const { return heap_.empty(); }
  int32_t Top() const { return heap_[0]; }
  // Adds every slot given to Stage since the last Build in linear time.
  void Stage(int32_t slot, double key) {
    key_[slot] = key;
    pos_[slot] = static_cast<int32_t>(heap_.size());
    heap_.push_back(slot);
  }
  void Build() {
    for (int64_t i = static_cast<int64_t>(heap_.size()) / 2; i-- > 0;) Down(static_cast<int32_t>(i));
  }
  void Set(int32_t slot, double key) {
    if (pos_[slot] < 0) {
      Stage(slot, key);
      Up(pos_[slot]);
      return;
    }
    const double old = key_[slot];
    key_[slot] = key;
    if (key < old) {
      Up(pos_[slot]);
    } else {
      Down(pos_[slot]);
    }
  }
  void Erase(int32_t slot) {
    const int32_t i = pos_[slot];
    if (i < 0) return;
    const int32_t last = heap_.back();
    heap_.pop_back();
    pos_[slot] = -1;
    if (last == slot) return;
    heap_[i] = last;
    pos_[last] = i;
    Up(i);
    Down(pos_[last]);
  }

 private:
  bool Less(int32_t a, int32_t b) const { return key_[a] < key_[b] || (key_[a] == key_[b] && a < b); }
  void Place(int32_t i, int32_t slot) {
    heap_[i] = slot;
    pos_[slot] = i;
  }
  void Up(int32_t i) {
    const int32_t slot = heap_[i];
    while (i > 0) {
      const int32_t parent = (i - 1) / 2;
      if (!Less(slot, heap_[parent])) break;
      Place(i, heap_[parent]);
      i = parent;
    }
    Place(i, slot);
  }
  void Down(int32_t i) {
    const int32_t slot = heap_[i];
    const auto n = static_cast<int32_t>(heap_.size());
    while (true) {
      int32_t child = 2 * i + 1;
      if (child >= n) break;
      if (child + 1 < n && Less(heap_[child + 1], heap_[child])) ++child;
      if (!Less(heap_[child], slot)) break;
      Place(i, heap_[child]);
      i = child;
    }
    Place(i, slot);
  }
  std::vector<int32_t> heap_, pos_;
  std::vector<double> key_;
};

class Simplifier {
 public:
  Simplifier(const Mesh& mesh, const std::vector<CellRole>& roles, const std::vector<uint8_t>& locked,
             const QuadSimplifyOptions& options, CoarsenDiagnostics* diag)
      : in_(mesh), roles_(roles), locked_(locked), options_(options), model_(options.boundary), diag_(diag) {}

  PassResult Run();

 private:
  using Quad = std::array<Id, 4>;

  double X(Id v) const { return xy_[2 * static_cast<int64_t>(v)]; }
  double Y(Id v) const { return xy_[2 * static_cast<int64_t>(v) + 1]; }
  void SetPos(Id v, double x, double y) {
    xy_[2 * static_cast<int64_t>(v)] = x;
    xy_[2 * static_cast<int64_t>(v) + 1] = y;
  }
  // As quality.cc's QUAD4 scaled Jacobian (same formula, so the driver's gate agrees).
  double Quality(Id c) const {
    const Quad& q = quad_[c];
    double worst = 1.0;
    for (int i = 0; i < 4; ++i) {
      const Id p = q[i], n = q[(i + 1) % 4], m = q[(i + 3) % 4];
      const double ax = X(n) - X(p), ay = Y(n) - Y(p), bx = X(m) - X(p), by = Y(m) - Y(p);
      const double len = std::sqrt((ax * ax + ay * ay) * (bx * bx + by * by));
      worst = std::min(worst, len > 0 ? (ax * by - ay * bx) / len : 0.0);
    }
    return std::max(worst, -1.0);
  }
  // Signed area (counter-clockwise positive).
  double Area(Id c) const {
    const Quad& q = quad_[c];
    return 0.5 * ((X(q[2]) - X(q[0])) * (Y(q[3]) - Y(q[1])) - (X(q[3]) - X(q[1])) * (Y(q[2]) - Y(q[0])));
  }
  double StarMin(Id v) const {
    double worst = 1.0;
    for (Id c : v2c_[v]) worst = std::min(worst, Quality(c));
    return worst;
  }
  void EdgeNeighbours(Id v, std::vector<Id>* out) const {
    out->clear();
    for (Id c : v2c_[v]) {
      const Quad& q = quad_[c];
      for (int i = 0; i < 4; ++i) {
        if (q[i] != v) continue;
        for (Id w : {q[(i + 1) % 4], q[(i + 3) % 4]}) {
          if (std::find(out->begin(), out->end(), w) == out->end()) out->push_back(w);
        }
      }
    }
  }
  // The nodes joined to v by boundary edges (edges of one cell): those met once among v's cell edges.
  void BoundaryNeighbours(Id v, std::vector<Id>* out) const {
    out->clear();
    std::vector<Id>& seen = scratch_b_;
    seen.clear();
    for (Id c : v2c_[v]) {
      const Quad& q = quad_[c];
      for (int i = 0; i < 4; ++i) {
        if (q[i] != v) continue;
        seen.push_back(q[(i + 1) % 4]);
        seen.push_back(q[(i + 3) % 4]);
      }
    }
    for (Id w : seen) {
      if (std::count(seen.begin(), seen.end(), w) == 1) out->push_back(w);
    }
  }
  // The boundary edges at v stay within hausd of the input boundary (true without a model).
  bool BoundaryWithinHausd(Id v) const {
    if (model_ == nullptr || !boundary_[v] || node_dead_[v]) return true;
    BoundaryNeighbours(v, &scratch_n_);
    for (Id w : scratch_n_) {
      const std::array<std::array<double, 3>, 2> pts = {{{X(v), Y(v), 0}, {X(w), Y(w), 0}}};
      if (model_->FacetDeviation(pts.data(), 2) > 1) return false;
    }
    return true;
  }
  // (x, y) put onto v's smooth part of the input boundary.
  std::array<double, 2> OntoBoundary(Id v, double x, double y) const {
    const double p[3] = {x, y, 0};
    const std::array<double, 3> q = model_->Project(cls_[v], p);
    return {q[0], q[1]};
  }
  static bool Has(const Quad& q, Id v) { return q[0] == v || q[1] == v || q[2] == v || q[3] == v; }
  void Detach(Id c, Id v) {
    std::vector<Id>& row = v2c_[v];
    const auto it = std::find(row.begin(), row.end(), c);
    if (it != row.end()) row.erase(it);
  }

  // The transaction log: first-touch copies of cells and nodes, restored in reverse by Undo.
  void Begin() {
    ++tx_;
    cell_log_.clear();
    node_log_.clear();
    old_min_ = 1.0;
  }
  void SaveCell(Id c) {
    if (cell_tx_[c] == tx_) return;
    cell_tx_[c] = tx_;
    cell_log_.push_back({c, quad_[c], cell_dead_[c], target_[c]});
    if (!cell_dead_[c]) old_min_ = std::min(old_min_, Quality(c));
  }
  void SaveNode(Id v) {
    if (node_tx_[v] == tx_) return;
    node_tx_[v] = tx_;
    node_log_.push_back({v, X(v), Y(v), v2c_[v], node_dead_[v], merged_into_[v]});
  }
  void SaveStar(Id v) {
    for (Id c : v2c_[v]) SaveCell(c);
  }
  void Undo() {
    for (auto it = cell_log_.rbegin(); it != cell_log_.rend(); ++it) {
      quad_[it->c] = it->quad;
      cell_dead_[it->c] = it->dead;
      target_[it->c] = it->target;
    }
    for (auto it = node_log_.rbegin(); it != node_log_.rend(); ++it) {
      SetPos(it->v, it->x, it->y);
      v2c_[it->v] = std::move(it->cells);
      node_dead_[it->v] = it->dead;
      merged_into_[it->v] = it->merged;
    }
  }

  // Moves v towards the mean of its edge neighbours when that does not lower the worst cell of its star.
  // In a transaction, saves what it changes first.
  bool SmoothNode(Id v, bool logged) {
    if (!movable_[v] || node_dead_[v]) return false;
    if (boundary_[v]) {
      // Along the boundary: towards the middle of its two boundary neighbours, projected.
      BoundaryNeighbours(v, &scratch_);
      if (scratch_.size() != 2) return false;
    } else {
      EdgeNeighbours(v, &scratch_);
    }
    if (scratch_.empty()) return false;
    double mx = 0, my = 0;
    for (Id w : scratch_) {
      mx += X(w);
      my += Y(w);
    }
    mx /= static_cast<double>(scratch_.size());
    my /= static_cast<double>(scratch_.size());
    const double x0 = X(v), y0 = Y(v);
    const double before = StarMin(v);
    for (double t : {1.0, 0.5}) {
      double x = x0 + t * (mx - x0), y = y0 + t * (my - y0);
      if (boundary_[v]) {
        const std::array<double, 2> on = OntoBoundary(v, x, y);
        x = on[0];
        y = on[1];
      }
      if (x == x0 && y == y0) return false;
      SetPos(v, x, y);
      if (StarMin(v) >= before && BoundaryWithinHausd(v)) {
        if (logged) {
          SetPos(v, x0, y0);
          SaveNode(v);
          SaveStar(v);
          SetPos(v, x, y);
        }
        return true;
      }
    }
    SetPos(v, x0, y0);
    return false;
  }

  bool RemoveDoublet(Id n);
  bool LocallyConforming(Id c) const;
  bool Collapse(Id q, int k, Id* survivor, std::string* reason);
  bool PickEnds(Id q, Id e1, Id e2, Id* a, Id* c, Id* s, std::string* reason) const;
  bool EndsCanMerge(Id q, Id a, Id c, Id b, Id d, std::string* reason);
  void MergeAcross(Id q, Id a, Id c, Id s);
  void PlaceMerged(Id a, double ax, double ay, double cx, double cy, bool along_boundary);
  bool RotateEdge(Id q, int i);
  int64_t RotationSweep();
  void Push(Id c);

  const Mesh& in_;
  const std::vector<CellRole>& roles_;
  const std::vector<uint8_t>& locked_;
  const QuadSimplifyOptions& options_;
  const BoundaryModel* model_;  // null: boundary nodes stay
  CoarsenDiagnostics* diag_;
  bool sized_ = false;  // options_.target_sizes given
  double max_growth_ = kMaxGrowth;
  std::vector<BoundaryClass> cls_;  // per node, with a model

  std::vector<double> xy_;
  std::vector<Quad> quad_;
  std::vector<uint8_t> cell_dead_, node_dead_, movable_, boundary_;
  std::vector<std::vector<Id>> v2c_;
  std::vector<Id> merged_into_;  // kNone, or the node this one merged into (a removed doublet node: dead, kNone)
  std::vector<double> target_;   // per cell: the area it should reach (4x its area at the start)
  CandidateQueue queue_;
  bool collecting_ = false;  // Push stages (a round's start) instead of updating

  struct CellSave {
    Id c;
    Quad quad;
    uint8_t dead;
    double target;
  };
  struct NodeSave {
    Id v;
    double x, y;
    std::vector<Id> cells;
    uint8_t dead;
    Id merged;
  };
  std::vector<CellSave> cell_log_;
  std::vector<NodeSave> node_log_;
  std::vector<int64_t> cell_tx_, node_tx_;
  int64_t tx_ = 0;
  double old_min_ = 1.0;
  int64_t doublets_in_tx_ = 0;
  int64_t along_boundary_in_tx_ = 0;  // cells with two boundary edges collapsed after the diagonal's
  bool main_along_boundary_ = false;  // the diagonal's own cell had two boundary edges
  std::vector<Id> scratch_, ring_a_, ring_c_;
  mutable std::vector<Id> scratch_b_, scratch_n_;
};

void Simplifier::Push(Id c) {
  const Quad& q = quad_[c];
  for (int k = 0; k < 2; ++k) {
    const int32_t slot = 2 * c + k;
    const Id a = q[k], b = q[k + 2];
    if (cell_dead_[c] || roles_[c] == CellRole::kOutside || (!movable_[a] && !movable_[b]) ||
        (sized_ && Area(c) >= options_.candidate_below * target_[c])) {
      if (!collecting_) queue_.Erase(slot);
      continue;
    }
    const double dx = X(a) - X(b), dy = Y(a) - Y(b);
    // Given targets: the cell's area over its target first (the most refined cells go first), the shorter
    // diagonal of a skewed cell before the longer (a square's diagonal squared is twice its area).
    const double key = sized_ ? (Area(c) + 0.25 * (dx * dx + dy * dy)) / target_[c] : (dx * dx + dy * dy) / target_[c];
    if (collecting_) {
      queue_.Stage(slot, key);
    } else {
      queue_.Set(slot, key);
    }
  }
}

// Interior node n with two cells (n, x, w, y) and (n, y, z, x): one cell (x, w, y, z).
bool Simplifier::RemoveDoublet(Id n) {
  const Id q1 = v2c_[n][0], q2 = v2c_[n][1];
  const Quad a = quad_[q1], b = quad_[q2];
  int i = 0, j = 0;
  while (a[i] != n) ++i;
  while (b[j] != n) ++j;
  const Id x = a[(i + 1) % 4], w = a[(i + 2) % 4], y = a[(i + 3) % 4];
  if (b[(j + 1) % 4] != y || b[(j + 3) % 4] != x) return false;
  const Id z = b[(j + 2) % 4];
  if (z == w || z == x || z == y) return false;
  for (Id v : {n, x, w, y, z}) SaveNode(v);
  SaveCell(q1);
  SaveCell(q2);
  quad_[q1] = {x, w, y, z};
  target_[q1] = std::max(target_[q1], target_[q2]);
  cell_dead_[q2] = 1;
  for (Id v : b) Detach(q2, v);
  Detach(q1, n);
  v2c_[z].push_back(q1);
  node_dead_[n] = 1;
  merged_into_[n] = kNone;
  ++doublets_in_tx_;
  return true;
}

// Every edge of c is shared with at most one other cell, which lists it the other way round.
bool Simplifier::LocallyConforming(Id c) const {
  const Quad& q = quad_[c];
  for (int i = 0; i < 4; ++i) {
    for (int j = i + 1; j < 4; ++j) {
      if (q[i] == q[j]) return false;
    }
  }
  for (int i = 0; i < 4; ++i) {
    const Id u = q[i], w = q[(i + 1) % 4];
    int shared = 0;
    for (Id o : v2c_[u]) {
      if (o == c) continue;
      const Quad& p = quad_[o];
      for (int l = 0; l < 4; ++l) {
        if (p[l] == u && p[(l + 3) % 4] == w) ++shared;
        if (p[l] == u && p[(l + 1) % 4] == w) return false;  // same direction: folded
      }
    }
    if (shared > 1) return false;
  }
  return true;
}

// Which end of q's diagonal (e1, e2) survives (a) and which merges into it (c); s: kNone, or (both ends
// on the boundary) the cell's middle boundary node, in no other cell, that goes with it.
bool Simplifier::PickEnds(Id q, Id e1, Id e2, Id* a, Id* c, Id* s, std::string* reason) const {
  *s = kNone;
  *a = e1;
  *c = e2;
  if (boundary_[e1] && boundary_[e2]) {
    // Only a cell with two boundary edges (e1, s, e2) of one smooth part collapses along the boundary.
    int middles = 0;
    for (Id side : quad_[q]) {
      if (side != e1 && side != e2 && boundary_[side] && v2c_[side].size() == 1) {
        *s = side;
        ++middles;
      }
    }
    if (middles == 2) {
      *reason = "the cell is alone between two boundary runs";
      return false;
    }
    if (*s == kNone) {
      *reason = "both ends of the diagonal are on the boundary";
      return false;
    }
    if (!movable_[*s]) {
      *reason = "the boundary node between the ends must stay";
      return false;
    }
    const auto mergeable = [&](Id v) { return movable_[v] && cls_[v].id == cls_[*s].id; };
    if (!mergeable(*c)) std::swap(*a, *c);
    if (!mergeable(*c)) {
      *reason = "both ends of the diagonal must stay";
      return false;
    }
    return true;
  }
  // A boundary end survives (an interior node never pulls the boundary in); else a movable end merges.
  if (boundary_[*c] || !movable_[*c]) std::swap(*a, *c);
  if (!movable_[*c] || boundary_[*c]) {
    *reason = "both ends of the diagonal must stay";
    return false;
  }
  return true;
}

// No other cell holds both ends, and they share no neighbour but the cell's sides b and d.
bool Simplifier::EndsCanMerge(Id q, Id a, Id c, Id b, Id d, std::string* reason) {
  for (Id o : v2c_[a]) {
    if (o != q && Has(quad_[o], c)) {
      *reason = "another cell holds both ends of the diagonal";
      return false;
    }
  }
  EdgeNeighbours(a, &ring_a_);
  EdgeNeighbours(c, &ring_c_);
  for (Id w : ring_a_) {
    if (w != b && w != d && std::find(ring_c_.begin(), ring_c_.end(), w) != ring_c_.end()) {
      *reason = "the ends of the diagonal share a neighbour";
      return false;
    }
  }
  return true;
}

// Removes q and merges c into a (and drops s, a boundary node of q only, when not kNone). Logged already.
void Simplifier::MergeAcross(Id q, Id a, Id c, Id s) {
  cell_dead_[q] = 1;
  const Quad cell = quad_[q];
  for (Id v : cell) Detach(q, v);
  for (Id o : v2c_[c]) {
    for (Id& v : quad_[o]) {
      if (v == c) v = a;
    }
    v2c_[a].push_back(o);
  }
  v2c_[c].clear();
  node_dead_[c] = 1;
  merged_into_[c] = a;
  if (s != kNone) {
    node_dead_[s] = 1;
    merged_into_[s] = a;
  }
}

// The merged node (unless it must stay): the best of a few positions. On the boundary: where it was, or,
// when both ends were on it, the projected midpoint or where c was.
void Simplifier::PlaceMerged(Id a, double ax, double ay, double cx, double cy, bool along_boundary) {
  if (node_dead_[a] || !movable_[a]) return;
  const double mid_x = 0.5 * (ax + cx), mid_y = 0.5 * (ay + cy);
  std::vector<std::array<double, 2>> tries;
  if (boundary_[a]) {
    tries.push_back({ax, ay});
    if (along_boundary) {
      tries.push_back(OntoBoundary(a, mid_x, mid_y));
      tries.push_back({cx, cy});
    }
  } else {
    EdgeNeighbours(a, &scratch_);
    double mx = 0, my = 0;
    for (Id w : scratch_) {
      mx += X(w);
      my += Y(w);
    }
    mx /= static_cast<double>(std::max<size_t>(1, scratch_.size()));
    my /= static_cast<double>(std::max<size_t>(1, scratch_.size()));
    tries = {{mid_x, mid_y}, {0.5 * (mid_x + mx), 0.5 * (mid_y + my)}, {mx, my}, {ax, ay}, {cx, cy}};
  }
  double best = -2;
  std::array<double, 2> at = tries[0];
  for (const auto& p : tries) {
    SetPos(a, p[0], p[1]);
    const double s = StarMin(a);
    if (s > best) {
      best = s;
      at = p;
    }
  }
  SetPos(a, at[0], at[1]);
}

bool Simplifier::Collapse(Id q, int k, Id* survivor, std::string* reason) {
  // a survives, c merges into it. A node that must stay (boundary, region border, interface) can only
  // survive, and keeps its position: nothing outside the region changes.
  const Id b = quad_[q][k + 1], d = quad_[q][(k + 3) % 4];
  Id a, c, s;
  if (!PickEnds(q, quad_[q][k], quad_[q][k + 2], &a, &c, &s, reason)) return false;
  if (!EndsCanMerge(q, a, c, b, d, reason)) return false;
  *survivor = a;
  Begin();
  doublets_in_tx_ = 0;
  along_boundary_in_tx_ = 0;
  main_along_boundary_ = s != kNone;
  for (Id v : {a, b, c, d}) SaveNode(v);
  SaveStar(a);
  SaveStar(c);
  const double cx = X(c), cy = Y(c), ax = X(a), ay = Y(a);
  MergeAcross(q, a, c, s);
  PlaceMerged(a, ax, ay, cx, cy, s != kNone);
  std::vector<Id> merged = {a};
  // Doublets the collapse leaves (at b, d, and at the neighbours of removed doublets), and cells left with
  // two boundary edges of one smooth part, collapsed along the boundary.
  std::vector<Id> work = {b, d};
  while (!work.empty()) {
    const Id n = work.back();
    work.pop_back();
    if (node_dead_[n]) continue;
    if (boundary_[n]) {
      if (model_ == nullptr || v2c_[n].size() != 1 || !movable_[n]) continue;
      const Id p = v2c_[n][0];
      int i = 0;
      while (quad_[p][i] != n) ++i;
      const Id e1 = quad_[p][(i + 1) % 4], opp = quad_[p][(i + 2) % 4], e2 = quad_[p][(i + 3) % 4];
      Id pa, pc, ps;
      if (!PickEnds(p, e1, e2, &pa, &pc, &ps, reason) || !EndsCanMerge(p, pa, pc, n, opp, reason)) {
        *reason = "it leaves a cell with two boundary edges that cannot be collapsed";
        Undo();
        return false;
      }
      for (Id v : {pa, pc, n, opp}) SaveNode(v);
      SaveStar(pa);
      SaveStar(pc);
      const double pcx = X(pc), pcy = Y(pc), pax = X(pa), pay = Y(pa);
      MergeAcross(p, pa, pc, ps);
      PlaceMerged(pa, pax, pay, pcx, pcy, /*along_boundary=*/true);
      merged.push_back(pa);
      ++along_boundary_in_tx_;
      work.push_back(opp);
      work.push_back(pa);
      continue;
    }
    if (v2c_[n].size() > 2) continue;
    if (!movable_[n] || v2c_[n].size() < 2) {
      *reason = "it leaves a doublet at a node that must stay";
      Undo();
      return false;
    }
    const Quad cell = quad_[v2c_[n][0]];
    if (!RemoveDoublet(n)) {
      *reason = "it leaves a doublet that cannot be removed";
      Undo();
      return false;
    }
    for (Id v : cell) {
      if (v != n) work.push_back(v);
    }
  }
  // The cheap size check, then a few monotone sweeps over the merged nodes' rings.
  for (Id m : merged) {
    if (node_dead_[m]) continue;
    for (Id o : v2c_[m]) {
      if (Area(o) > max_growth_ * target_[o]) {
        *reason = "a cell around it would grow past the target size";
        Undo();
        return false;
      }
    }
  }
  for (Id m : merged) {
    if (node_dead_[m]) continue;
    for (int sweep = 0; sweep < kLocalSweeps; ++sweep) {
      EdgeNeighbours(m, &ring_a_);
      for (Id w : ring_a_) SmoothNode(w, /*logged=*/true);
      SmoothNode(m, /*logged=*/true);
    }
  }
  const double floor = std::min(options_.quality_floor, old_min_);
  for (const CellSave& cs : cell_log_) {
    if (cell_dead_[cs.c]) continue;
    if (!LocallyConforming(cs.c)) {
      *reason = "the cells around it would not stay conforming";
      Undo();
      return false;
    }
    if (Quality(cs.c) < floor) {
      *reason = "a cell around it would fall below the quality floor";
      Undo();
      return false;
    }
  }
  for (const NodeSave& ns : node_log_) {
    if (!BoundaryWithinHausd(ns.v)) {
      *reason = "a boundary edge would leave the input boundary by more than hausd";
      Undo();
      return false;
    }
  }
  return true;
}

// Tarini's edge rotation: the edge (u, w) between q = (u, w, a, b) and its neighbour (w, u, c, d) is replaced
// by a-c or b-d in the hexagon (w, a, b, u, c, d), when that raises the worse of the two cells' scaled
// Jacobians. Nodes do not move; u and w lose a cell, so interior ones must keep three.
bool Simplifier::RotateEdge(Id q, int i) {
  const Quad& p = quad_[q];
  const Id u = p[i], w = p[(i + 1) % 4], a = p[(i + 2) % 4], b = p[(i + 3) % 4];
  Id r = kNone;
  int j = 0;
  for (Id o : v2c_[u]) {
    if (o == q) continue;
    for (int l = 0; l < 4; ++l) {
      if (quad_[o][l] == w && quad_[o][(l + 1) % 4] == u) {
        r = o;
        j = l;
      }
    }
  }
  if (r == kNone || cell_dead_[r] || roles_[r] == CellRole::kOutside || roles_[q] == CellRole::kOutside ||
      in_.cell_blocks[r] != in_.cell_blocks[q]) {
    return false;
  }
  const Id c = quad_[r][(j + 2) % 4], d = quad_[r][(j + 3) % 4];
  const std::array<Id, 6> hex = {w, a, b, u, c, d};
  for (int x = 0; x < 6; ++x) {
    for (int y = x + 1; y < 6; ++y) {
      if (hex[x] == hex[y]) return false;
    }
  }
  for (Id v : {u, w}) {
    if (!boundary_[v] && v2c_[v].size() <= 3) return false;
  }
  const double before = std::min(Quality(q), Quality(r));
  const Quad old_q = quad_[q], old_r = quad_[r];
  const std::array<std::array<Quad, 2>, 2> options = {{{{{a, b, u, c}, {c, d, w, a}}}, {{{b, u, c, d}, {d, w, a, b}}}}};
  const std::array<std::array<Id, 2>, 2> new_edge = {{{a, c}, {b, d}}};
  int best = -1;
  double best_q = before + 1e-3;
  for (int o = 0; o < 2; ++o) {
    EdgeNeighbours(new_edge[o][0], &scratch_);
    if (std::find(scratch_.begin(), scratch_.end(), new_edge[o][1]) != scratch_.end()) continue;
    quad_[q] = options[o][0];
    quad_[r] = options[o][1];
    const double after = std::min(Quality(q), Quality(r));
    if (after > best_q) {
      best_q = after;
      best = o;
    }
  }
  quad_[q] = old_q;
  quad_[r] = old_r;
  if (best < 0) return false;
  Begin();
  for (Id v : hex) SaveNode(v);
  SaveCell(q);
  SaveCell(r);
  for (Id cell : {q, r}) {
    for (Id v : quad_[cell]) Detach(cell, v);
  }
  quad_[q] = options[best][0];
  quad_[r] = options[best][1];
  for (Id cell : {q, r}) {
    for (Id v : quad_[cell]) v2c_[v].push_back(cell);
  }
  if (!LocallyConforming(q) || !LocallyConforming(r)) {
    Undo();
    return false;
  }
  return true;
}

int64_t Simplifier::RotationSweep() {
  int64_t rotated = 0;
  for (Id q = 0; q < static_cast<Id>(quad_.size()); ++q) {
    if (cell_dead_[q] || roles_[q] == CellRole::kOutside) continue;
    for (int i = 0; i < 4; ++i) rotated += RotateEdge(q, i);
  }
  return rotated;
}

PassResult Simplifier::Run() {
  const Id nv = in_.nverts(), nc = in_.ncells();
  xy_.resize(2 * static_cast<size_t>(nv));
  for (Id v = 0; v < nv; ++v)
    SetPos(v, in_.coords[3 * static_cast<int64_t>(v)], in_.coords[3 * static_cast<int64_t>(v) + 1]);
  quad_.resize(nc);
  v2c_.assign(nv, {});
  for (Id c = 0; c < nc; ++c) {
    for (int i = 0; i < 4; ++i) {
      quad_[c][i] = in_.cell(c)[i];
      v2c_[quad_[c][i]].push_back(c);
    }
  }
  cell_dead_.assign(nc, 0);
  target_.resize(nc);
  sized_ = options_.target_sizes.size() == static_cast<size_t>(nc);
  if (sized_) max_growth_ = options_.max_growth;
  for (Id c = 0; c < nc; ++c) {
    const double t = sized_ ? options_.target_sizes[c] * options_.target_sizes[c] : 4.0 * Area(c);
    target_[c] = std::max(t, 1e-300);
  }
  node_dead_.assign(nv, 0);
  merged_into_.assign(nv, kNone);
  cell_tx_.assign(nc, 0);
  node_tx_.assign(nv, 0);
  boundary_.assign(nv, 0);
  const absl::StatusOr<std::vector<Id>> adj = BuildFacetAdjacency(in_);
  if (!adj.ok()) {
    PassResult none = UnchangedPass(in_, roles_, locked_);
    none.notes.push_back("local simplification: the mesh is not conforming");
    return none;
  }
  for (Id f = 0; f < static_cast<Id>(adj->size()); ++f) {
    if ((*adj)[f] != kNone) continue;
    Id fv[2];
    FacetVerts(in_, f, fv);
    boundary_[fv[0]] = boundary_[fv[1]] = 1;
  }
  if (model_ != nullptr) cls_ = model_->Classify(in_, *adj);
  movable_.assign(nv, 0);
  for (Id v = 0; v < nv; ++v) {
    // Boundary nodes move only on a smooth part of the model's boundary.
    const bool place_ok = !boundary_[v] || (model_ != nullptr && cls_[v].kind == BoundaryKind::kSmooth);
    bool ok = !locked_[v] && place_ok && !v2c_[v].empty();
    for (Id c : v2c_[v]) {
      ok = ok && roles_[c] != CellRole::kOutside && in_.cell_blocks[c] == in_.cell_blocks[v2c_[v][0]];
    }
    movable_[v] = ok;
  }
  int64_t region = 0;
  for (Id c = 0; c < nc; ++c) region += roles_[c] != CellRole::kOutside;
  const auto target = static_cast<int64_t>(options_.remove_fraction * static_cast<double>(region));

  int64_t removed = 0, collapses = 0, doublets = 0, along_boundary = 0;
  int rounds = 0;
  int64_t rotations = 0;
  std::map<std::string, int64_t> undone;
  std::vector<std::pair<Id, Id>> ops;  // (operation index, merged node)
  std::string reason;
  for (int round = 0; round < kRounds && removed < target; ++round) {
    if (options_.should_stop && options_.should_stop()) break;
    // Heapify once (linear) rather than push every cell: the queue is the engine's main cost.
    queue_.Reset(2 * static_cast<size_t>(nc));
    collecting_ = true;
    for (Id c = 0; c < nc; ++c) Push(c);
    collecting_ = false;
    queue_.Build();
    ++rounds;
    const int64_t removed_before = removed;
    while (!queue_.empty() && removed < target) {
      const int32_t slot = queue_.Top();
      queue_.Erase(slot);
      const Id cell = slot / 2;
      const int k = slot % 2;
      Id a = kNone;
      if (!Collapse(cell, k, &a, &reason)) {
        ++undone[reason];
        continue;
      }
      ++collapses;
      doublets += doublets_in_tx_;
      along_boundary += along_boundary_in_tx_ + (main_along_boundary_ ? 1 : 0);
      removed += 1 + doublets_in_tx_ + along_boundary_in_tx_;
      ops.push_back({static_cast<Id>(ops.size()), a});
      for (const CellSave& s : cell_log_) Push(s.c);
    }
    if (removed == removed_before) break;
    rotations += RotationSweep();
    for (int sweep = 0; sweep < kRoundSweeps; ++sweep) {
      for (Id v = 0; v < nv; ++v) SmoothNode(v, /*logged=*/false);
    }
  }
  diag_->doublets_removed += doublets;

  PassResult out;
  std::vector<Id> old2new(nv, kNone);
  for (Id v = 0; v < nv; ++v) {
    if (node_dead_[v] || v2c_[v].empty()) continue;
    old2new[v] = static_cast<Id>(out.vert2input.size());
    out.vert2input.push_back(v);
    out.vert_locked.push_back(locked_[v]);
    out.mesh.coords.insert(out.mesh.coords.end(), {X(v), Y(v), in_.coords[3 * static_cast<int64_t>(v) + 2]});
  }
  out.mesh.cell_type = CellType::kQuad4;
  for (Id c = 0; c < nc; ++c) {
    if (cell_dead_[c]) continue;
    for (Id v : quad_[c]) out.mesh.cell2verts.push_back(old2new[v]);
    out.mesh.cell_blocks.push_back(in_.cell_blocks[c]);
    out.cell_roles.push_back(roles_[c]);
    out.cell2input.push_back(c);
  }
  auto follow = [&](Id v) {
    while (merged_into_[v] != kNone) v = merged_into_[v];
    return node_dead_[v] ? kNone : old2new[v];
  };
  out.input2output.resize(nv);
  for (Id v = 0; v < nv; ++v) out.input2output[v] = follow(v);
  for (const auto& [index, node] : ops) {
    const Id w = follow(node);
    out.pair_nodes.push_back({{0, index}, w == kNone ? std::vector<Id>{} : std::vector<Id>{w}});
  }
  out.changed = collapses > 0;
  out.pairs = static_cast<int>(collapses);
  std::string note = absl::StrCat("local simplification: ", collapses, " diagonal collapses, ", doublets,
                                  " doublets removed, ", along_boundary, " collapses along the boundary, ", rotations, " edge rotations, ", removed, " of ", region,
                                  " cells (target ", target, ") in ", rounds, " rounds");
  for (const auto& [why, count] : undone) absl::StrAppend(&note, "; undone ", count, "x: ", why);
  out.notes.push_back(std::move(note));
  return out;
}

}  // namespace

PassResult RunQuadSimplify(const Mesh& mesh, const std::vector<CellRole>& cell_roles,
                           const std::vector<uint8_t>& vert_locked, const QuadSimplifyOptions& options,
                           CoarsenDiagnostics* diag) {
  Simplifier s(mesh, cell_roles, vert_locked, options, diag);
  return s.Run();
}

}  // namespace meshadapt::core
