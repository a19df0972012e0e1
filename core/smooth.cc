// SPDX-License-Identifier: Apache-2.0
#include "core/smooth.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "core/adjacency.h"
#include "core/boundary_model.h"
#include "core/csr.h"
#include "core/parallel.h"
#include "core/quality.h"
#include "core/reference_cell.h"

namespace meshadapt::core {
namespace {

// A free boundary node slides in [kSlideMin, kSlideMax] of the segment between its boundary neighbours, so it
// never reaches them and the boundary polyline keeps its order.
constexpr double kSlideMin = 0.05, kSlideMax = 0.95;
// Relative tolerance on |cross| / (|e1| |e2|) for "three boundary nodes are collinear".
constexpr double kCollinearTol = 1e-12;
// HEX8: relative tolerance on |n . (p - x)| / |p - x| for "boundary face vertex p lies in the plane through x".
constexpr double kCoplanarTol = 1e-12;
// HEX8: two boundary planes meeting at a feature edge must differ by more than this (|n1 x n2|).
constexpr double kFeatureAngleTol = 1e-6;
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

struct Vec3 {
  double x = 0, y = 0, z = 0;
};
Vec3 operator+(Vec3 a, Vec3 b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
Vec3 operator-(Vec3 a, Vec3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
Vec3 operator*(double s, Vec3 a) { return {s * a.x, s * a.y, s * a.z}; }
double Dot(Vec3 a, Vec3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
Vec3 Cross(Vec3 a, Vec3 b) { return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x}; }
double Det(Vec3 a, Vec3 b, Vec3 c) { return Dot(a, Cross(b, c)); }

Vec3 Pos3(const Mesh& mesh, Id v) {
  const double* p = mesh.coords.data() + 3 * static_cast<int64_t>(v);
  return {p[0], p[1], p[2]};
}
void SetPos3(Mesh* mesh, Id v, Vec3 x) {
  double* p = mesh->coords.data() + 3 * static_cast<int64_t>(v);
  p[0] = x.x;
  p[1] = x.y;
  p[2] = x.z;
}

// kSlide: along the line through bprev and bnext (QUAD4 boundary, HEX8 feature edge). kPlane (HEX8): within
// the plane of the node's boundary faces.
enum class Kind : uint8_t { kFixed, kInterior, kSlide, kPlane };

// HEX8: a boundary face at a free node, its other vertices in the face's order (counter-clockwise seen from
// outside, the node first), and its unit outward normal when the smoother started.
struct BoundaryFace {
  Id next, opp, prev;
  Vec3 n;
  bool strict = true;  // false: it started flat or folded, and only the node's own corners are checked
  int32_t part = -1;   // with a boundary model: the face's smooth part (-1: not on the input boundary)
};

// The free nodes and the cells touching them, numbered locally so that the sweeps work on compact arrays.
struct Local {
  std::vector<Id> node2vert;  // free node -> mesh vertex, increasing
  std::vector<Id> vert2node;  // mesh vertex -> free node or kNone
  std::vector<Kind> kind;
  std::vector<Id> bprev, bnext;                    // boundary neighbours (mesh vertices) of slide nodes
  std::vector<Id> node_off;                        // node -> slots [node_off[i], node_off[i+1])
  std::vector<Id> slot_cell;                       // local cell of the slot
  std::vector<Id> slot_next, slot_opp, slot_prev;  // QUAD4: the other vertices of that cell, in order
  std::vector<uint8_t> slot_lv;                    // HEX8: the node's local vertex in that cell
  std::vector<Id> nbr_off, nbr;                    // HEX8: node -> its edge neighbours (mesh vertices)
  std::vector<Id> bface_off;                       // HEX8: node -> bfaces [bface_off[i], bface_off[i+1])
  std::vector<BoundaryFace> bfaces;                // HEX8: the boundary faces at each node
  std::vector<Id> cell2mesh;                       // local cell -> mesh cell
  std::vector<double> sj;                          // ScaledJacobian of each local cell, kept current
  std::vector<Vec3> plane_n;                       // HEX8 kPlane: the normal of the node's sliding plane
  // With a boundary model: the class of each free node; slide and plane moves go back onto the input.
  const BoundaryModel* model = nullptr;
  std::vector<BoundaryClass> cls;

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

// An orthonormal basis of the plane with unit normal n, exactly zero wherever n is (face normals are
// normalised by division, so an axis-aligned one is exact): x + u e1 + v e2 keeps such a plane's coordinate
// bit-identical.
void PlaneBasis(Vec3 n, Vec3* e1, Vec3* e2) {
  const double ax = std::abs(n.x), ay = std::abs(n.y), az = std::abs(n.z);
  const Vec3 axis = ax <= ay && ax <= az ? Vec3{1, 0, 0} : (ay <= az ? Vec3{0, 1, 0} : Vec3{0, 0, 1});
  Vec3 u = Cross(n, axis);
  const double len = std::sqrt(Dot(u, u));
  u = {u.x / len, u.y / len, u.z / len};
  *e1 = u;
  *e2 = Cross(n, u);
}

Vec3 InPlane(Vec3 d, Vec3 e1, Vec3 e2) { return Dot(d, e1) * e1 + Dot(d, e2) * e2; }

bool OnPlane(Vec3 x, Vec3 n, Vec3 p) {
  const Vec3 d = p - x;
  return std::abs(Dot(n, d)) <= kCoplanarTol * std::sqrt(Dot(d, d));
}

// The face corners that depend on the node at x are convex seen along the face's starting normal. (The
// opposite corner is kept by the moves of the nodes it depends on.)
bool FaceCornersOk(Vec3 x, Vec3 nx, Vec3 o, Vec3 p, Vec3 n) {
  return Dot(Cross(nx - x, p - x), n) > 0 && Dot(Cross(o - nx, x - nx), n) > 0 && Dot(Cross(x - p, o - p), n) > 0;
}
bool FaceOk(Vec3 x, Vec3 nx, Vec3 o, Vec3 p, Vec3 n) {
  return FaceCornersOk(x, nx, o, p, n) && Dot(Cross(p - o, nx - o), n) > 0;
}

// ends: (neighbour, plane or part) for the two boundary edges of each face at a node. True when the faces
// close one fan (every boundary edge at the node on exactly two of them); the neighbours whose two faces
// differ (the feature edges, at most two) go to feature[0..*nfeatures).
bool FanFeatures(std::vector<std::pair<Id, int>>* ends, Id feature[2], int* nfeatures) {
  std::sort(ends->begin(), ends->end());
  for (size_t k = 0; k < ends->size(); k += 2) {
    if (k + 1 >= ends->size() || (*ends)[k + 1].first != (*ends)[k].first) return false;
    if (k + 2 < ends->size() && (*ends)[k + 2].first == (*ends)[k].first) return false;
    if ((*ends)[k].second == (*ends)[k + 1].second) continue;
    if (*nfeatures == 2) return false;
    feature[(*nfeatures)++] = (*ends)[k].first;
  }
  return true;
}

// HEX8 boundary rule, from the boundary faces at free node i: all coplanar with one outward normal and
// convex, fanning around the node once -> kPlane; two such planes whose shared edges at the node run to two
// neighbours collinear with it -> kSlide along that feature line; anything else (corners, curved or folded
// surfaces) stays.
void ClassifyHexBoundaryNode(const Mesh& mesh, Local* local, Id i, std::vector<std::pair<Id, int>>* ends) {
  const Vec3 x = Pos3(mesh, local->node2vert[i]);
  Vec3 planes[2];
  int nplanes = 0;
  ends->clear();
  // Faces that are convex give the planes. A face that is not (flat or folded: what a column collapse leaves
  // where a ring ends on the boundary) joins a plane through all its points; moves must then make the node's
  // own corners of it convex, which is how such a face gets unfolded.
  int deferred = 0;
  for (Id k = local->bface_off[i]; k < local->bface_off[i + 1]; ++k) {
    const BoundaryFace& f = local->bfaces[k];
    const Vec3 nx = Pos3(mesh, f.next), o = Pos3(mesh, f.opp), p = Pos3(mesh, f.prev);
    if (!(Dot(f.n, f.n) > 0) || !FaceOk(x, nx, o, p, f.n)) {
      ++deferred;
      continue;
    }
    int g = 0;
    while (g < nplanes && !(Dot(f.n, planes[g]) > 0 && OnPlane(x, planes[g], nx) && OnPlane(x, planes[g], o) &&
                            OnPlane(x, planes[g], p))) {
      ++g;
    }
    if (g == nplanes) {
      if (nplanes == 2 || !OnPlane(x, f.n, nx) || !OnPlane(x, f.n, o) || !OnPlane(x, f.n, p)) return;
      planes[nplanes++] = f.n;
    }
    ends->push_back({f.next, g});
    ends->push_back({f.prev, g});
  }
  if (deferred > 0) {
    if (nplanes == 0) return;
    for (Id k = local->bface_off[i]; k < local->bface_off[i + 1]; ++k) {
      BoundaryFace& f = local->bfaces[k];
      const Vec3 nx = Pos3(mesh, f.next), o = Pos3(mesh, f.opp), p = Pos3(mesh, f.prev);
      if (Dot(f.n, f.n) > 0 && FaceOk(x, nx, o, p, f.n)) continue;
      int g = 0;
      while (g < nplanes && !(OnPlane(x, planes[g], nx) && OnPlane(x, planes[g], o) && OnPlane(x, planes[g], p))) ++g;
      if (g == nplanes) return;
      f.n = planes[g];
      f.strict = false;
      ends->push_back({f.next, g});
      ends->push_back({f.prev, g});
    }
  }
  // A closed fan: every boundary edge at the node is shared by exactly two of its faces.
  Id feature[2];
  int nfeatures = 0;
  if (!FanFeatures(ends, feature, &nfeatures)) return;
  if (nplanes == 1) {
    local->kind[i] = Kind::kPlane;
    local->plane_n[i] = planes[0];
    return;
  }
  const Vec3 cross = Cross(planes[0], planes[1]);
  if (nfeatures != 2 || !(std::sqrt(Dot(cross, cross)) > kFeatureAngleTol)) return;
  const Vec3 a = Pos3(mesh, feature[0]), b = Pos3(mesh, feature[1]);
  const Vec3 e1 = x - a, e2 = b - x, c = Cross(e1, e2);
  const double lengths = std::sqrt(Dot(e1, e1) * Dot(e2, e2));
  if (lengths > 0 && std::sqrt(Dot(c, c)) <= kCollinearTol * lengths && Dot(e1, e2) > 0) {
    local->kind[i] = Kind::kSlide;
    local->bprev[i] = feature[0];
    local->bnext[i] = feature[1];
  }
}

// HEX8 boundary rule with a boundary model: a node of a smooth part whose boundary faces fan once around it
// slides in the plane of their mean normal (kPlane), a feature node between its two neighbours along the
// feature (kSlide); each move then goes back onto the input boundary (OnModel). Faces that are not convex
// (what a column collapse leaves) are checked on the node's own corners only, as in the exact rule.
void ClassifyHexBoundaryNodeWithModel(const Mesh& mesh, Local* local, Id i, std::vector<std::pair<Id, int>>* ends) {
  const Vec3 x = Pos3(mesh, local->node2vert[i]);
  const BoundaryClass c = local->cls[i];
  if (c.kind != BoundaryKind::kSmooth && c.kind != BoundaryKind::kFeature) return;
  Vec3 mean;
  ends->clear();
  for (Id k = local->bface_off[i]; k < local->bface_off[i + 1]; ++k) {
    const BoundaryFace& f = local->bfaces[k];
    if (f.part < 0) return;
    const Vec3 nx = Pos3(mesh, f.next), o = Pos3(mesh, f.opp), p = Pos3(mesh, f.prev);
    if (Dot(f.n, f.n) > 0 && FaceOk(x, nx, o, p, f.n)) mean = mean + f.n;
    ends->push_back({f.next, f.part});
    ends->push_back({f.prev, f.part});
  }
  const double len = std::sqrt(Dot(mean, mean));
  if (!(len > 0)) return;
  mean = (1.0 / len) * mean;
  for (Id k = local->bface_off[i]; k < local->bface_off[i + 1]; ++k) {
    BoundaryFace& f = local->bfaces[k];
    if (Dot(f.n, f.n) > 0 && FaceOk(x, Pos3(mesh, f.next), Pos3(mesh, f.opp), Pos3(mesh, f.prev), f.n)) continue;
    f.n = mean;
    f.strict = false;
  }
  Id feature[2];
  int nfeatures = 0;
  if (!FanFeatures(ends, feature, &nfeatures)) return;
  if (c.kind == BoundaryKind::kSmooth && nfeatures == 0) {
    local->kind[i] = Kind::kPlane;
    local->plane_n[i] = mean;
  } else if (c.kind == BoundaryKind::kFeature && nfeatures == 2) {
    local->kind[i] = Kind::kSlide;
    local->bprev[i] = feature[0];
    local->bnext[i] = feature[1];
  }
}

// HEX8: edge neighbours, boundary faces and kinds of the free nodes.
void BuildHexNodes(const Mesh& mesh, const std::vector<Id>& facet2opp, const std::vector<int32_t>& facet_part,
                   Local* local) {
  const Id nn = local->nnodes();
  local->nbr_off.assign(1, 0);
  local->nbr_off.reserve(nn + 1);
  std::vector<Id> row;
  for (Id i = 0; i < nn; ++i) {
    row.clear();
    for (Id s = local->node_off[i]; s < local->node_off[i + 1]; ++s) {
      const Id* cell = mesh.cell(local->cell2mesh[local->slot_cell[s]]);
      for (const int8_t k : Hex8::kCorner2Verts[local->slot_lv[s]]) row.push_back(cell[k]);
    }
    std::sort(row.begin(), row.end());
    row.erase(std::unique(row.begin(), row.end()), row.end());
    local->nbr.insert(local->nbr.end(), row.begin(), row.end());
    local->nbr_off.push_back(static_cast<Id>(local->nbr.size()));
  }

  // Boundary faces per free node by counting sort, in facet order.
  local->bface_off.assign(nn + 1, 0);
  Id fv[4];
  const Id nfacets = static_cast<Id>(facet2opp.size());
  for (Id f = 0; f < nfacets; ++f) {
    if (facet2opp[f] != kNone) continue;
    FacetVerts(mesh, f, fv);
    for (const Id v : fv) {
      if (const Id i = local->vert2node[v]; i != kNone) ++local->bface_off[i + 1];
    }
  }
  for (Id i = 0; i < nn; ++i) local->bface_off[i + 1] += local->bface_off[i];
  local->bfaces.resize(local->bface_off[nn]);
  std::vector<Id> fill(local->bface_off.begin(), local->bface_off.end() - 1);
  for (Id f = 0; f < nfacets; ++f) {
    if (facet2opp[f] != kNone) continue;
    FacetVerts(mesh, f, fv);
    Vec3 n = Cross(Pos3(mesh, fv[2]) - Pos3(mesh, fv[0]), Pos3(mesh, fv[3]) - Pos3(mesh, fv[1]));
    const double len = std::sqrt(Dot(n, n));
    n = len > 0 ? Vec3{n.x / len, n.y / len, n.z / len} : Vec3{};
    for (int k = 0; k < 4; ++k) {
      if (const Id i = local->vert2node[fv[k]]; i != kNone) {
        local->bfaces[fill[i]++] = {fv[(k + 1) % 4], fv[(k + 2) % 4], fv[(k + 3) % 4], n, true,
                                    facet_part.empty() ? -1 : facet_part[f]};
      }
    }
  }

  std::vector<std::pair<Id, int>> ends;
  for (Id i = 0; i < nn; ++i) {
    if (local->bface_off[i] == local->bface_off[i + 1]) {
      local->kind[i] = Kind::kInterior;
    } else {
      if (local->model) {
        ClassifyHexBoundaryNodeWithModel(mesh, local, i, &ends);
      } else {
        ClassifyHexBoundaryNode(mesh, local, i, &ends);
      }
    }
  }
}

// The cells touching free nodes, their current quality, and each free node's kind.
bool BuildLocal(const Mesh& mesh, absl::Span<const uint8_t> vert_is_free, const BoundaryModel* model, int threads,
                Local* local) {
  absl::StatusOr<std::vector<Id>> facet2opp = BuildFacetAdjacency(mesh);
  if (!facet2opp.ok()) return false;
  std::vector<BoundaryClass> mesh_cls;
  std::vector<int32_t> facet_part;
  if (model) mesh_cls = model->Classify(mesh, *facet2opp, &facet_part);
  local->model = model;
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
  } else {
    local->slot_lv.reserve(nslots);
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
      } else {
        local->slot_lv.push_back(static_cast<uint8_t>(lv));
      }
    }
    local->node_off.push_back(static_cast<Id>(local->slot_cell.size()));
  }
  local->sj.resize(local->ncells());
  ParallelFor(local->ncells(), threads,
              [&](int64_t c) { local->sj[c] = ScaledJacobian(mesh, local->cell2mesh[c]); });

  const Id nn = local->nnodes();
  local->kind.assign(nn, Kind::kFixed);
  local->bprev.assign(nn, kNone);
  local->bnext.assign(nn, kNone);
  local->plane_n.assign(nn, Vec3{});
  if (model) {
    local->cls.resize(nn);
    for (Id i = 0; i < nn; ++i) local->cls[i] = mesh_cls[local->node2vert[i]];
  }
  if (mesh.cell_type == CellType::kHex8) {
    BuildHexNodes(mesh, *facet2opp, facet_part, local);
    return true;
  }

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
    } else if (nin[i] == 1 && nout[i] == 1 && model) {
      // On a smooth part of the input boundary: slide between the neighbours, then back onto the input.
      if (local->cls[i].kind == BoundaryKind::kSmooth) local->kind[i] = Kind::kSlide;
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
template <typename V>
struct Segment {
  V a, d;
  double lo = kSlideMin, hi = kSlideMax;
  double Param(V x) const { return Dot(x - a, d) / Dot(d, d); }
  V At(double s) const { return a + std::clamp(s, lo, hi) * d; }
  V Project(V x) const { return At(Param(x)); }
};

Segment<Vec2> SlideSegment(const Mesh& mesh, const Local& local, Id i) {
  const Vec2 a = Pos(mesh, local.bprev[i]);
  return {a, Pos(mesh, local.bnext[i]) - a};
}

Segment<Vec3> SlideSegment3(const Mesh& mesh, const Local& local, Id i) {
  const Vec3 a = Pos3(mesh, local.bprev[i]);
  return {a, Pos3(mesh, local.bnext[i]) - a};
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

// HEX8 Laplacian target of free node i, moved into the node's plane or onto its segment: at a regular node
// (8 hexes inside, 4 on a flat face, 2 on a straight edge) the mean of its edge neighbours, elsewhere the
// mean of the hexes' vertex centroids weighted by |volume| (from the centre Jacobian). scale2: mean squared
// length of the node's edges. Measured (min scaled Jacobian, edge mean everywhere / mixed / centroid
// everywhere): perturbed grid 0.996 / 0.996 / 0.998, extruded split triangles 0.695 / 0.700 / 0.662, faceted
// cylinder 0.987 / 0.990 / 0.991; the centroid is 3x slower on a 50^3 grid. On a face, all five neighbours
// beat the four in the face (0.998 vs 0.997 on a jittered box, 0.700 vs 0.698 extruded).
Vec3 HexLaplacianTarget(const Mesh& mesh, const Local& local, Id i, double* scale2) {
  const Vec3 x = Pos3(mesh, local.node2vert[i]);
  const Kind kind = local.kind[i];
  const Id nslots = local.node_off[i + 1] - local.node_off[i], nnbrs = local.nbr_off[i + 1] - local.nbr_off[i];
  Vec3 edges;
  double len2 = 0;
  for (Id k = local.nbr_off[i]; k < local.nbr_off[i + 1]; ++k) {
    const Vec3 p = Pos3(mesh, local.nbr[k]);
    edges = edges + p;
    len2 += Dot(p - x, p - x);
  }
  *scale2 = len2 / static_cast<double>(nnbrs);
  const bool regular = (kind == Kind::kInterior && nslots == 8 && nnbrs == 6) ||
                       (kind == Kind::kPlane && nslots == 4 && nnbrs == 5) ||
                       (kind == Kind::kSlide && nslots == 2 && nnbrs == 4);
  Vec3 target = (1.0 / static_cast<double>(nnbrs)) * edges;
  if (!regular) {
    Vec3 centroids;
    double weight = 0;
    for (Id s = local.node_off[i]; s < local.node_off[i + 1]; ++s) {
      const Id* cell = mesh.cell(local.cell2mesh[local.slot_cell[s]]);
      Vec3 p[8], sum;
      for (int k = 0; k < 8; ++k) {
        p[k] = Pos3(mesh, cell[k]);
        sum = sum + p[k];
      }
      const Vec3 xi = (p[1] - p[0]) + (p[2] - p[3]) + (p[5] - p[4]) + (p[6] - p[7]);
      const Vec3 eta = (p[3] - p[0]) + (p[2] - p[1]) + (p[7] - p[4]) + (p[6] - p[5]);
      const Vec3 zeta = (p[4] - p[0]) + (p[5] - p[1]) + (p[6] - p[2]) + (p[7] - p[3]);
      const double w = std::abs(Det(xi, eta, zeta));
      centroids = centroids + (0.125 * w) * sum;
      weight += w;
    }
    target = weight > 0 ? (1.0 / weight) * centroids : x;
  }
  switch (kind) {
    case Kind::kPlane: {
      Vec3 e1, e2;
      PlaneBasis(local.plane_n[i], &e1, &e2);
      return x + InPlane(target - x, e1, e2);
    }
    case Kind::kSlide:
      return SlideSegment3(mesh, local, i).Project(target);
    default:
      return target;
  }
}

// Every boundary face at HEX8 node i is still convex seen along its starting normal.
bool HexFacesOk(const Mesh& mesh, const Local& local, Id i) {
  const Vec3 x = Pos3(mesh, local.node2vert[i]);
  for (Id k = local.bface_off[i]; k < local.bface_off[i + 1]; ++k) {
    const BoundaryFace& f = local.bfaces[k];
    const Vec3 nx = Pos3(mesh, f.next), o = Pos3(mesh, f.opp), p = Pos3(mesh, f.prev);
    if (f.strict ? !FaceOk(x, nx, o, p, f.n) : !FaceCornersOk(x, nx, o, p, f.n)) return false;
  }
  return true;
}

// With a boundary model: the boundary facets at free node i stay within hausd of the input boundary.
bool ModelFacesOk(const Mesh& mesh, const Local& local, Id i) {
  if (!local.model || local.kind[i] == Kind::kInterior || local.kind[i] == Kind::kFixed ||
      local.model->IsFlat(local.cls[i])) {
    return true;
  }
  auto at = [&mesh](Id v) {
    const double* p = mesh.coords.data() + 3 * static_cast<int64_t>(v);
    return std::array<double, 3>{p[0], p[1], mesh.cell_type == CellType::kQuad4 ? 0.0 : p[2]};
  };
  const Id v = local.node2vert[i];
  if (mesh.cell_type == CellType::kQuad4) {
    const std::array<double, 3> a[2] = {at(local.bprev[i]), at(v)}, b[2] = {at(v), at(local.bnext[i])};
    return local.model->FacetDeviation(a, 2) <= 1 && local.model->FacetDeviation(b, 2) <= 1;
  }
  for (Id k = local.bface_off[i]; k < local.bface_off[i + 1]; ++k) {
    const BoundaryFace& f = local.bfaces[k];
    const std::array<double, 3> q[4] = {at(v), at(f.next), at(f.opp), at(f.prev)};
    if (local.model->FacetDeviation(q, 4) > 1) return false;
  }
  return true;
}

// What the Jacobi sweeps need of each cell type.
struct QuadGeometry {
  using Vec = Vec2;
  static Vec Get(const Mesh& mesh, Id v) { return Pos(mesh, v); }
  static void Put(Mesh* mesh, Id v, Vec x) { SetPos(mesh, v, x); }
  static Vec Target(const Mesh& mesh, const Local& local, Id i, double* scale2) {
    return LaplacianTarget(mesh, local, i, scale2);
  }
  static bool BoundaryOk(const Mesh& mesh, const Local& local, Id i) {
    if (local.kind[i] != Kind::kSlide) return true;
    const Vec2 a = Pos(mesh, local.bprev[i]), b = Pos(mesh, local.bnext[i]);
    const Vec2 x = Pos(mesh, local.node2vert[i]);
    // still strictly between (they may move too)
    return Dot(x - a, b - a) > 0 && Dot(b - x, b - a) > 0 && ModelFacesOk(mesh, local, i);
  }
};

struct HexGeometry {
  using Vec = Vec3;
  static Vec Get(const Mesh& mesh, Id v) { return Pos3(mesh, v); }
  static void Put(Mesh* mesh, Id v, Vec x) { SetPos3(mesh, v, x); }
  static Vec Target(const Mesh& mesh, const Local& local, Id i, double* scale2) {
    return HexLaplacianTarget(mesh, local, i, scale2);
  }
  static bool BoundaryOk(const Mesh& mesh, const Local& local, Id i) {
    if (local.kind[i] == Kind::kInterior) return true;
    if (local.kind[i] == Kind::kSlide) {
      const Vec3 a = Pos3(mesh, local.bprev[i]), b = Pos3(mesh, local.bnext[i]);
      const Vec3 x = Pos3(mesh, local.node2vert[i]);
      if (!(Dot(x - a, b - a) > 0 && Dot(b - x, b - a) > 0)) return false;
    }
    return HexFacesOk(mesh, local, i) && ModelFacesOk(mesh, local, i);
  }
};

// A slide or plane position of free node i put back onto the input boundary (no model: unchanged).
Vec2 OnModel(const Mesh& mesh, const Local& local, Id i, Vec2 x) {
  if (!local.model || local.kind[i] == Kind::kInterior) return x;
  const double* at = mesh.coords.data() + 3 * static_cast<int64_t>(local.node2vert[i]);
  const double p[3] = {x.x, x.y, at[2]};
  const std::array<double, 3> q = local.model->Project(local.cls[i], p);
  return {q[0], q[1]};
}
Vec3 OnModel(const Mesh&, const Local& local, Id i, Vec3 x) {
  if (!local.model || local.kind[i] == Kind::kInterior) return x;
  const double p[3] = {x.x, x.y, x.z};
  const std::array<double, 3> q = local.model->Project(local.cls[i], p);
  return {q[0], q[1], q[2]};
}

// Jacobi sweeps: every target comes from the previous sweep's positions; then the moves that would lower
// their node's minimum scaled Jacobian are undone, all at once and again until none is left, so the result
// does not depend on the node order. Returns the number of sweeps that moved something.
template <typename Geometry>
int RunLaplacian(Mesh* mesh, Local* local, int max_sweeps, int threads) {
  using Vec = typename Geometry::Vec;
  const Id nn = local->nnodes();
  const int nk = mesh->verts_per_cell();
  std::vector<Vec> old_pos(nn), target(nn);
  std::vector<uint8_t> moving(nn, 0);
  std::vector<double> sj_new = local->sj;
  std::vector<int> cell_stamp(local->ncells(), -1), node_stamp(nn, -1);
  int stamp = 0;
  std::vector<Id> movers, touched, work, failed;
  std::vector<uint8_t> wants(nn, 0), fails(nn, 0);
  // Every chunk reads only the previous sweep's positions and writes its own items: Jacobi, so the
  // same targets on any number of threads.
  const auto parallel = [threads](int64_t n, const auto& body) { ParallelFor(n, threads, body, 1024); };

  auto step_ok = [&](Id i) {
    // Strict: letting a step lower a good neighbourhood down to a floor (say 0.5) ends worse on grids.
    double old_min = std::numeric_limits<double>::infinity(), new_min = std::numeric_limits<double>::infinity();
    for (Id s = local->node_off[i]; s < local->node_off[i + 1]; ++s) {
      old_min = std::min(old_min, local->sj[local->slot_cell[s]]);
      new_min = std::min(new_min, sj_new[local->slot_cell[s]]);
    }
    if (new_min < old_min) return false;
    return Geometry::BoundaryOk(*mesh, *local, i);
  };

  int sweeps = 0;
  for (int sweep = 0; sweep < max_sweeps; ++sweep) {
    movers.clear();
    parallel(nn, [&](int64_t i) {
      wants[i] = 0;
      if (local->kind[i] == Kind::kFixed) return;
      double scale2 = 0;
      const Id node = static_cast<Id>(i);
      const Vec t = OnModel(*mesh, *local, node, Geometry::Target(*mesh, *local, node, &scale2));
      const Vec x = Geometry::Get(*mesh, local->node2vert[i]);
      if (Dot(t - x, t - x) <= kTinyMove * kTinyMove * scale2) return;
      old_pos[i] = x;
      target[i] = t;
      wants[i] = 1;
    });
    for (Id i = 0; i < nn; ++i) {
      if (wants[i]) movers.push_back(i);
    }
    if (movers.empty()) break;
    ++sweeps;
    for (Id i : movers) {
      Geometry::Put(mesh, local->node2vert[i], target[i]);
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
      }
    }
    parallel(static_cast<int64_t>(touched.size()),
             [&](int64_t t) { sj_new[touched[t]] = ScaledJacobian(*mesh, local->cell2mesh[touched[t]]); });
    work = movers;
    while (!work.empty()) {
      failed.clear();
      parallel(static_cast<int64_t>(work.size()), [&](int64_t w) { fails[w] = moving[work[w]] && !step_ok(work[w]); });
      for (size_t w = 0; w < work.size(); ++w) {
        if (fails[w]) failed.push_back(work[w]);
      }
      for (Id i : failed) {
        Geometry::Put(mesh, local->node2vert[i], old_pos[i]);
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
          for (int k = 0; k < nk; ++k) {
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

// Minimum-norm point of the convex hull of g (Wolfe's algorithm; at most four points carry it in 3D): the
// steepest ascent direction of min_k (f_k) over these gradients. Zero when the origin is in the hull.
class MinNormSolver {
 public:
  Vec3 Solve(const std::vector<Vec3>& g) {
    const int m = static_cast<int>(g.size());
    int first = 0;
    double scale2 = 0;
    for (int k = 0; k < m; ++k) {
      scale2 = std::max(scale2, Dot(g[k], g[k]));
      if (Dot(g[k], g[k]) < Dot(g[first], g[first])) first = k;
    }
    if (!(scale2 > 0)) return {};
    ns_ = 1;
    s_[0] = first;
    w_[0] = 1;
    Vec3 x = g[first];
    for (int major = 0; major < 4 * m + 8; ++major) {
      int j = 0;
      double lowest = std::numeric_limits<double>::infinity();
      for (int k = 0; k < m; ++k) {
        if (const double d = Dot(g[k], x); d < lowest) {
          lowest = d;
          j = k;
        }
      }
      // No gradient beyond the plane through x normal to x: x is the answer.
      if (Dot(x, x) - lowest <= 1e-12 * scale2 || ns_ == 4 || std::find(s_, s_ + ns_, j) != s_ + ns_) break;
      s_[ns_] = j;
      w_[ns_++] = 0;
      for (int minor = 0; minor < 8; ++minor) {
        double a[4];
        if (!AffineMinimum(g, a)) return x;  // degenerate corral: keep the last point
        bool interior = true;
        for (int k = 0; k < ns_; ++k) interior = interior && a[k] > 1e-14;
        if (interior) {
          std::copy(a, a + ns_, w_);
          break;
        }
        // Walk from w towards a until a weight vanishes; drop those points.
        double theta = 1;
        for (int k = 0; k < ns_; ++k) {
          if (a[k] <= 1e-14) theta = std::min(theta, w_[k] / (w_[k] - a[k]));
        }
        int kept = 0;
        for (int k = 0; k < ns_; ++k) {
          const double wk = theta * a[k] + (1 - theta) * w_[k];
          if (wk > 1e-14) {
            s_[kept] = s_[k];
            w_[kept++] = wk;
          }
        }
        ns_ = kept;
        if (ns_ == 0) return {};
      }
      x = Vec3{};
      double total = 0;
      for (int k = 0; k < ns_; ++k) total += w_[k];
      for (int k = 0; k < ns_; ++k) x = x + (w_[k] / total) * g[s_[k]];
    }
    return Dot(x, x) <= 1e-20 * scale2 ? Vec3{} : x;
  }

 private:
  // Weights a (summing to 1) of the minimum-norm point of the corral's affine hull. False if degenerate.
  bool AffineMinimum(const std::vector<Vec3>& g, double* a) const {
    const int n = ns_ - 1;
    a[0] = 1;
    if (n == 0) return true;
    const Vec3 p0 = g[s_[0]];
    Vec3 d[3];
    double m[3][4];
    for (int r = 0; r < n; ++r) d[r] = g[s_[r + 1]] - p0;
    double diag = 0;
    for (int r = 0; r < n; ++r) {
      for (int c = 0; c < n; ++c) m[r][c] = Dot(d[r], d[c]);
      m[r][n] = -Dot(d[r], p0);
      diag = std::max(diag, m[r][r]);
    }
    for (int c = 0; c < n; ++c) {  // Gaussian elimination, partial pivoting
      int piv = c;
      for (int r = c + 1; r < n; ++r) {
        if (std::abs(m[r][c]) > std::abs(m[piv][c])) piv = r;
      }
      if (!(std::abs(m[piv][c]) > 1e-12 * diag)) return false;
      for (int k = 0; k <= n; ++k) std::swap(m[c][k], m[piv][k]);
      for (int r = c + 1; r < n; ++r) {
        const double f = m[r][c] / m[c][c];
        for (int k = c; k <= n; ++k) m[r][k] -= f * m[c][k];
      }
    }
    for (int r = n - 1; r >= 0; --r) {
      double v = m[r][n];
      for (int k = r + 1; k < n; ++k) v -= m[r][k] * a[k + 1];
      a[r + 1] = v / m[r][r];
      a[0] -= a[r + 1];
    }
    return true;
  }

  int s_[4] = {}, ns_ = 0;
  double w_[4] = {};
};

// One free node with its cells frozen around it: the max-min objective over the corners that depend on it.

// Backtracking line search for a node problem (2D or 3D) from x along unit direction d, first step *h;
// doubles while that keeps improving. On success updates x, f and *h.
template <typename Problem, typename V>
bool LineSearchAlong(const Problem& p, V d, V* x, double* f, double* h) {
  const double h_min = 1e-7 * p.length();
  for (double t = *h; t >= h_min; t *= 0.25) {
    V y = p.Project(*x + t * d);
    double fy = p.Objective(y);
    if (!(fy > *f)) continue;
    for (int k = 0; k < 3; ++k) {
      const V z = p.Project(*x + 2 * t * d);
      const double fz = p.Objective(z);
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

bool IsZero(Vec2 d) { return d.x == 0 && d.y == 0; }
bool IsZero(Vec3 d) { return d.x == 0 && d.y == 0 && d.z == 0; }

// The search shared by the QUAD4 and HEX8 node problems (CRTP): Derived supplies Objective, Project,
// AscentDirection, length(), FirstGuess (the Laplacian point), PollDirections (at most kMaxPollDirs), and for
// SteepestOverActive the gradient restricted to the node's line or plane (Tangent) and the min-norm point of
// the active gradients (MinNorm).
template <typename Derived, typename V>
class NodeSearch {
 public:
  static constexpr int kMaxPollDirs = 14;

  bool LineSearch(V d, V* x, double* f, double* h) const { return LineSearchAlong(self(), d, x, f, h); }

  // Compass poll around x, for kinks the active set misjudged. Takes the best improving point.
  bool Poll(V* x, double* f, double* h) const {
    V dirs[kMaxPollDirs];
    const int ndirs = self().PollDirections(dirs);
    for (double t = *h; t >= 1e-4 * *h; t *= 0.1) {
      V best = *x;
      double fbest = *f;
      for (int k = 0; k < ndirs; ++k) {
        const V y = self().Project(*x + t * dirs[k]);
        const double fy = self().Objective(y);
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
  V Optimize(V x0, double* f_out) {
    Derived& d_self = static_cast<Derived&>(*this);
    V x = x0;
    double f = d_self.Objective(x0);
    const V guess = d_self.FirstGuess(x0);
    if (const double fl = d_self.Objective(guess); fl > f) {
      x = guess;
      f = fl;
    }
    double h = 0.05 * d_self.length();
    for (int it = 0; it < kMaxIters; ++it) {
      bool moved = false, stationary = false;
      for (const double active : {1e-6, 1e-2}) {
        const V d = d_self.AscentDirection(x, active);
        if (IsZero(d)) {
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

 protected:
  // The unit min-norm direction (or zero) of the gradients in grads_ whose values_ are within `active` of
  // the minimum, each restricted to the node's line or plane.
  V SteepestOverActive(double active) {
    Derived& d_self = static_cast<Derived&>(*this);
    const double vmin = *std::min_element(values_.begin(), values_.end());
    active_.clear();
    for (size_t k = 0; k < values_.size(); ++k) {
      if (values_[k] > vmin + active) continue;
      const V g = grads_[k];
      active_.push_back(d_self.Tangent(g));
    }
    const V d = d_self.MinNorm(active_);
    const double len = std::sqrt(Dot(d, d));
    return len > 0 ? (1.0 / len) * d : V{};
  }

  std::vector<double> values_;
  std::vector<V> grads_, active_;

 private:
  const Derived& self() const { return static_cast<const Derived&>(*this); }
};

class NodeProblem : public NodeSearch<NodeProblem, Vec2> {
 public:
  using Vec = Vec2;
  static Vec Get(const Mesh& mesh, Id v) { return Pos(mesh, v); }
  static void Put(Mesh* mesh, Id v, Vec x) { SetPos(mesh, v, x); }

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
    return SteepestOverActive(active);
  }

  Vec2 FirstGuess(Vec2 x0) const { return LaplacianPoint(x0); }
  Vec2 Tangent(Vec2 g) const { return slide_ ? Dot(g, dir_) * dir_ : g; }
  Vec2 MinNorm(const std::vector<Vec2>& g) const { return MinNormPoint(g); }

  // Both ways along the segment for a boundary node, else the eight compass directions.
  int PollDirections(Vec2* dirs) const {
    static constexpr double kDiag = 0.70710678118654752;
    static constexpr Vec2 kDirs[8] = {{1, 0},  {kDiag, kDiag},   {0, 1},  {-kDiag, kDiag},
                                      {-1, 0}, {-kDiag, -kDiag}, {0, -1}, {kDiag, -kDiag}};
    if (slide_) {
      dirs[0] = dir_;
      dirs[1] = -1.0 * dir_;
      return 2;
    }
    std::copy(kDirs, kDirs + 8, dirs);
    return 8;
  }

 private:
  struct PatchCell {
    Vec2 n, o, p;     // next, opposite and previous vertex of the node in one cell
    double lon, lop;  // |o - n|, |o - p|
  };
  std::vector<PatchCell> cells_;
  double scale2_ = 0;
  bool slide_ = false;
  Segment<Vec2> seg_;
  Vec2 dir_;
};

// One free HEX8 node with its hexes frozen around it: the max-min objective over the corner Jacobians that
// depend on it (its own corner and the three that use it in their frame, per hex) and each hex's centre
// Jacobian, as core::ScaledJacobian measures them.
class HexNodeProblem : public NodeSearch<HexNodeProblem, Vec3> {
 public:
  using Vec = Vec3;
  static Vec Get(const Mesh& mesh, Id v) { return Pos3(mesh, v); }
  static void Put(Mesh* mesh, Id v, Vec x) { SetPos3(mesh, v, x); }

  void Load(const Mesh& mesh, const Local& local, Id i) {
    terms_.clear();
    faces_.clear();
    kind_ = local.kind[i];
    x0_ = Pos3(mesh, local.node2vert[i]);
    double len2 = 0;
    int nedges = 0;
    for (Id s = local.node_off[i]; s < local.node_off[i + 1]; ++s) {
      const Id* cell = mesh.cell(local.cell2mesh[local.slot_cell[s]]);
      const int lv = local.slot_lv[s];
      Vec3 p[8];  // the node's own position left at 0: the terms are affine in it
      for (int k = 0; k < 8; ++k) {
        if (k != lv) p[k] = Pos3(mesh, cell[k]);
      }
      AddTerms(p, lv);
      // The edges away from the node do not depend on it: a fixed scale for the untangling measure.
      for (const auto& e : Hex8::kEdge2Verts) {
        if (e[0] == lv || e[1] == lv) continue;
        len2 += Dot(p[e[1]] - p[e[0]], p[e[1]] - p[e[0]]);
        ++nedges;
      }
    }
    scale2_ = nedges > 0 ? len2 / nedges : 0;
    const double inv3 = scale2_ > 0 ? 1.0 / (scale2_ * std::sqrt(scale2_)) : 0;
    for (Term& t : terms_) t.w *= inv3;
    for (Id k = local.bface_off[i]; k < local.bface_off[i + 1]; ++k) {
      const BoundaryFace& f = local.bfaces[k];
      faces_.push_back({Pos3(mesh, f.next), Pos3(mesh, f.opp), Pos3(mesh, f.prev), f.n});
    }
    if (kind_ == Kind::kPlane) PlaneBasis(local.plane_n[i], &e1_, &e2_);
    if (kind_ == Kind::kSlide) {
      seg_ = SlideSegment3(mesh, local, i);
      const double s0 = seg_.Param(x0_);
      seg_.lo = std::min(kSlideMin, s0);  // never force a node back into the band: only the search is bounded
      seg_.hi = std::max(kSlideMax, s0);
      const double len = std::sqrt(Dot(seg_.d, seg_.d));
      e1_ = (1.0 / len) * seg_.d;
    }
    double unused;
    laplacian_ = HexLaplacianTarget(mesh, local, i, &unused);
  }
  bool ok() const { return !terms_.empty() && scale2_ > 0; }
  double length() const { return std::sqrt(scale2_); }

  Vec3 Project(Vec3 x) const {
    switch (kind_) {
      case Kind::kPlane:
        return x0_ + InPlane(x - x0_, e1_, e2_);
      case Kind::kSlide:
        return seg_.Project(x);
      default:
        return x;
    }
  }

  // As for QUAD4: the minimum dependent scaled Jacobian in (0, 1] when every term is positive, else
  // -1 + min(determinant) / scale^3 <= -1. -inf when a boundary face at the node would fold.
  double Objective(Vec3 x) const {
    for (const Face& f : faces_) {
      if (!FaceCornersOk(x, f.next, f.opp, f.prev, f.n)) return -std::numeric_limits<double>::infinity();
    }
    double min_det = std::numeric_limits<double>::infinity(), min_sj = min_det;
    for (const Term& t : terms_) {
      const Vec3 u0 = t.u0[0] + t.s[0] * x, u1 = t.u0[1] + t.s[1] * x, u2 = t.u0[2] + t.s[2] * x;
      const double det = Det(u0, u1, u2);
      min_det = std::min(min_det, t.w * det);
      if (min_det > 0) min_sj = std::min(min_sj, det / std::sqrt(Dot(u0, u0) * Dot(u1, u1) * Dot(u2, u2)));
    }
    return min_det > 0 ? min_sj : -1.0 + min_det;
  }

  // Steepest ascent direction (unit, or zero) of the objective's regime at x, over the terms within
  // `active` of the minimum, restricted to the node's plane or line.
  Vec3 AscentDirection(Vec3 x, double active) {
    values_.clear();
    grads_.clear();
    bool tangled = false;
    for (const Term& t : terms_) {
      const Vec3 u0 = t.u0[0] + t.s[0] * x, u1 = t.u0[1] + t.s[1] * x, u2 = t.u0[2] + t.s[2] * x;
      const double det = Det(u0, u1, u2);
      tangled = tangled || !(t.w * det > 0);
      const Vec3 gdet = t.s[0] * Cross(u1, u2) + t.s[1] * Cross(u2, u0) + t.s[2] * Cross(u0, u1);
      const double l0 = Dot(u0, u0), l1 = Dot(u1, u1), l2 = Dot(u2, u2), len = std::sqrt(l0 * l1 * l2);
      const double f = len > 0 ? det / len : 0;
      values_.push_back(f);
      // d(det / (|u0| |u1| |u2|)) = d(det) / len - f sum_k s_k u_k / |u_k|^2
      grads_.push_back(len > 0 ? (1.0 / len) * gdet - f * ((t.s[0] / l0) * u0 + (t.s[1] / l1) * u1 + (t.s[2] / l2) * u2)
                               : Vec3{});
      unnormalised_.push_back(t.w * det);
      ugrads_.push_back(t.w * gdet);
    }
    if (tangled) {
      values_.swap(unnormalised_);
      grads_.swap(ugrads_);
    }
    unnormalised_.clear();
    ugrads_.clear();
    return SteepestOverActive(active);
  }

  Vec3 FirstGuess(Vec3) const { return laplacian_; }
  Vec3 Tangent(Vec3 g) const {
    return kind_ == Kind::kPlane ? InPlane(g, e1_, e2_) : kind_ == Kind::kSlide ? Dot(g, e1_) * e1_ : g;
  }
  Vec3 MinNorm(const std::vector<Vec3>& g) { return solver_.Solve(g); }

  // Axes and cube diagonals; in-plane axes and diagonals; both ways along a line.
  int PollDirections(Vec3* dirs) const {
    static constexpr double kD2 = 0.70710678118654752, kD3 = 0.57735026918962576;
    int ndirs = 0;
    if (kind_ == Kind::kSlide) {
      dirs[ndirs++] = e1_;
      dirs[ndirs++] = -1.0 * e1_;
    } else if (kind_ == Kind::kPlane) {
      for (const double a : {1.0, -1.0}) {
        dirs[ndirs++] = a * e1_;
        dirs[ndirs++] = a * e2_;
        dirs[ndirs++] = (a * kD2) * e1_ + kD2 * e2_;
        dirs[ndirs++] = (a * kD2) * e1_ - kD2 * e2_;
      }
    } else {
      for (const double a : {1.0, -1.0}) {
        dirs[ndirs++] = {a, 0, 0};
        dirs[ndirs++] = {0, a, 0};
        dirs[ndirs++] = {0, 0, a};
        for (const double b : {1.0, -1.0}) {
          for (const double c : {1.0, -1.0}) dirs[ndirs++] = {a * kD3, b * kD3, c * kD3};
        }
      }
    }
    return ndirs;
  }

 private:
  // det[u0 + s0 x, u1 + s1 x, u2 + s2 x] for the node at x, s_k in {-1, 0, 1}; w: the untangling weight.
  struct Term {
    Vec3 u0[3];
    double s[3];
    double w;
  };
  struct Face {
    Vec3 next, opp, prev, n;
  };

  // The terms of one hex, p[lv] == 0.
  void AddTerms(const Vec3* p, int lv) {
    const auto& own = Hex8::kCorner2Verts[lv];
    terms_.push_back({{p[own[0]], p[own[1]], p[own[2]]}, {-1, -1, -1}, 1.0});
    for (const int8_t a : own) {
      Term t{};
      t.w = 1.0;
      for (int j = 0; j < 3; ++j) {
        const int q = Hex8::kCorner2Verts[a][j];
        t.u0[j] = q == lv ? -1.0 * p[a] : p[q] - p[a];
        t.s[j] = q == lv ? 1 : 0;
      }
      terms_.push_back(t);
    }
    // Verdict's principal axes; the node enters each with the sign of its side. Weighted 1/64 when
    // untangling: each axis sums four edges.
    static constexpr double kXi[8] = {-1, 1, 1, -1, -1, 1, 1, -1}, kEta[8] = {-1, -1, 1, 1, -1, -1, 1, 1},
                            kZeta[8] = {-1, -1, -1, -1, 1, 1, 1, 1};
    const Vec3 xi = (p[1] - p[0]) + (p[2] - p[3]) + (p[5] - p[4]) + (p[6] - p[7]);
    const Vec3 eta = (p[3] - p[0]) + (p[2] - p[1]) + (p[7] - p[4]) + (p[6] - p[5]);
    const Vec3 zeta = (p[4] - p[0]) + (p[5] - p[1]) + (p[6] - p[2]) + (p[7] - p[3]);
    terms_.push_back({{xi, eta, zeta}, {kXi[lv], kEta[lv], kZeta[lv]}, 1.0 / 64});
  }

  std::vector<Term> terms_;
  std::vector<Face> faces_;
  Kind kind_ = Kind::kFixed;
  Vec3 x0_, e1_, e2_, laplacian_;  // e1_: the line's unit direction for kSlide
  Segment<Vec3> seg_;
  double scale2_ = 0;
  MinNormSolver solver_;
  std::vector<double> unnormalised_;
  std::vector<Vec3> ugrads_;
};

// Gauss-Seidel max-min sweeps in node order over the free nodes of poor cells. A node is revisited only
// after something around it moved. Returns the sweeps run.
template <typename Problem>
int RunOptimizer(Mesh* mesh, Local* local, const SmoothOptions& options, int64_t* moves) {
  using Vec = typename Problem::Vec;
  const Id nn = local->nnodes();
  const int nk = mesh->verts_per_cell();
  std::vector<uint8_t> stale(nn, 1);
  std::vector<double> new_sj;
  Problem problem;
  int sweeps = 0;
  for (int sweep = 0; sweep < options.optimize_sweeps; ++sweep) {
    if (options.should_stop && options.should_stop()) break;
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
      const Vec x0 = Problem::Get(*mesh, v);
      const double f0 = problem.Objective(x0);
      double f = f0;
      const Vec x = OnModel(*mesh, *local, i, problem.Optimize(x0, &f));
      if (!(f > f0 + kMinGain)) continue;
      if (local->model && local->kind[i] != Kind::kInterior && !(problem.Objective(x) > f0 + kMinGain)) continue;
      // Judge the move by the library's own measure before keeping it.
      Problem::Put(mesh, v, x);
      new_sj.clear();
      double new_min = std::numeric_limits<double>::infinity();
      for (Id s = local->node_off[i]; s < local->node_off[i + 1]; ++s) {
        new_sj.push_back(ScaledJacobian(*mesh, local->cell2mesh[local->slot_cell[s]]));
        new_min = std::min(new_min, new_sj.back());
      }
      if ((old_min > 0 && new_min < old_min) || !ModelFacesOk(*mesh, *local, i)) {
        Problem::Put(mesh, v, x0);
        continue;
      }
      for (Id s = local->node_off[i]; s < local->node_off[i + 1]; ++s) {
        const Id c = local->slot_cell[s];
        local->sj[c] = new_sj[s - local->node_off[i]];
        const Id* cell = mesh->cell(local->cell2mesh[c]);
        for (int k = 0; k < nk; ++k) {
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
  const int threads = ResolveThreads(options.threads);
  if (!BuildLocal(*mesh, vert_is_free, options.boundary, threads, &local)) return stats;
  stats.min_before = local.MinQuality();
  if (mesh->cell_type == CellType::kQuad4) {
    stats.laplacian_sweeps = RunLaplacian<QuadGeometry>(mesh, &local, options.laplacian_sweeps, threads);
    stats.optimize_sweeps = RunOptimizer<NodeProblem>(mesh, &local, options, &stats.moves);
  } else {
    stats.laplacian_sweeps = RunLaplacian<HexGeometry>(mesh, &local, options.laplacian_sweeps, threads);
    stats.optimize_sweeps = RunOptimizer<HexNodeProblem>(mesh, &local, options, &stats.moves);
  }
  stats.min_after = local.MinQuality();  // exact: every move updated its cells with ScaledJacobian
  return stats;
}

}  // namespace meshadapt::core
