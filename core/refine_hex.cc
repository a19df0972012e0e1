// SPDX-License-Identifier: Apache-2.0
// Hex refinement templates: node-based 3-refinement (Schneiders; Harris, Benzley & Owen 2004; Ito, Shih &
// Soni 2009). The nodes of the given cells are marked; the marking is closed so that every hex's marked
// corners form one of five patterns, each with a template in parametric space [0, 1]^3:
//   none: the cell is kept;  one corner: 4 hexes;  one edge: 11 hexes;  one face: 22 hexes;  all: 27.
// Conformity by construction: a template's faces split by the face's own corner marks only, with one shared
// set of face splits (none: 1 quad; one corner: 3 quads; one edge: 7 quads; all four: 3 x 3), each symmetric
// under the face's symmetries that keep its marks, and an edge with one marked end gets one node a third
// from that end, with two marked ends two nodes at thirds. New face and edge nodes are identified across
// cells by the global ids of the face / edge corners and their position in a frame fixed by those ids, so
// both sides of a face find the same nodes.
// Limits: concave marks (two faces, or three faces at a corner) have no template, so a staircase region
// closes to its structured hull (a ball of 208 cells in a grid refines its 8^3 bounding box). A distorted
// parent whose template gives a child with non-positive scaled Jacobian is INVALID_ARGUMENT naming the
// first such parent (input order); nothing is returned then.
#include <algorithm>
#include <array>
#include <cstdint>
#include <cstdlib>
#include <deque>
#include <span>
#include <string>
#include <vector>

#include "absl/container/flat_hash_map.h"
#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/str_cat.h"
#include "core/csr.h"
#include "core/quality.h"
#include "core/reference_cell.h"
#include "core/refine_templates.h"

namespace meshadapt::core {
namespace {

// Parametric points in units of 1/kDen (a third is 12).
constexpr int kDen = 36;
constexpr int kThird = kDen / 3;
using Param = std::array<int, 3>;
using ChildHex = std::array<Param, 8>;

// Local vertex of the reference hex at a parametric corner (coordinates 0 or kDen).
int CornerVertex(const Param& p) {
  const int x = p[0] == kDen ? 1 : 0;
  const int y = p[1] == kDen ? 1 : 0;
  const int z = p[2] == kDen ? 1 : 0;
  static constexpr int kXy2Vert[2][2] = {{0, 3}, {1, 2}};  // [x][y]
  return kXy2Vert[x][y] + 4 * z;
}

Param VertexCorner(int v) {
  static constexpr int kCorners[8][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0},
                                         {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
  return {kCorners[v][0] * kDen, kCorners[v][1] * kDen, kCorners[v][2] * kDen};
}

// Sign of the centre Jacobian of a child in parametric space (principal axes, as Verdict's centre term).
int64_t CentreDet(const ChildHex& h) {
  std::array<int64_t, 3> a{}, b{}, c{};
  for (int k = 0; k < 3; ++k) {
    a[k] = int64_t{h[1][k]} + h[2][k] + h[6][k] + h[5][k] - h[0][k] - h[3][k] - h[7][k] - h[4][k];
    b[k] = int64_t{h[3][k]} + h[2][k] + h[6][k] + h[7][k] - h[0][k] - h[1][k] - h[5][k] - h[4][k];
    c[k] = int64_t{h[4][k]} + h[5][k] + h[6][k] + h[7][k] - h[0][k] - h[1][k] - h[2][k] - h[3][k];
  }
  return a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) +
         a[2] * (b[0] * c[1] - b[1] * c[0]);
}

// Mirrors a left-handed child into the reference orientation (bottom and top reversed).
ChildHex RightHanded(const ChildHex& h) {
  if (CentreDet(h) > 0) return h;
  return {h[0], h[3], h[2], h[1], h[4], h[7], h[6], h[5]};
}

// The shared face splits, in face coordinates (s, t) with the marks at t = 0 (edge) or at the origin
// (corner). Only the parts the templates extrude are needed: the one-edge split above its first row.
struct Quad2 {
  std::array<std::array<int, 2>, 4> v;
};
constexpr int k1 = kThird, k2 = 2 * kThird, k3 = kDen;
// Height of the one-edge split's two inner nodes: 7/9 rather than 2/3 lifts the template minimum scaled
// Jacobians (unit cube, with kInner below: edge 0.41 -> 0.49, face 0.32 -> 0.46; the gmsh part 0.14 ->
// 0.25; a sweep over multiples of 1/36).
constexpr int kUpper = 28;
// One-edge split, the four quads above the row of three small squares along the marked edge.
constexpr std::array<Quad2, 4> kEdgeSplitUpper = {{
    {{{{0, k1}, {k1, k1}, {k1, kUpper}, {0, k3}}}},
    {{{{k1, k1}, {k2, k1}, {k2, kUpper}, {k1, kUpper}}}},
    {{{{k2, k1}, {k3, k1}, {k3, k3}, {k2, kUpper}}}},
    {{{{k1, kUpper}, {k2, kUpper}, {k3, k3}, {0, k3}}}},
}};

ChildHex Box(int x0, int y0, int z0, int x1, int y1, int z1) {
  return {Param{x0, y0, z0}, Param{x1, y0, z0}, Param{x1, y1, z0}, Param{x0, y1, z0},
          Param{x0, y0, z1}, Param{x1, y0, z1}, Param{x1, y1, z1}, Param{x0, y1, z1}};
}

// Corner 0 marked: the small corner cube and three hexes reaching to the far corner.
std::vector<ChildHex> CornerTemplate() {
  std::vector<ChildHex> t = {Box(0, 0, 0, k1, k1, k1)};
  t.push_back({Param{k1, 0, 0}, Param{k3, 0, 0}, Param{k3, k3, 0}, Param{k1, k1, 0}, Param{k1, 0, k1},
               Param{k3, 0, k3}, Param{k3, k3, k3}, Param{k1, k1, k1}});
  t.push_back({Param{0, k1, 0}, Param{k1, k1, 0}, Param{k3, k3, 0}, Param{0, k3, 0}, Param{0, k1, k1},
               Param{k1, k1, k1}, Param{k3, k3, k3}, Param{0, k3, k3}});
  t.push_back({Param{0, 0, k1}, Param{k1, 0, k1}, Param{k1, k1, k1}, Param{0, k1, k1}, Param{0, 0, k3},
               Param{k3, 0, k3}, Param{k3, k3, k3}, Param{0, k3, k3}});
  return t;
}

// Edge 0-1 (along x at y = z = 0) marked: the corner split of the y-z section (a small square and two
// quads meeting on the diagonal y = z) extruded along x, the small square in thirds and each quad by the
// one-edge split of the face it rests on (bottom z = 0, front y = 0); both meet the diagonal in the same
// split, (s, t) -> (s, t, t).
std::vector<ChildHex> EdgeTemplate() {
  std::vector<ChildHex> t;
  for (int i = 0; i < 3; ++i) t.push_back(Box(i * k1, 0, 0, (i + 1) * k1, k1, k1));
  for (const Quad2& q : kEdgeSplitUpper) {
    ChildHex bottom, front;
    for (int k = 0; k < 4; ++k) {
      const int s = q.v[k][0], u = q.v[k][1];
      bottom[k] = {s, u, 0};
      bottom[k + 4] = {s, u, u};
      front[k] = {s, 0, u};
      front[k + 4] = {s, u, u};
    }
    t.push_back(bottom);
    t.push_back(front);
  }
  return t;
}

// Face 0-1-2-3 (bottom, z = 0) marked: a layer of 3 x 3 cubes; a second layer from the 4 x 4 grid at
// z = 1/3 to a grid G whose corners are the top corners and whose side nodes are the one-edge splits'
// nodes at z = kUpper; then the two U-turns of the 2D split in turn: a row of three hexes along y closes x,
// and one hex under the top face closes y (9 + 9 + 3 + 1).
std::vector<ChildHex> FaceTemplate() {
  // Height of the inner nodes of G: under the side nodes (kUpper), so the row hexes keep volume; 5/9 is
  // the best multiple of 1/36 for the template's minimum scaled Jacobian.
  constexpr int kInner = 20;
  auto b = [](int i, int j) { return Param{i * k1, j * k1, k1}; };
  auto g = [](int i, int j) {
    const bool side_i = i == 0 || i == 3, side_j = j == 0 || j == 3;
    if (side_i && side_j) return Param{i * k1, j * k1, k3};
    if (side_i || side_j) return Param{i * k1, j * k1, kUpper};
    return Param{i * k1, j * k1, kInner};
  };
  std::vector<ChildHex> t;
  for (int j = 0; j < 3; ++j) {
    for (int i = 0; i < 3; ++i) t.push_back(Box(i * k1, j * k1, 0, (i + 1) * k1, (j + 1) * k1, k1));
  }
  for (int j = 0; j < 3; ++j) {
    for (int i = 0; i < 3; ++i) {
      t.push_back({b(i, j), b(i + 1, j), b(i + 1, j + 1), b(i, j + 1), g(i, j), g(i + 1, j), g(i + 1, j + 1),
                   g(i, j + 1)});
    }
  }
  for (int j = 0; j < 3; ++j) {
    t.push_back({g(1, j), g(2, j), g(2, j + 1), g(1, j + 1), g(0, j), g(3, j), g(3, j + 1), g(0, j + 1)});
  }
  t.push_back({g(0, 1), g(3, 1), g(3, 2), g(0, 2), g(0, 0), g(3, 0), g(3, 3), g(0, 3)});
  return t;
}

std::vector<ChildHex> FullTemplate() {
  std::vector<ChildHex> t;
  for (int k = 0; k < 3; ++k) {
    for (int j = 0; j < 3; ++j) {
      for (int i = 0; i < 3; ++i) t.push_back(Box(i * k1, j * k1, k * k1, (i + 1) * k1, (j + 1) * k1, (k + 1) * k1));
    }
  }
  return t;
}

// A symmetry of the cube: mapped[i] = flip[i] ? kDen - p[perm[i]] : p[perm[i]].
struct Symmetry {
  std::array<int, 3> perm;
  std::array<bool, 3> flip;
  Param Apply(const Param& p) const {
    Param q;
    for (int i = 0; i < 3; ++i) q[i] = flip[i] ? kDen - p[perm[i]] : p[perm[i]];
    return q;
  }
  // Whether it turns right-handed children left-handed (an odd permutation times an odd number of flips).
  bool Reflects() const {
    int odd = (perm[0] > perm[1]) + (perm[0] > perm[2]) + (perm[1] > perm[2]);
    for (bool f : flip) odd += f ? 1 : 0;
    return odd % 2 == 1;
  }
};

// A template as its distinct parametric points and children indexing them, so a cell looks each new node
// up once however many children share it.
constexpr int kMaxPoints = 64;  // the full template's 4^3
struct Template {
  std::vector<Param> points;  // at most kMaxPoints
  std::vector<std::array<uint8_t, 8>> children;
};

Template Indexed(const std::vector<ChildHex>& hexes) {
  Template t;
  for (const ChildHex& h : hexes) {
    const ChildHex right = RightHanded(h);
    std::array<uint8_t, 8> child;
    for (int v = 0; v < 8; ++v) {
      auto it = std::find(t.points.begin(), t.points.end(), right[v]);
      if (it == t.points.end()) it = t.points.insert(it, right[v]);
      child[v] = static_cast<uint8_t>(it - t.points.begin());
    }
    t.children.push_back(child);
  }
  if (t.points.size() > kMaxPoints) std::abort();  // static data: a wrong template fails every test
  return t;
}

struct Templates {
  std::array<Template, 4> canonical;  // corner, edge, face, full
  // mark mask (bit v: local vertex v marked) -> template index and the symmetry taking it there; -1: none.
  std::array<int8_t, 256> mask2template;
  std::array<Symmetry, 256> mask2symmetry;
};

const Templates& GetTemplates() {
  static const Templates* const templates = [] {
    auto* t = new Templates;
    t->canonical = {Indexed(CornerTemplate()), Indexed(EdgeTemplate()), Indexed(FaceTemplate()),
                    Indexed(FullTemplate())};
    t->mask2template.fill(-1);
    const std::array<uint8_t, 4> canonical_masks = {0x01, 0x03, 0x0F, 0xFF};
    std::array<int, 3> perm = {0, 1, 2};
    std::vector<Symmetry> symmetries;
    do {
      for (int f = 0; f < 8; ++f) symmetries.push_back({perm, {(f & 1) != 0, (f & 2) != 0, (f & 4) != 0}});
    } while (std::next_permutation(perm.begin(), perm.end()));
    for (int k = 0; k < 4; ++k) {
      for (const Symmetry& s : symmetries) {
        int mask = 0;
        for (int v = 0; v < 8; ++v) {
          if ((canonical_masks[k] >> v) & 1) mask |= 1 << CornerVertex(s.Apply(VertexCorner(v)));
        }
        if (t->mask2template[mask] < 0) {
          t->mask2template[mask] = static_cast<int8_t>(k);
          t->mask2symmetry[mask] = s;
        }
      }
    }
    return t;
  }();
  return *templates;
}

// Identity of a node across cells: a corner is its vertex; an edge node the edge's end ids and its place
// from the smaller; a face node three of the face's corner ids and (s, t) in the frame at its smallest
// corner, first axis toward the smaller neighbour; an interior node its cell and parametric point.
using NodeKey = std::array<int32_t, 6>;

NodeKey KeyOf(const Param& p, const Id* verts, Id cell, Id* corner) {
  int on_bound = 0;
  for (int k = 0; k < 3; ++k) on_bound += (p[k] == 0 || p[k] == kDen) ? 1 : 0;
  *corner = kNone;
  if (on_bound == 3) {
    *corner = verts[CornerVertex(p)];
    return {};
  }
  if (on_bound == 0) return {3, cell, p[0], p[1], p[2], 0};
  if (on_bound == 2) {
    int axis = 0;
    while (p[axis] == 0 || p[axis] == kDen) ++axis;
    Param pa = p, pb = p;
    pa[axis] = 0;
    pb[axis] = kDen;
    Id a = verts[CornerVertex(pa)], b = verts[CornerVertex(pb)];
    int t = p[axis];
    if (a > b) {
      std::swap(a, b);
      t = kDen - t;
    }
    return {1, a, b, t, 0, 0};
  }
  int fixed = 0;
  while (p[fixed] != 0 && p[fixed] != kDen) ++fixed;
  const int k1_axis = (fixed + 1) % 3, k2_axis = (fixed + 2) % 3;
  // Face corners in cyclic order in (s, t) = (p[k1_axis], p[k2_axis]).
  static constexpr int kSt[4][2] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  std::array<Id, 4> g;
  for (int c = 0; c < 4; ++c) {
    Param q = p;
    q[k1_axis] = kSt[c][0] * kDen;
    q[k2_axis] = kSt[c][1] * kDen;
    g[c] = verts[CornerVertex(q)];
  }
  const int m = static_cast<int>(std::min_element(g.begin(), g.end()) - g.begin());
  const int next = (m + 1) % 4, prev = (m + 3) % 4;
  const int first = g[next] < g[prev] ? next : prev, second = first == next ? prev : next;
  const int ps = p[k1_axis] - kSt[m][0] * kDen, pt = p[k2_axis] - kSt[m][1] * kDen;
  auto along = [&](int c) {  // component of (ps, pt) along the unit axis from corner m to corner c
    return (kSt[c][0] - kSt[m][0]) * ps + (kSt[c][1] - kSt[m][1]) * pt;
  };
  return {2, g[m], g[first], g[second], along(first), along(second)};
}

std::array<double, 3> Trilinear(const Mesh& mesh, const Id* verts, const Param& p) {
  const double u = double(p[0]) / kDen, v = double(p[1]) / kDen, w = double(p[2]) / kDen;
  const double n[8] = {(1 - u) * (1 - v) * (1 - w), u * (1 - v) * (1 - w), u * v * (1 - w), (1 - u) * v * (1 - w),
                       (1 - u) * (1 - v) * w,       u * (1 - v) * w,       u * v * w,       (1 - u) * v * w};
  std::array<double, 3> x = {0, 0, 0};
  for (int k = 0; k < 8; ++k) {
    for (int d = 0; d < 3; ++d) x[d] += n[k] * mesh.coords[3 * static_cast<int64_t>(verts[k]) + d];
  }
  return x;
}

// The parent's local facet a child facet lies on (all four parametric points on one cube face), or -1.
int8_t FacetOnParent(const ChildHex& h, int child_facet) {
  const auto& fv = Hex8::kFacet2Verts[child_facet];
  for (int k = 0; k < 3; ++k) {
    for (int side = 0; side < 2; ++side) {
      const int value = side * kDen;
      bool all = true;
      for (int8_t v : fv) all = all && h[v][k] == value;
      if (!all) continue;
      // x = 0: f5, x = 1: f3, y = 0: f2, y = 1: f4, z = 0: f0, z = 1: f1.
      static constexpr int8_t kFace[3][2] = {{5, 3}, {2, 4}, {0, 1}};
      return kFace[k][side];
    }
  }
  return -1;
}

uint8_t MaskOf(const Mesh& mesh, Id c, const std::vector<uint8_t>& marked) {
  uint8_t m = 0;
  for (int v = 0; v < 8; ++v) m |= static_cast<uint8_t>(marked[mesh.cell(c)[v]] << v);
  return m;
}

// Closes the marking: a cell whose marks are not a template pattern gets its face marked when they lie on
// one face (the first in facet order), else all its corners; cells around newly marked nodes are looked at
// again, in FIFO order from the cells in input order, so the closure is deterministic.
void CloseMarking(const Mesh& mesh, std::vector<uint8_t>& marked) {
  const Templates& templates = GetTemplates();
  const Csr vert2items = InvertMap(mesh.cell2verts, mesh.nverts());
  std::deque<Id> queue;
  std::vector<uint8_t> queued(mesh.ncells(), 1);
  for (Id c = 0; c < mesh.ncells(); ++c) queue.push_back(c);
  while (!queue.empty()) {
    const Id c = queue.front();
    queue.pop_front();
    queued[c] = 0;
    const uint8_t m = MaskOf(mesh, c, marked);
    if (m == 0 || templates.mask2template[m] >= 0) continue;
    uint8_t add = 0xFF;
    for (const auto& fv : Hex8::kFacet2Verts) {
      uint8_t fm = 0;
      for (int8_t v : fv) fm |= static_cast<uint8_t>(1 << v);
      if ((m & ~fm) == 0) {
        add = fm;
        break;
      }
    }
    for (int v = 0; v < 8; ++v) {
      const Id node = mesh.cell(c)[v];
      if (!((add >> v) & 1) || marked[node]) continue;
      marked[node] = 1;
      for (Id item : vert2items.row(node)) {
        const Id other = item / 8;
        if (!queued[other]) {
          queued[other] = 1;
          queue.push_back(other);
        }
      }
    }
  }
}

}  // namespace

absl::StatusOr<TemplateRefinement> RefineHexCells(const Mesh& mesh, std::span<const Id> cells) {
  if (mesh.cell_type != CellType::kHex8) {
    return absl::InvalidArgumentError("RefineHexCells needs a HEX8 mesh");
  }
  std::vector<uint8_t> marked(mesh.nverts(), 0);
  for (const Id c : cells) {
    if (c < 0 || c >= mesh.ncells()) {
      return absl::InvalidArgumentError(absl::StrCat("cell ", c, " to refine is out of range [0, ", mesh.ncells(), ")"));
    }
    for (int v = 0; v < 8; ++v) marked[mesh.cell(c)[v]] = 1;
  }
  CloseMarking(mesh, marked);

  const Templates& templates = GetTemplates();
  TemplateRefinement r;
  r.mesh.cell_type = CellType::kHex8;
  r.mesh.coords = mesh.coords;
  r.node_parent.resize(mesh.nverts());
  for (Id v = 0; v < mesh.nverts(); ++v) r.node_parent[v] = v;
  std::vector<uint8_t> masks(mesh.ncells());
  int64_t out_cells = 0, new_points = 0;  // upper bound for the new nodes: every template point
  for (Id c = 0; c < mesh.ncells(); ++c) {
    masks[c] = MaskOf(mesh, c, marked);
    if (masks[c] == 0) {
      ++out_cells;
      continue;
    }
    const Template& t = templates.canonical[templates.mask2template[masks[c]]];
    out_cells += static_cast<int64_t>(t.children.size());
    new_points += static_cast<int64_t>(t.points.size()) - 8;
  }
  r.mesh.cell2verts.reserve(8 * out_cells);
  r.mesh.cell_blocks.reserve(out_cells);
  r.cell_parent.reserve(out_cells);
  r.facet_on_parent.reserve(6 * out_cells);
  // Shared face and edge nodes are counted once per side: half the bound is near the count.
  r.mesh.coords.reserve(r.mesh.coords.size() + 3 * new_points / 2);
  r.node_parent.reserve(mesh.nverts() + new_points / 2);
  for (Id c = 0; c < mesh.ncells(); ++c) {
    if (masks[c] != 0) continue;
    r.mesh.cell2verts.insert(r.mesh.cell2verts.end(), mesh.cell(c), mesh.cell(c) + 8);
    r.mesh.cell_blocks.push_back(mesh.cell_blocks[c]);
    r.cell_parent.push_back(c);
    for (int8_t f = 0; f < 6; ++f) r.facet_on_parent.push_back(f);
  }
  const Id first_child = static_cast<Id>(r.cell_parent.size());
  absl::flat_hash_map<NodeKey, Id> key2node;
  key2node.reserve(new_points / 2);
  for (Id c = 0; c < mesh.ncells(); ++c) {
    const uint8_t m = masks[c];
    if (m == 0) continue;
    const int k = templates.mask2template[m];
    const Symmetry& sym = templates.mask2symmetry[m];
    (k == 3 ? r.cells_refined : r.cells_templated) += 1;
    const Id* verts = mesh.cell(c);
    const Template& t = templates.canonical[k];
    std::array<Param, kMaxPoints> points;
    std::array<Id, kMaxPoints> nodes;
    for (size_t i = 0; i < t.points.size(); ++i) {
      points[i] = sym.Apply(t.points[i]);
      const NodeKey key = KeyOf(points[i], verts, c, &nodes[i]);
      if (nodes[i] != kNone) continue;
      const auto [it, inserted] = key2node.try_emplace(key, r.mesh.nverts());
      if (inserted) {
        const std::array<double, 3> x = Trilinear(mesh, verts, points[i]);
        r.mesh.coords.insert(r.mesh.coords.end(), x.begin(), x.end());
        r.node_parent.push_back(kNone);
      }
      nodes[i] = it->second;
    }
    static constexpr int kMirror[8] = {0, 3, 2, 1, 4, 7, 6, 5};
    const bool mirror = sym.Reflects();
    for (const std::array<uint8_t, 8>& child : t.children) {
      ChildHex h;
      for (int v = 0; v < 8; ++v) {
        const uint8_t i = child[mirror ? kMirror[v] : v];
        h[v] = points[i];
        r.mesh.cell2verts.push_back(nodes[i]);
      }
      r.mesh.cell_blocks.push_back(mesh.cell_blocks[c]);
      r.cell_parent.push_back(c);
      for (int f = 0; f < 6; ++f) r.facet_on_parent.push_back(FacetOnParent(h, f));
    }
  }
  // A distorted parent can give an inverted child: refuse it, naming the first such parent.
  for (Id child = first_child; child < r.mesh.ncells(); ++child) {
    const double sj = ScaledJacobian(r.mesh, child);
    if (!(sj > 0)) {
      return absl::InvalidArgumentError(absl::StrCat("refining cell ", r.cell_parent[child],
                                                     " by its template gives an inverted child (scaled Jacobian ",
                                                     sj, "): the cell is too distorted"));
    }
  }
  return r;
}

}  // namespace meshadapt::core
