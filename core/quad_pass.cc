// SPDX-License-Identifier: Apache-2.0
#include "core/quad_pass.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>
#include <string>

#include "absl/strings/str_cat.h"
#include "core/adjacency.h"
#include "core/boundary_model.h"
#include "core/csr.h"
#include "core/pillow.h"
#include "core/quad_dual.h"
#include "core/undo_union_find.h"

namespace meshadapt::core {
namespace {

// Local edges of a pillow quad (u, v, v', u'): 0 the outside edge, 2 the inside edge, 1 = (v, v') and
// 3 = (u', u) its rungs. Walking the pillow chord forward leaves through edge 1.
constexpr int kOutsideEdge = 0;
constexpr int kNextRung = 1;
constexpr int kInsideEdge = 2;
constexpr int kPrevRung = 3;

// ---------------------------------------------------------------------------------------------------
// Node classification: what a node may be merged with.

struct NodeInfo {
  std::vector<uint8_t> boundary;  // on a mesh-boundary edge
  std::vector<uint8_t> corner;    // boundary node that is not in the middle of a straight run
  std::vector<Id> run;            // straight boundary run id (kNone off the boundary; corners: one of two)
  std::vector<Id> run2;           // corners: the other run
  std::vector<int64_t> blocks;    // key of the set of blocks around the node (0: one block)
  std::vector<uint8_t> fixed;     // used by a cell that is neither region nor current pillow
};

bool Collinear(const double* a, const double* b, const double* c) {
  const double ux = b[0] - a[0], uy = b[1] - a[1], wx = c[0] - b[0], wy = c[1] - b[1];
  const double cross = ux * wy - uy * wx;
  const double scale = std::hypot(ux, uy) * std::hypot(wx, wy);
  return ux * wx + uy * wy > 0 && std::abs(cross) <= 1e-12 * scale;
}

// With a boundary model, corners and runs come from it (a run is a smooth part of the input boundary, a
// corner a model corner or a node between facets of two parts or of a cut); without one, from exact
// collinearity.
NodeInfo ClassifyNodes(const Mesh& mesh, const std::vector<Id>& facet2opp, const Csr& vert2cells,
                       const std::vector<uint8_t>& cell_is_movable, const BoundaryModel* model) {
  const Id n = mesh.nverts();
  NodeInfo info;
  info.boundary.assign(n, 0);
  info.corner.assign(n, 0);
  info.run.assign(n, kNone);
  info.run2.assign(n, kNone);
  info.blocks.assign(n, 0);
  info.fixed.assign(n, 0);
  // Boundary neighbours: next (along the boundary, cell on the left) and prev.
  std::vector<Id> next(n, kNone), prev(n, kNone);
  std::vector<int> nbedges(n, 0);
  for (Id f = 0; f < static_cast<Id>(facet2opp.size()); ++f) {
    if (facet2opp[f] != kNone) continue;
    const Id* c = mesh.cell(f / 4);
    const Id a = c[f % 4], b = c[(f % 4 + 1) % 4];
    next[a] = b;
    prev[b] = a;
    info.boundary[a] = info.boundary[b] = 1;
    ++nbedges[a];
    ++nbedges[b];
  }
  auto p = [&mesh](Id v) { return mesh.coords.data() + 3 * static_cast<int64_t>(v); };
  if (model) {
    std::vector<int32_t> facet_part;
    const std::vector<BoundaryClass> cls = model->Classify(mesh, facet2opp, &facet_part);
    for (Id f = 0; f < static_cast<Id>(facet2opp.size()); ++f) {
      if (facet2opp[f] != kNone) continue;
      const Id* c = mesh.cell(f / 4);
      info.run[c[f % 4]] = facet_part[f];               // the edge leaving the node
      info.run2[c[(f % 4 + 1) % 4]] = facet_part[f];    // the edge entering it
    }
    for (Id v = 0; v < n; ++v) {
      if (!info.boundary[v]) continue;
      info.corner[v] = nbedges[v] != 2 || next[v] == kNone || prev[v] == kNone || cls[v].kind != BoundaryKind::kSmooth;
      if (!info.corner[v]) info.run2[v] = kNone;
    }
    // Fall through to the block keys below.
  } else {
    for (Id v = 0; v < n; ++v) {
      if (!info.boundary[v]) continue;
      info.corner[v] =
          nbedges[v] != 2 || next[v] == kNone || prev[v] == kNone || !Collinear(p(prev[v]), p(v), p(next[v]));
    }
  }
  // Runs: walk from each corner along `next` until the next corner; boundary loops with no corner get one.
  Id nruns = 0;
  auto walk = [&](Id start) {
    const Id id = nruns++;
    Id v = start;
    for (int64_t guard = 0; guard <= n; ++guard) {
      const Id w = next[v];
      if (w == kNone) break;
      if (info.corner[w]) {
        info.run2[w] = id;
        break;
      }
      if (info.run[w] != kNone) break;
      info.run[w] = id;
      v = w;
    }
    if (info.corner[start] && info.run[start] == kNone) info.run[start] = id;
  };
  for (Id v = 0; v < n && !model; ++v) {
    if (info.boundary[v] && info.corner[v]) walk(v);
  }
  for (Id v = 0; v < n && !model; ++v) {
    if (info.boundary[v] && info.run[v] == kNone) {
      info.corner[v] = 1;  // a loop without corners: pin one node so runs have ends
      walk(v);
    }
  }
  for (Id v = 0; v < n; ++v) {
    int32_t lo = 0, hi = 0;
    bool first = true, multi = false;
    for (Id c : vert2cells.row(v)) {
      const int32_t b = mesh.cell_blocks[c];
      if (first) {
        lo = hi = b;
        first = false;
      } else if (b != lo || b != hi) {
        multi = true;
        lo = std::min(lo, b);
        hi = std::max(hi, b);
      }
      if (!cell_is_movable[c]) info.fixed[v] = 1;
    }
    // Two-block interfaces are the common case; a pair (lo, hi) identifies them. Three or more blocks at a
    // node make it a feature point (corner-like).
    if (multi) {
      int count = 0;
      int32_t seen[3];
      for (Id c : vert2cells.row(v)) {
        const int32_t b = mesh.cell_blocks[c];
        if (std::find(seen, seen + count, b) == seen + count && count < 3) seen[count++] = b;
      }
      info.blocks[v] = count > 2
                           ? -1 - static_cast<int64_t>(v)
                           : (static_cast<int64_t>(static_cast<uint32_t>(lo)) << 32 | static_cast<uint32_t>(hi)) | 1;
    }
  }
  return info;
}

// ---------------------------------------------------------------------------------------------------

struct Piece {
  std::vector<Id> cells;  // pillow quads in walking order
  bool closed = false;
};

struct Candidate {
  int32_t piece;
  int32_t s, t;                   // crossing positions on the piece; t = -1 for a chord ending on the boundary
  std::vector<ChordStep> inside;  // region quads from the s crossing to the t crossing (or the boundary)
  bool boundary_end = false;
};

class Pass {
 public:
  Pass(const Mesh& mesh, const std::vector<CellRole>& roles, const std::vector<uint8_t>& locked,
       const std::set<PairKey>& banned, CoarsenDiagnostics* diag)
      : in_(mesh), in_roles_(roles), in_locked_(locked), banned_(banned), diag_(diag) {}

  PassResult Run();
  void set_boundary(const BoundaryModel* boundary) { boundary_ = boundary; }

 private:
  bool Pillow();
  void TracePieces();
  void FindCandidates();
  bool RungsCompatible(const std::vector<ChordStep>& steps) const;
  std::pair<int32_t, std::vector<int>> LongestChain(const std::vector<int>& cands, int piece) const;
  struct PairPlan {
    int a, b;  // candidates, A outside B
    int32_t piece;
    int32_t near_a, near_b, far_a, far_b;  // crossing positions; far_* = -1 for boundary-ended chords
    PairKey key;
  };
  // The stages of Run after pillowing and candidates (defined beside it).
  struct ChainPlan {
    int piece;
    int32_t cut;
    std::vector<int> chain;
  };
  std::vector<ChainPlan> PlanChains();
  int64_t PlanPairs(const std::vector<ChainPlan>& plans, std::vector<PairPlan>* pairs) const;
  PassResult RunAlone(PassResult none);
  bool ApplyPair(const PairPlan& plan);
  bool Commit(bool ok, std::string why, size_t uf_mark, const std::vector<Id>& killed, const std::vector<Id>& touched,
              PairKey key);
  bool SetupPlain();
  void InitEdit();
  void FindBoundaryChords();
  bool ExtractAlone(int index);
  void Collapse(Id pillow_cell, bool toward_next, std::vector<Id>* touched);
  bool ClassAllowed(Id root, std::string* why) const;
  PassResult Compact();
  PassResult Finish(int accepted);  // compaction and doublet cleanup after `accepted` operations
  void Reject(const std::string& reason) { ++diag_->chords_rejected[reason]; }

  const Mesh& in_;
  const std::vector<CellRole>& in_roles_;
  const std::vector<uint8_t>& in_locked_;
  const std::set<PairKey>& banned_;
  CoarsenDiagnostics* diag_;
  const BoundaryModel* boundary_ = nullptr;

  Mesh mesh_;  // after pillowing; nodes/cells are only marked dead later
  std::vector<CellRole> roles_;
  std::vector<uint8_t> locked_;
  std::vector<uint8_t> is_pillow_;  // cells of this pass's pillow
  std::vector<Id> pillow2facet_;
  std::vector<Id> facet2opp_;
  Csr vert2cells_;
  NodeInfo info_;
  std::vector<Piece> pieces_;
  std::vector<int32_t> cell_piece_, cell_pos_;
  std::vector<Candidate> cands_;
  std::vector<std::vector<ChordStep>> alone_;  // chosen chords that lie in the region from boundary to boundary
  int64_t alone_gain_ = 0;
  std::vector<int32_t> owner_;  // cell -> chosen-family candidate crossing it
  std::vector<int32_t> run_stamp_;
  std::vector<uint8_t> dead_;
  std::vector<Id> block_cells_;  // live cells per block index
  std::vector<int32_t> cell_block_index_;
  std::unique_ptr<UndoableUnionFind> uf_;
  std::vector<std::pair<PairKey, std::vector<Id>>> pair_touched_;
  Id npillow_ = 0;
};

bool Pass::Pillow() {
  std::vector<uint8_t> in_region(in_.ncells(), 0);
  for (Id c = 0; c < in_.ncells(); ++c) in_region[c] = in_roles_[c] == CellRole::kRegion;
  Pillowed p = PillowCells(in_, BuildFacetAdjacency(in_).value(), in_region, boundary_);
  roles_ = in_roles_;
  locked_ = in_locked_;
  npillow_ = static_cast<Id>(p.pillow2facet.size());
  pillow2facet_ = std::move(p.pillow2facet);
  mesh_ = std::move(p.mesh);
  if (npillow_ == 0) return false;
  roles_.resize(mesh_.ncells(), CellRole::kTransition);
  locked_.resize(mesh_.nverts(), 0);
  is_pillow_.assign(mesh_.ncells(), 0);
  std::fill(is_pillow_.end() - npillow_, is_pillow_.end(), 1);
  return true;
}

void Pass::TracePieces() {
  const Id first = mesh_.ncells() - npillow_;
  cell_piece_.assign(mesh_.ncells(), -1);
  cell_pos_.assign(mesh_.ncells(), -1);
  for (Id start = first; start < mesh_.ncells(); ++start) {
    if (cell_piece_[start] >= 0) continue;
    // Walk back to the piece's first quad (an open piece) or around to `start` (closed).
    Id head = start;
    bool closed = false;
    for (Id guard = 0; guard <= npillow_; ++guard) {
      const Id g = facet2opp_[4 * static_cast<int64_t>(head) + kPrevRung];
      if (g == kNone) break;
      if (g / 4 == start) {
        closed = true;
        break;
      }
      head = g / 4;
    }
    if (closed) head = start;
    Piece piece;
    piece.closed = closed;
    const int32_t id = static_cast<int32_t>(pieces_.size());
    Id cur = head;
    while (cur != kNone && cell_piece_[cur] < 0) {
      cell_piece_[cur] = id;
      cell_pos_[cur] = static_cast<int32_t>(piece.cells.size());
      piece.cells.push_back(cur);
      const Id g = facet2opp_[4 * static_cast<int64_t>(cur) + kNextRung];
      cur = g == kNone ? kNone : g / 4;
    }
    pieces_.push_back(std::move(piece));
  }
}

// Rungs must merge compatible nodes: a chord along the boundary or a block interface would merge a feature
// node with one off its feature, and one ending at a corner would move it.
bool Pass::RungsCompatible(const std::vector<ChordStep>& steps) const {
  for (const ChordStep& st : steps) {
    const Id* c = mesh_.cell(st.cell);
    for (int e : {static_cast<int>(st.entry), st.entry ^ 2}) {
      const Id a = c[e], b = c[(e + 1) % 4];
      if (info_.boundary[a] != info_.boundary[b] || info_.blocks[a] != info_.blocks[b] ||
          (info_.boundary[a] && (info_.corner[a] || info_.corner[b] || info_.run[a] != info_.run[b]))) {
        return false;
      }
    }
  }
  return true;
}

void Pass::FindCandidates() {
  std::vector<int32_t> stamp(mesh_.ncells(), -1);
  int32_t walk_id = 0;
  for (int32_t pi = 0; pi < static_cast<int32_t>(pieces_.size()); ++pi) {
    const Piece& piece = pieces_[pi];
    for (int32_t pos = 0; pos < static_cast<int32_t>(piece.cells.size()); ++pos) {
      const Id pc = piece.cells[pos];
      ++walk_id;
      Candidate cand;
      cand.piece = pi;
      cand.s = pos;
      cand.t = -1;
      Id g = facet2opp_[4 * static_cast<int64_t>(pc) + kInsideEdge];
      bool bad = false;
      std::string why;
      while (true) {
        if (g == kNone) {
          cand.boundary_end = true;
          break;
        }
        const Id c = g / 4;
        const int entry = g % 4;
        if (is_pillow_[c]) {
          if (entry != kInsideEdge) {
            bad = true;
            why = "enters the pillow sideways";
          } else if (cell_piece_[c] != pi) {
            bad = true;
            why = "links two pillow pieces";
          } else {
            cand.t = cell_pos_[c];
          }
          break;
        }
        if (roles_[c] != CellRole::kRegion) {
          bad = true;
          why = "leaves the region";
          break;
        }
        if (stamp[c] == walk_id) {
          bad = true;
          why = "self-intersecting";
          break;
        }
        stamp[c] = walk_id;
        cand.inside.push_back({c, static_cast<int8_t>(entry)});
        g = facet2opp_[4 * static_cast<int64_t>(c) + (entry ^ 2)];
      }
      if (!bad && cand.t >= 0 && cand.t < cand.s) continue;  // found from its other end
      ++diag_->chords_considered;
      if (bad) {
        Reject(why);
        continue;
      }
      if (cand.inside.empty()) {
        Reject("no region cells between its crossings");
        continue;
      }
      if (cand.t == cand.s) {
        Reject("crosses the pillow twice at one quad");
        continue;
      }
      if (!ChordSidesDisjoint(mesh_, cand.inside)) {
        Reject("self-touching");
        continue;
      }
      if (!RungsCompatible(cand.inside)) {
        Reject("runs along the boundary, a corner or a block interface");
        continue;
      }
      cands_.push_back(std::move(cand));
    }
  }
}

// Longest chain of nested candidates on one piece, outermost first, and the cut it was found with.
// Closed pieces: the cuts just after every crossing are tried (nesting depends on where the loop is cut);
// open pieces: positions as they are. In cut coordinates a chain has lo increasing and hi decreasing.
std::pair<int32_t, std::vector<int>> Pass::LongestChain(const std::vector<int>& cands, int piece) const {
  const Piece& pc = pieces_[piece];
  const int32_t len = static_cast<int32_t>(pc.cells.size());
  std::vector<int32_t> cuts = {0};
  if (pc.closed) {
    for (int i : cands) {
      cuts.push_back((cands_[i].s + 1) % len);
      cuts.push_back((cands_[i].t + 1) % len);
    }
    std::sort(cuts.begin(), cuts.end());
    cuts.erase(std::unique(cuts.begin(), cuts.end()), cuts.end());
  }
  std::pair<int32_t, std::vector<int>> best = {0, {}};
  struct Item {
    int32_t lo, hi;
    int index;
  };
  std::vector<Item> items;
  std::vector<int32_t> tail_keys;
  std::vector<int> tail_items, prev;
  for (int32_t cut : cuts) {
    items.clear();
    for (int i : cands) {
      int32_t a = (cands_[i].s - cut + len) % len, b = (cands_[i].t - cut + len) % len;
      if (a > b) std::swap(a, b);
      items.push_back({a, b, i});
    }
    // Strict nesting: lo increasing, hi decreasing. Equal lo sorted by hi ascending, so two of them never
    // chain. Then the longest strictly increasing run of -hi (patience sorting).
    std::sort(items.begin(), items.end(),
              [](const Item& x, const Item& y) { return x.lo != y.lo ? x.lo < y.lo : x.hi < y.hi; });
    tail_keys.clear();
    tail_items.clear();
    prev.assign(items.size(), -1);
    for (int k = 0; k < static_cast<int>(items.size()); ++k) {
      const int32_t key = -items[k].hi;
      const int at = static_cast<int>(std::lower_bound(tail_keys.begin(), tail_keys.end(), key) - tail_keys.begin());
      if (at > 0) prev[k] = tail_items[at - 1];
      if (at == static_cast<int>(tail_keys.size())) {
        tail_keys.push_back(key);
        tail_items.push_back(k);
      } else {
        tail_keys[at] = key;
        tail_items[at] = k;
      }
    }
    if (tail_items.size() <= best.second.size()) continue;
    std::vector<int> chain;
    for (int k = tail_items.back(); k >= 0; k = prev[k]) chain.push_back(items[k].index);
    std::reverse(chain.begin(), chain.end());
    best = {cut, std::move(chain)};
  }
  return best;
}

bool Pass::ClassAllowed(Id root, std::string* why) const {
  const std::vector<Id>& m = uf_->Members(root);
  if (m.size() < 2) return true;
  int nboundary = 0, ncorner = 0, nfixed = 0;
  const double* fixed_at = nullptr;
  Id corner = kNone;
  for (Id v : m) {
    nboundary += info_.boundary[v];
    if (info_.corner[v]) {
      ++ncorner;
      corner = v;
    }
    if (info_.fixed[v]) {
      const double* p = mesh_.coords.data() + 3 * static_cast<int64_t>(v);
      if (fixed_at && (p[0] != fixed_at[0] || p[1] != fixed_at[1] || p[2] != fixed_at[2])) ++nfixed;
      if (!fixed_at) fixed_at = p;
      nfixed = std::max(nfixed, 1);
    }
    if (info_.blocks[v] != info_.blocks[m[0]]) {
      *why = "would merge nodes of different block interfaces";
      return false;
    }
  }
  if (nfixed > 1) {
    *why = "would merge two fixed nodes";
    return false;
  }
  if (nboundary != 0 && nboundary != static_cast<int>(m.size())) {
    *why = "would merge a boundary node with an interior node";
    return false;
  }
  if (ncorner > 1) {
    *why = "would merge two corners";
    return false;
  }
  if (nboundary > 0) {
    for (Id v : m) {
      if (v == corner) continue;
      const Id r = info_.run[v];
      if (corner != kNone ? (r != info_.run[corner] && r != info_.run2[corner]) : r != info_.run[m[0]]) {
        *why = "would merge nodes of different boundary sides";
        return false;
      }
    }
  }
  return true;
}

// Face collapse of crossing quad (u, v, v', u'): the inside turns toward the neighbour across the rung on
// the partner's side. Toward next (rung 1): v swallows u'; toward prev (rung 3): u swallows v'. The
// original node keeps its position (it is fixed: outside cells use it).
void Pass::Collapse(Id pc, bool toward_next, std::vector<Id>* touched) {
  const Id* c = mesh_.cell(pc);
  const Id keep = toward_next ? c[1] : c[0];
  const Id gone = toward_next ? c[3] : c[2];
  uf_->Union(keep, gone);
  touched->push_back(keep);
  touched->push_back(gone);
  dead_[pc] = 1;
}

bool Pass::ApplyPair(const PairPlan& plan) {
  const Candidate& a = cands_[plan.a];
  const Candidate& b = cands_[plan.b];
  const Piece& piece = pieces_[plan.piece];
  const int32_t len = static_cast<int32_t>(piece.cells.size());
  const bool open_pair = plan.far_a < 0;
  // At the near end A turns toward next (B's crossing comes after A's), B toward prev; at the far end the
  // other way round. On open pieces the end quads are never collapsed (they hold boundary rungs).
  std::vector<std::pair<int32_t, bool>> collapses = {{plan.near_a, true}, {plan.near_b, false}};
  if (!open_pair) {
    collapses.push_back({plan.far_a, false});
    collapses.push_back({plan.far_b, true});
  }
  for (auto [pos, next] : collapses) {
    if (!piece.closed && (pos == 0 || pos == len - 1)) return false;
    if (dead_[piece.cells[pos]]) return false;
  }
  const size_t uf_mark = uf_->Mark();
  std::vector<Id> killed;
  std::vector<Id> touched;
  auto kill = [&](Id c) {
    if (!dead_[c]) {
      dead_[c] = 1;
      killed.push_back(c);
    }
  };
  auto rung = [&](Id x, Id y) {
    touched.push_back(x);
    touched.push_back(y);
    uf_->Union(x, y);
  };
  for (auto [pos, next] : collapses) {
    killed.push_back(piece.cells[pos]);
    Collapse(piece.cells[pos], next, &touched);
  }
  // The chord to extract: A inside, the bridge at the far end, B inside, the bridge at the near end. A
  // bridge is the pillow quads strictly between the two crossings of an end.
  std::vector<Id> bridge;
  auto add_between = [&](int32_t from, int32_t to) {  // from before to, walking next
    for (int32_t p = (from + 1) % len; p != to; p = (p + 1) % len) bridge.push_back(piece.cells[p]);
  };
  add_between(plan.near_a, plan.near_b);
  if (!open_pair) add_between(plan.far_b, plan.far_a);
  bool ok = true;
  std::string why;
  for (Id pc : bridge) {
    if (dead_[pc]) {
      ok = false;
      why = "bridge already used";
      break;
    }
    const Id* c = mesh_.cell(pc);
    rung(c[1], c[2]);
    rung(c[3], c[0]);
    kill(pc);
  }
  for (const Candidate* cand : {&a, &b}) {
    for (const ChordStep& st : cand->inside) {
      if (dead_[st.cell]) {
        ok = false;
        why = "chords overlap";
        break;
      }
      const Id* c = mesh_.cell(st.cell);
      const int e = st.entry;
      rung(c[e], c[(e + 1) % 4]);
      rung(c[(e + 2) % 4], c[(e + 3) % 4]);
      kill(st.cell);
    }
  }
  return Commit(ok, why, uf_mark, killed, touched, plan.key);
}

// Checks a batch of merges and cell deletions (the class rules, then the local topology around every
// merged node) and keeps it, or undoes it exactly.
bool Pass::Commit(bool ok, std::string why, size_t uf_mark, const std::vector<Id>& killed,
                  const std::vector<Id>& touched, PairKey key) {
  // Checks: merge rules per class, then the local topology of every cell around a merged node.
  std::vector<Id> roots;
  if (ok) {
    for (Id v : touched) roots.push_back(uf_->Find(v));
    std::sort(roots.begin(), roots.end());
    roots.erase(std::unique(roots.begin(), roots.end()), roots.end());
    for (Id r : roots) {
      if (!ClassAllowed(r, &why)) {
        ok = false;
        break;
      }
    }
  }
  if (ok) {
    // Cells around merged nodes, before (all, with the pre-pair merges) and after (live).
    std::vector<Id> around;
    for (Id r : roots) {
      for (Id v : uf_->Members(r)) {
        for (Id c : vert2cells_.row(v)) around.push_back(c);
      }
    }
    std::sort(around.begin(), around.end());
    around.erase(std::unique(around.begin(), around.end()), around.end());
    // Blocks must keep a cell.
    for (Id c : killed) --block_cells_[cell_block_index_[c]];
    for (Id c : killed) {
      if (block_cells_[cell_block_index_[c]] <= 0) {
        ok = false;
        why = "a block would lose all its cells";
      }
    }
    struct EdgeUse {
      Id lo, hi;
      int8_t dir;
      bool operator<(const EdgeUse& o) const { return lo != o.lo ? lo < o.lo : hi != o.hi ? hi < o.hi : dir < o.dir; }
    };
    std::vector<EdgeUse> uses;
    for (Id c : around) {
      if (dead_[c]) continue;
      const Id* cv = mesh_.cell(c);
      Id r[4];
      for (int i = 0; i < 4; ++i) r[i] = uf_->Find(cv[i]);
      for (int i = 0; i < 4 && ok; ++i) {
        for (int j = i + 1; j < 4; ++j) {
          if (r[i] == r[j]) {
            ok = false;
            why = "a cell would lose a node";
          }
        }
      }
      for (int i = 0; i < 4; ++i) {
        const Id x = r[i], y = r[(i + 1) % 4];
        if (!std::binary_search(roots.begin(), roots.end(), x) && !std::binary_search(roots.begin(), roots.end(), y))
          continue;
        uses.push_back({std::min(x, y), std::max(x, y), static_cast<int8_t>(x < y)});
      }
    }
    std::sort(uses.begin(), uses.end());
    int single = 0;
    for (size_t i = 0; i < uses.size() && ok;) {
      size_t j = i;
      while (j < uses.size() && uses[j].lo == uses[i].lo && uses[j].hi == uses[i].hi) ++j;
      if (j - i > 2) {
        ok = false;
        why = "an edge would be shared by three cells";
      } else if (j - i == 2 && uses[i].dir == uses[i + 1].dir) {
        ok = false;
        why = "orientation would flip";
      } else if (j - i == 1) {
        ++single;
        if (!info_.boundary[uses[i].lo] || !info_.boundary[uses[i].hi]) {
          // an edge with one cell must lie on the mesh boundary
          bool lo_b = false, hi_b = false;
          for (Id v : uf_->Members(uf_->Find(uses[i].lo))) lo_b |= info_.boundary[v];
          for (Id v : uf_->Members(uf_->Find(uses[i].hi))) hi_b |= info_.boundary[v];
          if (!lo_b || !hi_b) {
            ok = false;
            why = "would open a hole";
          }
        }
      }
      i = j;
    }
    (void)single;
    if (!ok) {
      for (Id c : killed) ++block_cells_[cell_block_index_[c]];
    }
  }
  if (!ok) {
    uf_->Undo(uf_mark);
    for (Id c : killed) dead_[c] = 0;
    ++diag_->operations_backed_out;
    ++diag_->backed_out[why];
    return false;
  }
  diag_->chords_extracted += 1;
  pair_touched_.push_back({key, touched});
  return true;
}

PassResult Pass::Compact() {
  // A class takes a corner's position, else a fixed node's, else the mean (of boundary nodes only, which
  // the merge rules make all of them when any is).
  return CompactMerged({&mesh_, uf_.get(), &dead_, &roles_, &locked_, in_.nverts(), mesh_.ncells() - npillow_,
                        &pillow2facet_, &pair_touched_},
                       [this](const std::vector<Id>& m) {
                         for (Id w : m) {
                           if (info_.corner[w]) return w;
                         }
                         for (Id w : m) {
                           if (info_.fixed[w]) return w;
                         }
                         return m.size() == 1 ? m[0] : kNone;
                       });
}

// Removes interior nodes with exactly two cells: (v, x, w, y) + (v, y, z, x) -> (x, w, y, z).
int64_t RemoveDoublets(PassResult* r) {
  Mesh* mesh = &r->mesh;
  std::vector<CellRole>* roles = &r->cell_roles;
  int64_t removed = 0;
  for (int round = 0; round < 8; ++round) {
    absl::StatusOr<std::vector<Id>> adj = BuildFacetAdjacency(*mesh);
    if (!adj.ok()) return removed;
    std::vector<uint8_t> boundary(mesh->nverts(), 0);
    for (Id f = 0; f < static_cast<Id>(adj->size()); ++f) {
      if ((*adj)[f] != kNone) continue;
      Id fv[2];
      FacetVerts(*mesh, f, fv);
      boundary[fv[0]] = boundary[fv[1]] = 1;
    }
    const Csr vert2cells = BuildVertexToCells(*mesh);
    std::vector<uint8_t> dead(mesh->ncells(), 0), busy(mesh->ncells(), 0);
    int64_t found = 0;
    for (Id v = 0; v < mesh->nverts(); ++v) {
      if (boundary[v] || vert2cells.row(v).size() != 2) continue;
      const Id q1 = vert2cells.row(v)[0], q2 = vert2cells.row(v)[1];
      if (busy[q1] || busy[q2] || mesh->cell_blocks[q1] != mesh->cell_blocks[q2]) continue;
      Id* a = mesh->cell2verts.data() + 4 * static_cast<int64_t>(q1);
      const Id* b = mesh->cell(q2);
      int i = 0;
      while (a[i] != v) ++i;
      const Id x = a[(i + 1) % 4], w = a[(i + 2) % 4], y = a[(i + 3) % 4];
      int j = 0;
      while (b[j] != v) ++j;
      if (b[(j + 1) % 4] != y || b[(j + 3) % 4] != x) continue;
      const Id z = b[(j + 2) % 4];
      if (z == w || z == x || z == y) continue;
      a[0] = x;
      a[1] = w;
      a[2] = y;
      a[3] = z;
      (*roles)[q1] = CellRole::kTransition;
      dead[q2] = 1;
      busy[q1] = busy[q2] = 1;
      ++found;
    }
    if (found == 0) break;
    removed += found;
    Mesh next;
    next.cell_type = mesh->cell_type;
    std::vector<CellRole> next_roles;
    std::vector<Id> next_cell2input;
    for (Id c = 0; c < mesh->ncells(); ++c) {
      if (dead[c]) continue;
      next.cell2verts.insert(next.cell2verts.end(), mesh->cell(c), mesh->cell(c) + 4);
      next.cell_blocks.push_back(mesh->cell_blocks[c]);
      next_roles.push_back((*roles)[c]);
      next_cell2input.push_back(r->cell2input[c]);
    }
    // Drop the doublet nodes, keeping node order.
    std::vector<Id> old2new(mesh->nverts(), kNone);
    for (Id v : next.cell2verts) old2new[v] = 0;
    Id n = 0;
    std::vector<uint8_t> next_locked;
    std::vector<Id> next_vert2input;
    for (Id v = 0; v < mesh->nverts(); ++v) {
      if (old2new[v] == kNone) continue;
      old2new[v] = n++;
      next_locked.push_back(r->vert_locked[v]);
      next_vert2input.push_back(r->vert2input[v]);
      next.coords.insert(next.coords.end(), mesh->coords.begin() + 3 * static_cast<int64_t>(v),
                         mesh->coords.begin() + 3 * static_cast<int64_t>(v) + 3);
    }
    for (Id& v : next.cell2verts) v = old2new[v];
    *mesh = std::move(next);
    *roles = std::move(next_roles);
    r->cell2input = std::move(next_cell2input);
    r->vert_locked = std::move(next_locked);
    r->vert2input = std::move(next_vert2input);
    for (Id& v : r->input2output) {
      if (v != kNone) v = old2new[v];
    }
  }
  return removed;
}

void Pass::InitEdit() {
  dead_.assign(mesh_.ncells(), 0);
  uf_ = std::make_unique<UndoableUnionFind>(mesh_.nverts());
  std::vector<std::pair<int32_t, int32_t>> block_index;  // (block id, index), sorted
  for (Id c = 0; c < mesh_.ncells(); ++c) block_index.push_back({mesh_.cell_blocks[c], 0});
  std::sort(block_index.begin(), block_index.end());
  block_index.erase(std::unique(block_index.begin(), block_index.end()), block_index.end());
  block_cells_.assign(block_index.size(), 0);
  cell_block_index_.resize(mesh_.ncells());
  for (Id c = 0; c < mesh_.ncells(); ++c) {
    cell_block_index_[c] = static_cast<int32_t>(
        std::lower_bound(block_index.begin(), block_index.end(), std::make_pair(mesh_.cell_blocks[c], 0)) -
        block_index.begin());
    ++block_cells_[cell_block_index_[c]];
  }
}

// The mesh as it is, without a pillow, for chords that need none.
bool Pass::SetupPlain() {
  mesh_ = in_;
  pillow2facet_.clear();
  roles_ = in_roles_;
  locked_ = in_locked_;
  is_pillow_.assign(mesh_.ncells(), 0);
  npillow_ = 0;
  absl::StatusOr<std::vector<Id>> adj = BuildFacetAdjacency(mesh_);
  if (!adj.ok()) return false;
  facet2opp_ = *std::move(adj);
  vert2cells_ = BuildVertexToCells(mesh_);
  std::vector<uint8_t> movable(mesh_.ncells(), 0);
  for (Id c = 0; c < mesh_.ncells(); ++c) movable[c] = roles_[c] == CellRole::kRegion;
  info_ = ClassifyNodes(mesh_, facet2opp_, vert2cells_, movable, boundary_);
  return true;
}

// Chords that run inside the region from the mesh boundary to the mesh boundary can be extracted on their
// own, with no pillow: every other one of a parallel family gives 2:1 across it and costs no transition.
// Chosen greedily in a deterministic order, each blocking its side neighbours (so chosen chords are never
// adjacent) and every chord crossing it.
void Pass::FindBoundaryChords() {
  alone_.clear();
  alone_gain_ = 0;
  std::vector<int32_t> stamp(mesh_.ncells(), -1);
  std::vector<uint8_t> blocked(mesh_.ncells(), 0);
  int32_t walk_id = 0;
  for (Id c = 0; c < mesh_.ncells(); ++c) {
    if (roles_[c] != CellRole::kRegion) continue;
    for (int e = 0; e < 4; ++e) {
      if (facet2opp_[4 * static_cast<int64_t>(c) + e] != kNone) continue;
      ++walk_id;
      std::vector<ChordStep> steps = {{c, static_cast<int8_t>(e)}};
      stamp[c] = walk_id;
      Id cur = c;
      int exit = e ^ 2;
      bool ok = true;
      while (true) {
        const Id g = facet2opp_[4 * static_cast<int64_t>(cur) + exit];
        if (g == kNone) break;
        const Id next = g / 4;
        if (roles_[next] != CellRole::kRegion || stamp[next] == walk_id) {
          ok = false;
          break;
        }
        stamp[next] = walk_id;
        steps.push_back({next, static_cast<int8_t>(g % 4)});
        cur = next;
        exit = (g % 4) ^ 2;
      }
      if (!ok) continue;
      // Found from both ends: keep the walk that starts at the smaller end.
      if (4 * static_cast<int64_t>(cur) + exit < 4 * static_cast<int64_t>(c) + e) continue;
      ++diag_->chords_considered;
      bool free = true;
      for (const ChordStep& st : steps) free &= !blocked[st.cell];
      if (!free) {
        Reject("adjacent to or crossing a chosen boundary-to-boundary chord");
        continue;
      }
      if (!ChordSidesDisjoint(mesh_, steps)) {
        Reject("self-touching");
        continue;
      }
      if (!RungsCompatible(steps)) {
        Reject("runs along the boundary, a corner or a block interface");
        continue;
      }
      for (const ChordStep& st : steps) {
        blocked[st.cell] = 1;
        for (int side : {1, 3}) {
          const Id g = facet2opp_[4 * static_cast<int64_t>(st.cell) + (st.entry + side) % 4];
          if (g != kNone) blocked[g / 4] = 1;
        }
      }
      alone_gain_ += static_cast<int64_t>(steps.size());
      alone_.push_back(std::move(steps));
    }
  }
}

bool Pass::ExtractAlone(int index) {
  const size_t uf_mark = uf_->Mark();
  std::vector<Id> killed, touched;
  for (const ChordStep& st : alone_[index]) {
    const Id* c = mesh_.cell(st.cell);
    const int e = st.entry;
    for (int r : {e, e ^ 2}) {
      touched.push_back(c[r]);
      touched.push_back(c[(r + 1) % 4]);
      uf_->Union(c[r], c[(r + 1) % 4]);
    }
    dead_[st.cell] = 1;
    killed.push_back(st.cell);
  }
  return Commit(true, "", uf_mark, killed, touched, PairKey{-1, index});
}

// Planning, chains: one per piece, the longest (2-crossing chords) or, on open pieces, the longer of that and
// the boundary-ended chords in order; chords sharing a quad with an earlier one dropped. Fills owner_.
std::vector<Pass::ChainPlan> Pass::PlanChains() {
  std::vector<ChainPlan> plans;
  for (int p = 0; p < static_cast<int>(pieces_.size()); ++p) {
    std::vector<int> two, one;
    for (int i = 0; i < static_cast<int>(cands_.size()); ++i) {
      if (cands_[i].piece != p) continue;
      (cands_[i].boundary_end ? one : two).push_back(i);
    }
    auto [cut, chain] = LongestChain(two, p);
    if (!pieces_[p].closed && !one.empty()) {
      // Boundary-ended chords in pillow order; a run ends where a chord crosses one of the run (it belongs to
      // another family). Take the longest run.
      std::sort(one.begin(), one.end(), [&](int x, int y) { return cands_[x].s < cands_[y].s; });
      std::vector<int> run, best_run;
      int32_t run_id = 0;
      for (int i : one) {
        bool clash = false;
        for (const ChordStep& st : cands_[i].inside) clash |= run_stamp_[st.cell] == run_id;
        if (clash) {
          if (run.size() > best_run.size()) best_run = run;
          run.clear();
          ++run_id;
        }
        for (const ChordStep& st : cands_[i].inside) run_stamp_[st.cell] = run_id;
        run.push_back(i);
      }
      if (run.size() > best_run.size()) best_run = run;
      if (best_run.size() > chain.size()) {
        chain = std::move(best_run);
        cut = 0;
      }
      std::fill(run_stamp_.begin(), run_stamp_.end(), -1);
    }
    diag_->chords_rejected["not in the chosen family"] +=
        static_cast<int64_t>(two.size() + one.size() - chain.size());
    // Drop chords that share a quad with an earlier one (possible on unstructured meshes).
    std::vector<int> clean;
    for (int i : chain) {
      bool clash = false;
      for (const ChordStep& st : cands_[i].inside) clash |= owner_[st.cell] >= 0;
      if (clash) {
        Reject("crosses a chord of the chosen family");
        continue;
      }
      for (const ChordStep& st : cands_[i].inside) owner_[st.cell] = i;
      clean.push_back(i);
    }
    plans.push_back({p, cut, std::move(clean)});
  }
  return plans;
}

// Planning, pairs: (k, k+2) with one spacer between pairs, per chain; the phase with the largest estimated
// gain (cells a pair removes: both chords' region quads, the bridges and its collapsed crossings). Appends
// the pairs not banned to *pairs; returns the estimated gain.
int64_t Pass::PlanPairs(const std::vector<ChainPlan>& plans, std::vector<PairPlan>* pairs) const {
  int64_t est_gain = 0;
  for (const ChainPlan& plan : plans) {
    const int m = static_cast<int>(plan.chain.size());
    const Piece& piece = pieces_[plan.piece];
    const int32_t len = static_cast<int32_t>(piece.cells.size());
    auto lohi = [&](const Candidate& c) {
      if (c.boundary_end) return std::pair<int32_t, int32_t>(c.s, -1);
      int32_t x = (c.s - plan.cut + len) % len, y = (c.t - plan.cut + len) % len;
      if (x > y) std::swap(x, y);
      return std::pair<int32_t, int32_t>((x + plan.cut) % len, (y + plan.cut) % len);
    };
    auto inner = [&](int32_t p) { return piece.closed || (p > 0 && p < len - 1); };
    int best_phase = -1;
    int64_t best = 0;
    for (int phase = 0; phase < 4; ++phase) {
      int64_t gain = 0;
      for (int k = phase; k + 2 < m; k += 4) {
        const Candidate& a = cands_[plan.chain[k]];
        const Candidate& b = cands_[plan.chain[k + 2]];
        const auto [na, fa] = lohi(a);
        const auto [nb, fb] = lohi(b);
        if (!inner(na) || !inner(nb) || (fa >= 0 && (!inner(fa) || !inner(fb)))) continue;
        gain += static_cast<int64_t>(a.inside.size() + b.inside.size()) + (a.boundary_end ? 3 : 6);
      }
      if (gain > best) {
        best = gain;
        best_phase = phase;
      }
    }
    if (best_phase < 0) continue;
    est_gain += best;
    for (int k = best_phase; k + 2 < m; k += 4) {
      const Candidate& a = cands_[plan.chain[k]];
      const Candidate& b = cands_[plan.chain[k + 2]];
      const auto [na, fa] = lohi(a);
      const auto [nb, fb] = lohi(b);
      if (!inner(na) || !inner(nb) || (fa >= 0 && (!inner(fa) || !inner(fb)))) continue;
      const PairKey key = {plan.piece, na};
      if (banned_.count(key)) {
        ++diag_->backed_out["left inverted cells after smoothing"];
        continue;
      }
      pairs->push_back({plan.chain[k], plan.chain[k + 2], plan.piece, na, nb, fa, fb, key});
    }
  }
  return est_gain;
}

// Pillow-free extraction of the chords from boundary to boundary (FindBoundaryChords), on the plain mesh.
PassResult Pass::RunAlone(PassResult none) {
  SetupPlain();
  FindBoundaryChords();
  InitEdit();
  int accepted = 0;
  for (int i = 0; i < static_cast<int>(alone_.size()); ++i) {
    if (banned_.count(PairKey{-1, i})) {
      ++diag_->backed_out["left inverted cells after smoothing"];
      continue;
    }
    accepted += ExtractAlone(i);
  }
  diag_->chords_paired += accepted;
  if (accepted == 0) {
    none.notes.push_back("every boundary-to-boundary chord was backed out");
    return none;
  }
  return Finish(accepted);
}

PassResult Pass::Run() {
  PassResult none = UnchangedPass(in_, in_roles_, in_locked_);
  if (!SetupPlain()) {
    none.notes.push_back("the mesh is not conforming");
    return none;
  }
  FindBoundaryChords();
  const int64_t alone_gain = alone_gain_;

  std::vector<PairPlan> pairs;
  int64_t est_gain = 0;
  const bool pillowed = Pillow();
  if (pillowed) {
    absl::StatusOr<std::vector<Id>> adj = BuildFacetAdjacency(mesh_);
    if (!adj.ok()) {
      none.notes.push_back(absl::StrCat("the region cannot be pillowed: ", adj.status().message()));
      return none;
    }
    facet2opp_ = *std::move(adj);
    vert2cells_ = BuildVertexToCells(mesh_);
    std::vector<uint8_t> movable(mesh_.ncells(), 0);
    for (Id c = 0; c < mesh_.ncells(); ++c) movable[c] = roles_[c] == CellRole::kRegion || is_pillow_[c];
    info_ = ClassifyNodes(mesh_, facet2opp_, vert2cells_, movable, boundary_);
    TracePieces();
    FindCandidates();
    owner_.assign(mesh_.ncells(), -1);
    run_stamp_.assign(mesh_.ncells(), -1);
    const std::vector<ChainPlan> plans = PlanChains();
    InitEdit();
    est_gain = PlanPairs(plans, &pairs);
  }
  // Pillow-free extraction wins when it removes at least what the pairs would net after their pillow.
  if (alone_gain > 0 && (pairs.empty() || alone_gain >= est_gain - npillow_)) {
    return RunAlone(std::move(none));
  }
  if (!pillowed) {
    none.notes.push_back("the region has no interior boundary to pillow and no chord across it");
    return none;
  }
  if (pairs.empty()) {
    none.notes.push_back(cands_.empty() ? "no chord crosses the region cleanly"
                                        : "too few parallel chords in the region to form a pair");
    return none;
  }
  if (est_gain <= npillow_) {
    none.notes.push_back(
        absl::StrCat("pass skipped: it would remove about ", est_gain, " cells but its pillow adds ", npillow_));
    ++diag_->passes_skipped;
    return none;
  }
  int accepted = 0;
  for (const PairPlan& p : pairs) {
    if (ApplyPair(p)) {
      ++accepted;
      diag_->chords_paired += 2;
    }
  }
  if (accepted == 0) {
    none.notes.push_back("every pair was backed out");
    return none;
  }
  return Finish(accepted);
}

PassResult Pass::Finish(int accepted) {
  PassResult out = Compact();
  diag_->doublets_removed += RemoveDoublets(&out);
  out.changed = true;
  out.pairs = accepted;
  return out;
}

}  // namespace

PassResult RunQuadPass(const Mesh& mesh, const std::vector<CellRole>& cell_roles,
                       const std::vector<uint8_t>& vert_locked, const std::set<PairKey>& banned,
                       CoarsenDiagnostics* diag, const BoundaryModel* boundary) {
  Pass pass(mesh, cell_roles, vert_locked, banned, diag);
  pass.set_boundary(boundary);
  return pass.Run();
}

}  // namespace meshadapt::core
