// SPDX-License-Identifier: Apache-2.0
// One coarsening pass on a HEX8 mesh: pillow the region, pick a family of region sheets that each cross
// the pillow in one ring, order the rings along the pillow surface, pair them, collapse each pair's two
// rings toward each other (column collapses), and extract the closed sheet the pair became.
#include "core/hex_pass.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <deque>
#include <iterator>
#include <limits>
#include <numeric>
#include <string>

#include "absl/container/flat_hash_map.h"
#include "absl/strings/str_cat.h"
#include "core/adjacency.h"
#include "core/boundary_model.h"
#include "core/hex_doublet.h"
#include "core/hex_dual.h"
#include "core/pillow.h"
#include "core/reference_cell.h"
#include "core/undo_union_find.h"

namespace meshadapt::core {
namespace {

// Pillow hexes are (a', b', c', d', a, b, c, d): bottom face 0 inside, top face 1 outside, side faces 2..5.
constexpr std::array<int8_t, 4> kSideFaces = {2, 3, 4, 5};

// Node classes for merging: boundary nodes by the set of boundary planes they lie on (one plane: a face
// node; two: an edge node; more, or a curved surface: a corner that never merges), interface nodes by
// the blocks around them, and fixed nodes (used by cells that are neither region nor pillow).
struct HexNodeInfo {
  std::vector<int64_t> planes;  // 0 interior; >0 a key of the node's boundary plane set; -1 corner
  std::vector<int64_t> blocks;  // 0 one block; else a key of the block set
  std::vector<uint8_t> fixed;
};

struct Plane {
  double n[3];
  double d;
};

bool SamePlane(const Plane& a, const Plane& b, double scale) {
  const double dot = a.n[0] * b.n[0] + a.n[1] * b.n[1] + a.n[2] * b.n[2];
  return dot > 1 - 1e-12 && std::abs(a.d - b.d) <= 1e-9 * scale;
}

// With a boundary model the plane keys are the model's: a smooth part (1 + part), a feature curve
// (1 + nparts + curve), a corner (-1).
HexNodeInfo ClassifyHexNodes(const Mesh& mesh, const std::vector<Id>& facet2opp, const Csr& vert2cells,
                             const std::vector<uint8_t>& movable, const BoundaryModel* model) {
  const Id n = mesh.nverts();
  HexNodeInfo info;
  info.planes.assign(n, 0);
  info.blocks.assign(n, 0);
  info.fixed.assign(n, 0);
  double scale = 0;
  for (double x : mesh.coords) scale = std::max(scale, std::abs(x));
  scale = std::max(scale, 1.0);
  if (model) {
    const std::vector<BoundaryClass> cls = model->Classify(mesh, facet2opp);
    for (Id v = 0; v < n; ++v) {
      switch (cls[v].kind) {
        case BoundaryKind::kInterior: break;
        case BoundaryKind::kSmooth: info.planes[v] = 1 + static_cast<int64_t>(cls[v].id); break;
        case BoundaryKind::kFeature: info.planes[v] = 1 + static_cast<int64_t>(model->nparts()) + cls[v].id; break;
        case BoundaryKind::kCorner: info.planes[v] = -1; break;
      }
    }
  }
  // Distinct boundary planes get ids; a node's plane set is folded into a key.
  std::vector<Plane> planes;
  std::vector<std::vector<int>> node_planes(n);
  for (Id f = 0; f < static_cast<Id>(facet2opp.size()) && !model; ++f) {
    if (facet2opp[f] != kNone) continue;
    Id v[4];
    FacetVerts(mesh, f, v);
    Plane p{{0, 0, 0}, 0};
    auto at = [&mesh](Id x, int k) { return mesh.coords[3 * static_cast<int64_t>(x) + k]; };
    for (int j = 0; j < 4; ++j) {
      const Id a = v[j], b = v[(j + 1) % 4];
      p.n[0] += (at(a, 1) - at(b, 1)) * (at(a, 2) + at(b, 2));
      p.n[1] += (at(a, 2) - at(b, 2)) * (at(a, 0) + at(b, 0));
      p.n[2] += (at(a, 0) - at(b, 0)) * (at(a, 1) + at(b, 1));
    }
    const double len = std::sqrt(p.n[0] * p.n[0] + p.n[1] * p.n[1] + p.n[2] * p.n[2]);
    for (double& c : p.n) c /= len > 0 ? len : 1;
    p.d = p.n[0] * at(v[0], 0) + p.n[1] * at(v[0], 1) + p.n[2] * at(v[0], 2);
    bool planar = true;
    for (int j = 1; j < 4; ++j) {
      const double dj = p.n[0] * at(v[j], 0) + p.n[1] * at(v[j], 1) + p.n[2] * at(v[j], 2);
      planar &= std::abs(dj - p.d) <= 1e-9 * scale;
    }
    int id = -1;
    if (planar) {
      for (int i = 0; i < static_cast<int>(planes.size()); ++i) {
        if (SamePlane(planes[i], p, scale)) id = i;
      }
      if (id < 0) {
        id = static_cast<int>(planes.size());
        planes.push_back(p);
      }
    }
    for (Id x : v) node_planes[x].push_back(id);
  }
  for (Id v = 0; v < n && !model; ++v) {
    std::vector<int>& s = node_planes[v];
    if (s.empty()) continue;
    std::sort(s.begin(), s.end());
    s.erase(std::unique(s.begin(), s.end()), s.end());
    if (s[0] < 0 || s.size() > 2) {
      info.planes[v] = -1;
    } else {
      info.planes[v] = 1 + s[0] + (s.size() == 2 ? (static_cast<int64_t>(s[1]) + 1) << 24 : 0);
    }
  }
  for (Id v = 0; v < n; ++v) {
    int32_t seen[3];
    int count = 0;
    for (Id c : vert2cells.row(v)) {
      const int32_t b = mesh.cell_blocks[c];
      if (std::find(seen, seen + count, b) == seen + count && count < 3) seen[count++] = b;
      if (!movable[c]) info.fixed[v] = 1;
    }
    if (count == 2) {
      info.blocks[v] = (static_cast<int64_t>(static_cast<uint32_t>(std::min(seen[0], seen[1]))) << 32) |
                       static_cast<uint32_t>(std::max(seen[0], seen[1]));
      info.blocks[v] |= 1;
    } else if (count > 2) {
      info.blocks[v] = -1 - static_cast<int64_t>(v);  // a block corner: merges with nothing
    }
  }
  return info;
}

struct Candidate {
  std::vector<Id> ring;            // pillow hexes, in column order
  std::vector<int8_t> ring_entry;  // the face each ring hex is entered through
  std::vector<SheetCell> inside;   // region hexes of the sheet
  std::vector<Id> dual_edges;      // of the inside part
};

class HexPass {
 public:
  HexPass(const Mesh& mesh, const std::vector<CellRole>& roles, const std::vector<uint8_t>& locked,
          const std::set<PairKey>& banned, CoarsenDiagnostics* diag, int family_rank, bool report_steps)
      : in_(mesh),
        in_roles_(roles),
        in_locked_(locked),
        banned_(banned),
        diag_(diag),
        family_rank_(family_rank),
        report_steps_(report_steps) {}
  PassResult Run();
  void set_boundary(const BoundaryModel* boundary) { boundary_ = boundary; }

 private:
  void Reject(const std::string& why) { ++diag_->chords_rejected[why]; }
  bool CompatibleMerge(Id a, Id b) const {
    return info_.planes[a] == info_.planes[b] && info_.planes[a] >= 0 && info_.blocks[a] == info_.blocks[b] &&
           info_.blocks[a] >= 0;
  }
  bool TraceCandidate(Id ring_cell, int8_t face, std::vector<uint8_t>* ring_seen, Candidate* out, std::string* why);
  bool ApplyPair(int a, int b, const std::vector<Id>& band, PairKey key);
  bool Commit(bool ok, std::string why, size_t mark, const std::vector<Id>& killed, const std::vector<Id>& touched,
              PairKey key);
  PassResult Compact();
  struct FamilyPlan {
    std::vector<int> family;                 // candidate indices
    std::vector<int32_t> comp;               // pillow hex -> component of the pillow less the rings
    std::vector<int> ring_index;             // candidate -> ring number in the family, or -1
    std::vector<int> path, slots;            // graph nodes along the longest path; slots: its caps and rings
    std::vector<int64_t> node_size;          // pillow hexes per graph node
    std::vector<std::pair<int, int>> pairs;  // slot pairs to collapse and extract
    int64_t gain = 0;                        // cells the pairs remove
    int64_t off_path = 0;                    // family rings not on the path
    // Components off the path (between two rings the path links directly or through another component:
    // the step pieces of a staircase pillow), by the path positions of the rings around them.
    struct Side {
      int lo, hi, node;
    };
    std::vector<Side> side;  // sorted by lo
  };
  // Graph nodes a pair over slots k < k2 collapses: the path between its two slots and a cap at either end.
  std::vector<int> BandNodes(const FamilyPlan& plan, int k, int k2) const;
  FamilyPlan PlanFamily(const std::vector<int>& family, const std::vector<int32_t>& owner) const;
  PassResult RunPillowFree(PassResult none);
  // The stages of Run, in order (defined beside it).
  void FindCandidates();
  std::vector<FamilyPlan> PlanFamilies(std::vector<int32_t>* owner) const;
  std::vector<Id> StepCells(const FamilyPlan& plan, const std::vector<int32_t>& owner) const;
  int ApplyPlan(const FamilyPlan& plan, const std::vector<int32_t>& owner);
  // The gate's name for the pair over slots k < k2: its kind and its first ring's first pillow hex.
  PairKey KeyOf(const FamilyPlan& plan, int k, int k2) const {
    const int m = static_cast<int>(plan.family.size());
    const int a = plan.path[plan.slots[k]], b = plan.path[plan.slots[k2]];
    const int kind = k2 == k + 1 ? 2 : (a >= m ? 1 : 0);
    return {kind, static_cast<int32_t>(cands_[plan.family[a < m ? a : b]].ring[0])};
  }

  const Mesh& in_;
  const std::vector<CellRole>& in_roles_;
  const std::vector<uint8_t>& in_locked_;
  const std::set<PairKey>& banned_;
  CoarsenDiagnostics* diag_;
  const BoundaryModel* boundary_ = nullptr;
  int family_rank_;
  bool report_steps_;

  Mesh mesh_;
  std::vector<CellRole> roles_;
  std::vector<uint8_t> locked_, is_pillow_;
  std::vector<Id> pillow2facet_;
  Id npillow_ = 0;
  std::vector<Id> facet2opp_;
  Csr vert2cells_;
  EdgeTable edges_;
  Csr edge2ce_;
  HexNodeInfo info_;
  std::vector<Candidate> cands_;
  std::vector<int8_t> toward_;  // per pillow hex collapsed: its side face toward the partner
  std::vector<uint8_t> dead_;
  std::unique_ptr<UndoableUnionFind> uf_;
  absl::flat_hash_map<int32_t, int64_t> block_cells_;  // live cells per block
  std::vector<std::pair<PairKey, std::vector<Id>>> pair_touched_;
};

// Choosing a phase with report_steps: each cell under a step in a band costs this many cells of gain
// (measured on spheres in grids: 1 and 2 give the same -61% in 40^3; 2 loses 18 points on an off-centre
// sphere, 1 about 5 points on a 32^3 sphere).
constexpr int64_t kStepWeight = 1;

int8_t FaceParityBit(int8_t f) { return f == 3 || f == 5 ? 1 : 2; }

// The ring through pillow hex `ring_cell` entering through side face `face`, and the region sheet it carries.
bool HexPass::TraceCandidate(Id ring_cell, int8_t face, std::vector<uint8_t>* ring_seen, Candidate* out,
                             std::string* why) {
  const Column col = TraceColumn(mesh_, facet2opp_, ring_cell, face);
  for (const ColumnStep& st : col.steps) (*ring_seen)[st.cell] |= FaceParityBit(st.entry);
  if (col.self_intersecting) {
    *why = "its ring crosses itself";
    return false;
  }
  for (const ColumnStep& st : col.steps) {
    if (!is_pillow_[st.cell] || st.entry < 2) {
      *why = "its ring leaves the pillow";
      return false;
    }
    out->ring.push_back(st.cell);
    out->ring_entry.push_back(st.entry);
  }
  if (!col.closed) {
    // An open ring must end on the mesh boundary at both ends (a region touching the boundary).
    const ColumnStep& f = col.steps.front();
    const ColumnStep& l = col.steps.back();
    if (facet2opp_[6 * static_cast<int64_t>(f.cell) + f.entry] != kNone ||
        facet2opp_[6 * static_cast<int64_t>(l.cell) + kHexOppositeFace[l.entry]] != kNone) {
      *why = "its ring ends inside the mesh";
      return false;
    }
  }
  // The sheet's dual edges in a ring hex are the non-rung edges of its entry face; its bottom one is shared
  // with the region hex below. Trace the sheet through region hexes only.
  const Id first = out->ring[0];
  const auto& ef = Hex8::kFacet2Verts[out->ring_entry[0]];
  const Id* fv = mesh_.cell(first);
  Id bottom_edge = kNone;
  for (int j = 0; j < 4; ++j) {
    const int8_t a = ef[j], b = ef[(j + 1) % 4];
    if (a < 4 && b < 4) {
      for (int le = 0; le < 12; ++le) {
        const auto& e = Hex8::kEdge2Verts[le];
        if ((e[0] == a && e[1] == b) || (e[0] == b && e[1] == a)) {
          bottom_edge = edges_.cell_edge2edge[12 * static_cast<int64_t>(first) + le];
        }
      }
    }
  }
  (void)fv;
  if (bottom_edge == kNone) {
    *why = "its ring has no bottom edge";
    return false;
  }
  absl::flat_hash_map<Id, int8_t> cell2class;
  std::vector<uint8_t> edge_seen;  // small: via a hash map instead
  absl::flat_hash_map<Id, uint8_t> seen_edges;
  std::deque<Id> queue = {bottom_edge};
  seen_edges[bottom_edge] = 1;
  std::vector<Id> contacts;
  while (!queue.empty()) {
    const Id e = queue.front();
    queue.pop_front();
    out->dual_edges.push_back(e);
    for (Id ce : edge2ce_.row(e)) {
      const Id c = ce / 12;
      if (is_pillow_[c]) {
        contacts.push_back(c);
        continue;
      }
      if (roles_[c] != CellRole::kRegion) {
        *why = "leaves the region";
        return false;
      }
      const int8_t k = kHexEdgeClass[ce % 12];
      auto [it, inserted] = cell2class.try_emplace(c, k);
      if (!inserted) {
        if (it->second != k) {
          *why = "self-intersecting";
          return false;
        }
        continue;
      }
      out->inside.push_back({c, k});
      for (int8_t le : kHexClassEdges[k]) {
        const Id e2 = edges_.cell_edge2edge[12 * static_cast<int64_t>(c) + le];
        if (seen_edges.try_emplace(e2, 1).second) queue.push_back(e2);
      }
    }
  }
  if (out->inside.empty()) {
    *why = "no region cells in it";
    return false;
  }
  std::sort(contacts.begin(), contacts.end());
  contacts.erase(std::unique(contacts.begin(), contacts.end()), contacts.end());
  std::vector<Id> ring_sorted = out->ring;
  std::sort(ring_sorted.begin(), ring_sorted.end());
  if (contacts != ring_sorted && !col.closed) {
    // A region through the mesh: the sheet may leave the pillow through a second open ring, a column
    // whose ends are on the mesh boundary too (the sheet crosses the region's side twice).
    std::vector<Id> rest;
    std::set_difference(contacts.begin(), contacts.end(), ring_sorted.begin(), ring_sorted.end(),
                        std::back_inserter(rest));
    if (rest.size() + ring_sorted.size() == contacts.size()) {
      for (int8_t face : {int8_t{2}, int8_t{3}}) {
        const Column other = TraceColumn(mesh_, facet2opp_, rest[0], face);
        if (other.closed || other.self_intersecting || other.steps.size() != rest.size()) continue;
        std::vector<Id> cells;
        bool clean = true;
        for (const ColumnStep& st : other.steps) {
          cells.push_back(st.cell);
          clean &= is_pillow_[st.cell] && st.entry >= 2;
        }
        std::sort(cells.begin(), cells.end());
        const ColumnStep& f = other.steps.front();
        const ColumnStep& l = other.steps.back();
        clean &= cells == rest && facet2opp_[6 * static_cast<int64_t>(f.cell) + f.entry] == kNone &&
                 facet2opp_[6 * static_cast<int64_t>(l.cell) + kHexOppositeFace[l.entry]] == kNone;
        if (!clean) continue;
        for (const ColumnStep& st : other.steps) {
          (*ring_seen)[st.cell] |= FaceParityBit(st.entry);
          out->ring.push_back(st.cell);
          out->ring_entry.push_back(st.entry);
        }
        ring_sorted = contacts;
        break;
      }
    }
  }
  if (contacts != ring_sorted) {
    *why = "crosses the pillow in more than one clean ring";
    return false;
  }
  for (Id e : out->dual_edges) {
    if (!CompatibleMerge(edges_.edge2verts[2 * e], edges_.edge2verts[2 * e + 1])) {
      *why = "runs along the boundary, a feature or a block interface";
      return false;
    }
  }
  return true;
}

// Checks a pair's merges and deletions: class rules, then every face around a merged node.
bool HexPass::Commit(bool ok, std::string why, size_t mark, const std::vector<Id>& killed,
                     const std::vector<Id>& touched, PairKey key) {
  std::vector<Id> roots;
  if (ok) {
    for (Id v : touched) roots.push_back(uf_->Find(v));
    std::sort(roots.begin(), roots.end());
    roots.erase(std::unique(roots.begin(), roots.end()), roots.end());
    for (Id r : roots) {
      const std::vector<Id>& m = uf_->Members(r);
      int fixed = 0;
      for (Id v : m) {
        fixed += info_.fixed[v];
        if (!CompatibleMerge(v, m[0])) {
          ok = false;
          why = "would merge nodes of different boundary faces, features or blocks";
        }
      }
      if (fixed > 1) {
        ok = false;
        why = "would merge two fixed nodes";
      }
      if (!ok) break;
    }
  }
  bool counted = false;
  if (ok) {
    // Blocks must keep a cell.
    counted = true;
    for (Id c : killed) --block_cells_[mesh_.cell_blocks[c]];
    for (Id c : killed) {
      if (block_cells_[mesh_.cell_blocks[c]] <= 0) {
        ok = false;
        why = "a block would lose all its cells";
      }
    }
  }
  if (ok) {
    std::vector<Id> around;
    for (Id r : roots) {
      for (Id v : uf_->Members(r)) {
        for (Id c : vert2cells_.row(v)) around.push_back(c);
      }
    }
    std::sort(around.begin(), around.end());
    around.erase(std::unique(around.begin(), around.end()), around.end());
    struct FaceUse {
      std::array<Id, 4> key;
      int8_t flip;
      bool operator<(const FaceUse& o) const { return key != o.key ? key < o.key : flip < o.flip; }
    };
    std::vector<FaceUse> uses;
    for (Id c : around) {
      if (dead_[c]) continue;
      Id r[8];
      for (int i = 0; i < 8; ++i) r[i] = uf_->Find(mesh_.cell(c)[i]);
      for (int i = 0; i < 8 && ok; ++i) {
        for (int j = i + 1; j < 8; ++j) {
          if (r[i] == r[j]) {
            ok = false;
            why = "a hex would lose a node";
          }
        }
      }
      for (const auto& f : Hex8::kFacet2Verts) {
        Id v[4] = {r[f[0]], r[f[1]], r[f[2]], r[f[3]]};
        bool near = false;
        for (Id x : v) near |= std::binary_search(roots.begin(), roots.end(), x);
        if (!near) continue;
        // Canonical: rotate the smallest first; flip = whether the rest runs in decreasing order.
        int at = 0;
        for (int j = 1; j < 4; ++j) {
          if (v[j] < v[at]) at = j;
        }
        const Id a = v[(at + 1) % 4], b = v[(at + 2) % 4], d = v[(at + 3) % 4];
        uses.push_back({{v[at], b, std::min(a, d), std::max(a, d)}, static_cast<int8_t>(a > d)});
      }
    }
    std::sort(uses.begin(), uses.end());
    for (size_t i = 0; i < uses.size() && ok;) {
      size_t j = i;
      while (j < uses.size() && uses[j].key == uses[i].key) ++j;
      if (j - i > 2) {
        ok = false;
        why = "a face would be shared by three hexes";
      } else if (j - i == 2 && uses[i].flip == uses[i + 1].flip) {
        ok = false;
        why = "orientation would flip";
      } else if (j - i == 1) {
        for (Id x : uses[i].key) {
          bool boundary = false;
          for (Id v : uf_->Members(uf_->Find(x))) boundary |= info_.planes[v] != 0;
          if (!boundary) {
            ok = false;
            why = "would open a hole";
          }
        }
      }
      i = j;
    }
  }
  if (!ok) {
    uf_->Undo(mark);
    for (Id c : killed) dead_[c] = 0;
    if (counted) {
      for (Id c : killed) ++block_cells_[mesh_.cell_blocks[c]];
    }
    ++diag_->operations_backed_out;
    ++diag_->backed_out[why];
    return false;
  }
  ++diag_->chords_extracted;
  pair_touched_.push_back({key, touched});
  return true;
}

bool HexPass::ApplyPair(int ai, int bi, const std::vector<Id>& band, PairKey key) {
  const size_t mark = uf_->Mark();
  std::vector<Id> killed, touched;
  auto merge = [&](Id x, Id y) {
    touched.push_back(x);
    touched.push_back(y);
    uf_->Union(x, y);
  };
  bool ok = true;
  std::string why;
  // Column collapse of both rings toward the band: for each top edge from the far side face to the near
  // one, its near top node swallows the copy of its far top node (the 2D diagonal rule, face by face).
  for (int which : {ai, bi}) {
    if (which < 0) continue;  // a pillow cap: it goes with the band
    for (Id h : cands_[which].ring) {
      if (dead_[h] || toward_[h] < 0) {
        ok = false;
        why = "ring already used or not facing its partner";
        break;
      }
      const auto& near = Hex8::kFacet2Verts[toward_[h]];
      const auto& far = Hex8::kFacet2Verts[kHexOppositeFace[toward_[h]]];
      const Id* v = mesh_.cell(h);
      for (int8_t t : far) {
        if (t < 4) continue;
        const int8_t n1 = static_cast<int8_t>(4 + (t - 4 + 1) % 4), n2 = static_cast<int8_t>(4 + (t - 4 + 3) % 4);
        const int8_t across = std::find(near.begin(), near.end(), n1) != near.end() ? n1 : n2;
        merge(v[across], v[t - 4]);
      }
      dead_[h] = 1;
      killed.push_back(h);
    }
    if (!ok) break;
  }
  // The band (the bridge ring and the pillow between the rings) collapses onto its outside faces, and both
  // sheets' region hexes collapse across their dual edges.
  for (Id h : band) {
    if (!ok) break;
    if (dead_[h]) {
      ok = false;
      why = "band already used";
      break;
    }
    const Id* v = mesh_.cell(h);
    for (int i = 0; i < 4; ++i) merge(v[i], v[i + 4]);
    dead_[h] = 1;
    killed.push_back(h);
  }
  for (int which : {ai, bi}) {
    if (!ok) break;
    if (which < 0) continue;
    for (Id e : cands_[which].dual_edges) merge(edges_.edge2verts[2 * e], edges_.edge2verts[2 * e + 1]);
    for (const SheetCell& sc : cands_[which].inside) {
      if (dead_[sc.cell]) {
        ok = false;
        why = "sheets overlap";
        break;
      }
      dead_[sc.cell] = 1;
      killed.push_back(sc.cell);
    }
  }
  return Commit(ok, why, mark, killed, touched, key);
}

PassResult HexPass::Compact() {
  // A class takes a fixed node's position, else the mean (boundary classes lie in one plane or line).
  return CompactMerged({&mesh_, uf_.get(), &dead_, &roles_, &locked_, in_.nverts(), mesh_.ncells() - npillow_,
                        &pillow2facet_, &pair_touched_},
                       [this](const std::vector<Id>& m) {
                         for (Id w : m) {
                           if (info_.fixed[w]) return w;
                         }
                         return kNone;
                       });
}

PassResult HexPass::Run() {
  PassResult none = UnchangedPass(in_, in_roles_, in_locked_);

  std::vector<uint8_t> in_region(in_.ncells(), 0);
  for (Id c = 0; c < in_.ncells(); ++c) in_region[c] = in_roles_[c] == CellRole::kRegion;
  const std::vector<Id> in_facet2opp = BuildFacetAdjacency(in_).value();
  Pillowed p = PillowCells(in_, in_facet2opp, in_region, boundary_);
  npillow_ = static_cast<Id>(p.pillow2facet.size());
  if (npillow_ == 0 && std::find(in_region.begin(), in_region.end(), 1) == in_region.end()) {
    none.notes.push_back("the region has no cells");
    return none;
  }
  mesh_ = npillow_ == 0 ? in_ : std::move(p.mesh);
  pillow2facet_ = std::move(p.pillow2facet);
  roles_ = in_roles_;
  roles_.resize(mesh_.ncells(), CellRole::kTransition);
  locked_ = in_locked_;
  locked_.resize(mesh_.nverts(), 0);
  is_pillow_.assign(mesh_.ncells(), 0);
  std::fill(is_pillow_.end() - npillow_, is_pillow_.end(), 1);
  absl::StatusOr<std::vector<Id>> adj = BuildFacetAdjacency(mesh_);
  if (!adj.ok()) {
    none.notes.push_back(absl::StrCat("the region cannot be pillowed: ", adj.status().message()));
    return none;
  }
  facet2opp_ = *std::move(adj);
  vert2cells_ = BuildVertexToCells(mesh_);
  edges_ = BuildEdgeTable(mesh_);
  edge2ce_ = BuildEdgeToCellEdges(mesh_, edges_);
  std::vector<uint8_t> movable(mesh_.ncells(), 0);
  for (Id c = 0; c < mesh_.ncells(); ++c) movable[c] = roles_[c] == CellRole::kRegion || is_pillow_[c];
  info_ = ClassifyHexNodes(mesh_, facet2opp_, vert2cells_, movable, boundary_);
  for (int32_t b : mesh_.cell_blocks) ++block_cells_[b];
  if (npillow_ == 0) return RunPillowFree(std::move(none));

  FindCandidates();
  std::vector<int32_t> owner(mesh_.ncells(), -1);
  std::vector<FamilyPlan> plans = PlanFamilies(&owner);
  if (family_rank_ >= static_cast<int>(plans.size())) {
    none.notes.push_back(plans.empty() ? "too few parallel sheets in the region to form a pair"
                                       : "no other sheet family to try");
    return none;
  }
  FamilyPlan best = std::move(plans[family_rank_]);
  const bool best_pays = best.gain > npillow_;
  diag_->chords_rejected["not in the chosen family"] +=
      static_cast<int64_t>(cands_.size()) - static_cast<int64_t>(best.family.size());
  const bool more_families = family_rank_ + 1 < static_cast<int>(plans.size());
  if (best.pairs.empty()) {
    none.notes.push_back("too few parallel sheets in the region to form a pair");
    none.try_next_family = more_families;
    return none;
  }
  diag_->chords_rejected["not on the longest chain of the family"] += best.off_path;
  if (!best_pays) {
    none.notes.push_back(
        absl::StrCat("pass skipped: it would remove about ", best.gain, " cells but its pillow adds ", npillow_));
    ++diag_->passes_skipped;
    none.skipped_gain = best.gain;
    none.skipped_pillow = npillow_;
    return none;
  }
  const FamilyPlan& plan = best;
  for (int i : plan.family) {
    for (const SheetCell& sc : cands_[i].inside) owner[sc.cell] = i;
    for (Id h : cands_[i].ring) owner[h] = i;
  }
  if (report_steps_) {
    // A band holding pillow pieces other than its rings and caps (a staircase region's steps) leaves
    // U-turns that smoothing often cannot make valid: report the region cells under them instead.
    none.step_cells = StepCells(plan, owner);
    if (!none.step_cells.empty()) {
      none.notes.push_back("the region is a staircase across the family's bands");
      return none;
    }
  }
  const int accepted = ApplyPlan(plan, owner);
  if (accepted == 0) {
    none.notes.push_back("every pair was backed out");
    none.try_next_family = more_families;
    return none;
  }
  PassResult out = Compact();
  out.doublets_removed = PillowHexDoublets(&out, boundary_);
  out.changed = true;
  out.pairs = accepted;
  out.planned_net = plan.gain - npillow_;
  out.other_families = more_families;
  return out;
}

// Stage 1, candidates: every ring of the pillow, once.
void HexPass::FindCandidates() {
  std::vector<uint8_t> ring_seen(mesh_.ncells(), 0);
  const Id first_pillow = mesh_.ncells() - npillow_;
  for (Id h = first_pillow; h < mesh_.ncells(); ++h) {
    for (int8_t face : {int8_t{3}, int8_t{2}}) {
      if (ring_seen[h] & FaceParityBit(face)) continue;
      Candidate cand;
      std::string why;
      ++diag_->chords_considered;
      if (TraceCandidate(h, face, &ring_seen, &cand, &why)) {
        cands_.push_back(std::move(cand));
      } else {
        Reject(why);
      }
    }
  }
}

// Stage 2, planning: up to three families, each planned (PlanFamily) and ranked. `owner` (all -1 on entry
// and on return) is scratch: the candidate owning each hex.
std::vector<HexPass::FamilyPlan> HexPass::PlanFamilies(std::vector<int32_t>* owner) const {
  // Families: up to three, each a maximal set of mutually disjoint candidates (largest first) among those
  // no earlier family took; on a grid they are the three sheet directions. The pass runs, among the
  // families that pay for the pillow, the one with the most sheets: the finest direction, so a level
  // coarsens each direction once instead of the same one three times.
  std::vector<int> order(cands_.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](int a, int b) { return cands_[a].inside.size() > cands_[b].inside.size(); });
  std::vector<uint8_t> taken(cands_.size(), 0);
  std::vector<FamilyPlan> plans;
  for (int f = 0; f < 3; ++f) {
    std::vector<int> family;
    for (int i : order) {
      if (taken[i]) continue;
      bool clash = false;
      for (const SheetCell& sc : cands_[i].inside) clash |= (*owner)[sc.cell] >= 0;
      for (Id h : cands_[i].ring) clash |= (*owner)[h] >= 0;
      if (clash) continue;
      for (const SheetCell& sc : cands_[i].inside) (*owner)[sc.cell] = i;
      for (Id h : cands_[i].ring) (*owner)[h] = i;
      family.push_back(i);
    }
    if (family.empty()) break;
    for (int i : family) taken[i] = 1;
    if (family.size() >= 3) plans.push_back(PlanFamily(family, *owner));
    for (int i : family) {
      for (const SheetCell& sc : cands_[i].inside) (*owner)[sc.cell] = -1;
      for (Id h : cands_[i].ring) (*owner)[h] = -1;
    }
  }
  std::stable_sort(plans.begin(), plans.end(), [&](const FamilyPlan& a, const FamilyPlan& b) {
    const bool pa = a.gain > npillow_, pb = b.gain > npillow_;
    if (pa != pb) return pa;
    if (pa && a.family.size() != b.family.size()) return a.family.size() > b.family.size();
    return a.gain > b.gain;
  });
  return plans;
}

// With report_steps: the region cells under pillow pieces inside the plan's bands other than its rings
// and caps (a staircase region's steps), sorted.
std::vector<Id> HexPass::StepCells(const FamilyPlan& plan, const std::vector<int32_t>& owner) const {
  const int m = static_cast<int>(plan.family.size());
  const Id first_pillow_cell = mesh_.ncells() - npillow_;
  std::vector<Id> cells;
  std::vector<uint8_t> step_node(plan.node_size.size(), 0);
  for (const auto& [k, k2] : plan.pairs) {
    const int cap_a = plan.path[plan.slots[k]], cap_b = plan.path[plan.slots[k2]];
    for (int x : BandNodes(plan, k, k2)) step_node[x] = x >= m && x != cap_a && x != cap_b;
  }
  for (Id h = first_pillow_cell; h < mesh_.ncells(); ++h) {
    if (owner[h] < 0 && step_node[m + plan.comp[h]]) cells.push_back(pillow2facet_[h - first_pillow_cell] / 6);
  }
  std::sort(cells.begin(), cells.end());
  cells.erase(std::unique(cells.begin(), cells.end()), cells.end());
  return cells;
}

// Stage 3, collapse and extraction: each pair of the plan in turn, one transaction each (ApplyPair).
// `owner`: the candidate owning each hex of the plan's family. Returns the pairs accepted.
int HexPass::ApplyPlan(const FamilyPlan& plan, const std::vector<int32_t>& owner) {
  const int m = static_cast<int>(plan.family.size());
  const Id first_pillow_cell = mesh_.ncells() - npillow_;
  dead_.assign(mesh_.ncells(), 0);
  uf_ = std::make_unique<UndoableUnionFind>(mesh_.nverts());
  toward_.assign(mesh_.ncells(), -1);
  auto is_cap = [&](int k) { return plan.path[plan.slots[k]] >= m; };
  auto cand_of = [&](int k) { return is_cap(k) ? -1 : plan.family[plan.path[plan.slots[k]]]; };
  int accepted = 0;
  for (const auto& [k, k2] : plan.pairs) {
    const int ca = cand_of(k), cb = cand_of(k2);
    const PairKey key = KeyOf(plan, k, k2);  // banned pairs were left out by PlanFamily
    std::vector<uint8_t> in_band_node(plan.node_size.size(), 0);
    for (int x : BandNodes(plan, k, k2)) in_band_node[x] = 1;
    std::vector<Id> band;
    for (Id h = first_pillow_cell; h < mesh_.ncells(); ++h) {
      const int node = owner[h] >= 0 ? plan.ring_index[owner[h]] : m + plan.comp[h];
      if (node >= 0 && in_band_node[node]) band.push_back(h);
    }
    std::vector<uint8_t> band_cell(mesh_.ncells(), 0);
    for (Id h : band) band_cell[h] = 1;
    // Each collapsed ring hex faces the band through exactly one side face.
    bool facing = true;
    for (int c_index : {ca, cb}) {
      if (c_index < 0) continue;
      const Candidate& c = cands_[c_index];
      for (size_t i = 0; i < c.ring.size(); ++i) {
        const int8_t e = c.ring_entry[i];
        int8_t hit = -1;
        for (int8_t f : kSideFaces) {
          if (f == e || f == kHexOppositeFace[e]) continue;
          const Id gg = facet2opp_[6 * static_cast<int64_t>(c.ring[i]) + f];
          if (gg != kNone && band_cell[gg / 6]) hit = hit < 0 ? f : -2;
        }
        toward_[c.ring[i]] = hit >= 0 ? hit : -1;
        facing &= hit >= 0;
      }
    }
    if (!facing) {
      ++diag_->operations_backed_out;
      ++diag_->backed_out["a ring does not face its partner"];
      continue;
    }
    if (ApplyPair(ca, cb, band, key)) {
      ++accepted;
      diag_->chords_paired += (ca >= 0) + (cb >= 0);
    }
  }
  return accepted;
}

std::vector<int> HexPass::BandNodes(const FamilyPlan& plan, int k, int k2) const {
  const int m = static_cast<int>(plan.family.size());
  std::vector<int> out;
  for (int i = plan.slots[k] + 1; i < plan.slots[k2]; ++i) out.push_back(plan.path[i]);
  for (int e : {k, k2}) {
    if (plan.path[plan.slots[e]] >= m) out.push_back(plan.path[plan.slots[e]]);
  }
  // Side components whose rings all lie between the pair's (not only against one of its two rings, whose
  // side would be unknown) go with the band.
  const int p0 = plan.slots[k], p1 = plan.slots[k2];
  const auto first = std::lower_bound(plan.side.begin(), plan.side.end(), p0,
                                      [](const FamilyPlan::Side& s, int p) { return s.lo < p; });
  for (auto it = first; it != plan.side.end() && it->lo <= p1; ++it) {
    if (it->hi <= p1 && !(it->lo == it->hi && (it->lo == p0 || it->lo == p1))) out.push_back(it->node);
  }
  return out;
}

// A region with nothing to pillow (it covers its part of the mesh): every sheet lies in the region and
// ends on the mesh boundary or closes, so every other sheet of a family is extracted directly. A family is
// a maximal set of disjoint sheets; the extracted ones share no node (picked greedily in breadth-first
// order over "shares a node", from an end of that graph), which is 2:1 across a family of parallel sheets.
PassResult HexPass::RunPillowFree(PassResult none) {
  std::vector<uint8_t> seen(3 * static_cast<size_t>(mesh_.ncells()), 0);
  std::vector<Sheet> sheets;
  for (Id c = 0; c < mesh_.ncells(); ++c) {
    if (roles_[c] != CellRole::kRegion) continue;
    for (int k = 0; k < 3; ++k) {
      if (seen[3 * static_cast<size_t>(c) + k]) continue;
      Sheet sheet = TraceSheet(mesh_, facet2opp_, edges_, edge2ce_, c, kHexClassEdges[k][0]);
      for (const SheetCell& sc : sheet.cells) seen[3 * static_cast<size_t>(sc.cell) + sc.edge_class] = 1;
      ++diag_->chords_considered;
      if (sheet.self_intersecting || sheet.self_touching) {
        Reject(sheet.self_intersecting ? "self-intersecting" : "self-touching");
        continue;
      }
      bool inside = true, compatible = true;
      for (const SheetCell& sc : sheet.cells) inside &= roles_[sc.cell] == CellRole::kRegion;
      for (Id e : sheet.dual_edges) compatible &= CompatibleMerge(edges_.edge2verts[2 * e], edges_.edge2verts[2 * e + 1]);
      if (!inside) {
        Reject("leaves the region");
      } else if (!compatible) {
        Reject("runs along the boundary, a feature or a block interface");
      } else {
        sheets.push_back(std::move(sheet));
      }
    }
  }
  std::vector<int> order(sheets.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](int a, int b) { return sheets[a].cells.size() > sheets[b].cells.size(); });
  struct FreePlan {
    std::vector<int> picked;
    int64_t gain = 0;
  };
  std::vector<FreePlan> plans;
  std::vector<uint8_t> taken(sheets.size(), 0);
  std::vector<int32_t> owner(mesh_.ncells(), -1);
  std::vector<std::vector<int>> node2sheets(mesh_.nverts());
  for (int f = 0; f < 3; ++f) {
    std::vector<int> family;
    for (int i : order) {
      if (taken[i]) continue;
      bool clash = false;
      for (const SheetCell& sc : sheets[i].cells) clash |= owner[sc.cell] >= 0;
      if (clash) continue;
      for (const SheetCell& sc : sheets[i].cells) owner[sc.cell] = i;
      family.push_back(i);
    }
    if (family.empty()) break;
    for (int i : family) taken[i] = 1;
    // Sheets sharing a node, as a graph over family positions.
    const int m = static_cast<int>(family.size());
    std::vector<std::vector<int>> graph(m);
    for (int r = 0; r < m; ++r) {
      for (const SheetCell& sc : sheets[family[r]].cells) {
        for (int i = 0; i < 8; ++i) {
          std::vector<int>& at = node2sheets[mesh_.cell(sc.cell)[i]];
          if (std::find(at.begin(), at.end(), r) == at.end()) at.push_back(r);
        }
      }
    }
    for (int r = 0; r < m; ++r) {
      for (const SheetCell& sc : sheets[family[r]].cells) {
        for (int i = 0; i < 8; ++i) {
          for (int q : node2sheets[mesh_.cell(sc.cell)[i]]) {
            if (q != r && std::find(graph[r].begin(), graph[r].end(), q) == graph[r].end()) graph[r].push_back(q);
          }
        }
      }
    }
    for (int r = 0; r < m; ++r) {
      for (const SheetCell& sc : sheets[family[r]].cells) {
        for (int i = 0; i < 8; ++i) node2sheets[mesh_.cell(sc.cell)[i]].clear();
      }
    }
    auto bfs = [&](int from) {
      std::vector<int> dist(m, -1), seq;
      std::deque<int> q = {from};
      dist[from] = 0;
      while (!q.empty()) {
        const int x = q.front();
        q.pop_front();
        seq.push_back(x);
        for (int y : graph[x]) {
          if (dist[y] < 0) {
            dist[y] = dist[x] + 1;
            q.push_back(y);
          }
        }
      }
      for (int r = 0; r < m; ++r) {
        if (dist[r] < 0) seq.push_back(r);  // other components, in family order
      }
      return seq;
    };
    const std::vector<int> seq = bfs(bfs(0).back());
    FreePlan plan;
    std::vector<uint8_t> blocked(m, 0);
    for (int r : seq) {
      if (blocked[r]) continue;
      plan.picked.push_back(family[r]);
      plan.gain += static_cast<int64_t>(sheets[family[r]].cells.size());
      for (int q : graph[r]) blocked[q] = 1;
    }
    if (plan.picked.size() >= 1 && m >= 2) plans.push_back(std::move(plan));
    for (int i : family) {
      for (const SheetCell& sc : sheets[i].cells) owner[sc.cell] = -1;
    }
  }
  std::stable_sort(plans.begin(), plans.end(), [](const FreePlan& a, const FreePlan& b) { return a.gain > b.gain; });
  if (family_rank_ >= static_cast<int>(plans.size())) {
    none.notes.push_back(plans.empty() ? "the region has no interior boundary to pillow and no sheet to extract"
                                       : "no other sheet family to try");
    return none;
  }
  const FreePlan& plan = plans[family_rank_];
  const bool more_families = family_rank_ + 1 < static_cast<int>(plans.size());
  dead_.assign(mesh_.ncells(), 0);
  uf_ = std::make_unique<UndoableUnionFind>(mesh_.nverts());
  int accepted = 0;
  for (int i : plan.picked) {
    const PairKey key = {3, static_cast<int32_t>(sheets[i].cells[0].cell)};
    if (banned_.count(key)) continue;
    const size_t mark = uf_->Mark();
    std::vector<Id> killed, touched;
    for (Id e : sheets[i].dual_edges) {
      const Id a = edges_.edge2verts[2 * e], b = edges_.edge2verts[2 * e + 1];
      touched.push_back(a);
      touched.push_back(b);
      uf_->Union(a, b);
    }
    bool ok = true;
    for (const SheetCell& sc : sheets[i].cells) {
      ok &= !dead_[sc.cell];
      dead_[sc.cell] = 1;
      killed.push_back(sc.cell);
    }
    if (Commit(ok, "sheets overlap", mark, killed, touched, key)) {
      ++accepted;
      ++diag_->chords_paired;
    }
  }
  if (accepted == 0) {
    none.notes.push_back("every sheet extraction was backed out");
    none.try_next_family = more_families;
    return none;
  }
  PassResult out = Compact();
  out.changed = true;
  out.pairs = accepted;
  out.planned_net = plan.gain;
  out.other_families = more_families;
  return out;
}

// The pillow surface without the family's rings falls into components; rings and components form a tree
// (a path for a nested family). Its longest path orders the rings: slots are the pillow cap at each end
// (the component there, when the path ends in one) and the rings between. Pairs are (k, k+2) over slots
// with a bridge ring between and a spacer after: a cap paired with the second ring is the "caps" layout
// (the cap's pillow is extracted with the pair, so no transition is left there), and a ring next to a cap
// with no room for a bridge pairs with the cap directly (g = 0). A path that ends in a ring ends on the
// mesh boundary (the region touches it): the sheet next to that boundary must be a spacer.
HexPass::FamilyPlan HexPass::PlanFamily(const std::vector<int>& family, const std::vector<int32_t>& owner) const {
  FamilyPlan plan;
  plan.family = family;
  const Id first_pillow = mesh_.ncells() - npillow_;
  plan.comp.assign(mesh_.ncells(), -1);
  int32_t ncomp = 0;
  for (Id h = first_pillow; h < mesh_.ncells(); ++h) {
    if (owner[h] >= 0 || plan.comp[h] >= 0) continue;
    std::deque<Id> q = {h};
    plan.comp[h] = ncomp;
    while (!q.empty()) {
      const Id x = q.front();
      q.pop_front();
      for (int8_t f : kSideFaces) {
        const Id g = facet2opp_[6 * static_cast<int64_t>(x) + f];
        if (g == kNone || !is_pillow_[g / 6] || owner[g / 6] >= 0 || plan.comp[g / 6] >= 0) continue;
        plan.comp[g / 6] = ncomp;
        q.push_back(g / 6);
      }
    }
    ++ncomp;
  }
  // Graph nodes: family rings 0..m-1, then components m..m+ncomp-1.
  const int m = static_cast<int>(family.size());
  plan.ring_index.assign(cands_.size(), -1);
  for (int r = 0; r < m; ++r) plan.ring_index[family[r]] = r;
  std::vector<std::vector<int>> graph(m + ncomp);
  auto link = [&](int a, int b) {
    if (a == b) return;
    if (std::find(graph[a].begin(), graph[a].end(), b) == graph[a].end()) {
      graph[a].push_back(b);
      graph[b].push_back(a);
    }
  };
  for (int r = 0; r < m; ++r) {
    for (Id h : cands_[family[r]].ring) {
      for (int8_t f : kSideFaces) {
        const Id g = facet2opp_[6 * static_cast<int64_t>(h) + f];
        if (g == kNone || !is_pillow_[g / 6]) continue;
        const Id x = g / 6;
        if (owner[x] >= 0) {
          if (plan.ring_index[owner[x]] >= 0) link(r, plan.ring_index[owner[x]]);
        } else {
          link(r, m + plan.comp[x]);
        }
      }
    }
  }
  auto farthest = [&](int from, std::vector<int>* parent) {
    std::vector<int> dist(graph.size(), -1);
    parent->assign(graph.size(), -1);
    std::deque<int> q = {from};
    dist[from] = 0;
    int last = from;
    while (!q.empty()) {
      const int x = q.front();
      q.pop_front();
      last = x;
      for (int y : graph[x]) {
        if (dist[y] >= 0) continue;
        dist[y] = dist[x] + 1;
        (*parent)[y] = x;
        q.push_back(y);
      }
    }
    return last;
  };
  std::vector<int> parent;
  const int end_a = farthest(0, &parent);
  const int end_b = farthest(end_a, &parent);
  for (int x = end_b; x >= 0; x = parent[x]) plan.path.push_back(x);
  const std::vector<int>& path = plan.path;
  std::vector<int> ring_pos;  // indices in `path` of its rings
  for (int i = 0; i < static_cast<int>(path.size()); ++i) {
    if (path[i] < m) ring_pos.push_back(i);
  }
  plan.off_path = static_cast<int64_t>(m) - static_cast<int64_t>(ring_pos.size());
  {
    std::vector<int> pos(graph.size(), -1);
    for (int i = 0; i < static_cast<int>(path.size()); ++i) pos[path[i]] = i;
    for (int x = m; x < static_cast<int>(graph.size()); ++x) {
      if (pos[x] >= 0 || graph[x].empty()) continue;
      FamilyPlan::Side s{static_cast<int>(path.size()), -1, x};
      for (int y : graph[x]) {
        s.lo = pos[y] < 0 ? -1 : std::min(s.lo, pos[y]);
        s.hi = std::max(s.hi, pos[y]);
        if (pos[y] < 0) break;  // next to a ring off the path: left alone
      }
      if (s.lo >= 0) plan.side.push_back(s);
    }
    std::sort(plan.side.begin(), plan.side.end(), [](const FamilyPlan::Side& a, const FamilyPlan::Side& b) {
      return a.lo != b.lo ? a.lo < b.lo : a.node < b.node;
    });
  }
  std::vector<int>& slots = plan.slots;
  if (!path.empty() && path.front() >= m) slots.push_back(0);
  for (int pos : ring_pos) slots.push_back(pos);
  if (path.size() > 1 && path.back() >= m) slots.push_back(static_cast<int>(path.size()) - 1);
  const int ns = static_cast<int>(slots.size());
  auto is_cap = [&](int k) { return path[slots[k]] >= m; };
  const bool open_first = !path.empty() && path.front() < m, open_last = !path.empty() && path.back() < m;
  auto allowed = [&](int k) {
    return !is_cap(k + 1) && !(open_first && k == 0) && !(open_last && k + 2 == ns - 1) &&
           !(is_cap(k) && is_cap(k + 2));
  };
  plan.node_size.assign(graph.size(), 0);
  for (Id h = first_pillow; h < mesh_.ncells(); ++h) {
    if (owner[h] >= 0) {
      if (plan.ring_index[owner[h]] >= 0) ++plan.node_size[plan.ring_index[owner[h]]];
    } else {
      ++plan.node_size[m + plan.comp[h]];
    }
  }
  // Cells a pair removes: both sheets' region hexes, both collapsed rings, and the band between them (the
  // bridge ring, components between, and a cap when one side is a cap).
  auto pair_gain = [&](int k, int k2) {
    int64_t g = 0;
    for (int x : BandNodes(plan, k, k2)) g += plan.node_size[x];
    for (int e : {k, k2}) {
      if (!is_cap(e)) {
        const Candidate& c = cands_[family[path[slots[e]]]];
        g += static_cast<int64_t>(c.inside.size() + c.ring.size());
      }
    }
    return g;
  };
  int64_t best_score = std::numeric_limits<int64_t>::min();
  for (int phase = 0; phase < 4; ++phase) {
    std::vector<std::pair<int, int>> pairs;
    int64_t gain = 0;
    if (phase == 3 && ns > 3 && is_cap(0) && !is_cap(1)) pairs.push_back({0, 1});
    int k = phase;
    for (; k + 2 < ns; k += 4) {
      if (allowed(k)) pairs.push_back({k, k + 2});
    }
    if (k + 1 == ns - 1 && k > 0 && is_cap(ns - 1) && !is_cap(k)) pairs.push_back({k, k + 1});
    // A pair the gate banned (it left inverted cells) is not tried again: another phase may do better.
    std::erase_if(pairs, [&](const std::pair<int, int>& ab) { return banned_.count(KeyOf(plan, ab.first, ab.second)) > 0; });
    // Cells under staircase steps in the bands (report_steps_: they would be trimmed, so a phase that
    // puts the steps in its spacers is worth more).
    int64_t steps = 0;
    for (const auto& [a, b] : pairs) {
      gain += pair_gain(a, b);
      if (!report_steps_) continue;
      for (int x : BandNodes(plan, a, b)) {
        if (x >= m && x != path[slots[a]] && x != path[slots[b]]) steps += plan.node_size[x];
      }
    }
    if (gain > 0 && gain - kStepWeight * steps > best_score) {
      best_score = gain - kStepWeight * steps;
      plan.gain = gain;
      plan.pairs = std::move(pairs);
    }
  }
  return plan;
}

}  // namespace

PassResult RunHexPass(const Mesh& mesh, const std::vector<CellRole>& cell_roles,
                      const std::vector<uint8_t>& vert_locked, const std::set<PairKey>& banned,
                      CoarsenDiagnostics* diag, int family_rank, const BoundaryModel* boundary,
                      bool report_steps) {
  HexPass pass(mesh, cell_roles, vert_locked, banned, diag, family_rank, report_steps);
  pass.set_boundary(boundary);
  return pass.Run();
}

}  // namespace meshadapt::core
