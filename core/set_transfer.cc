// SPDX-License-Identifier: Apache-2.0
#include "core/set_transfer.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>

#include "absl/container/flat_hash_map.h"
#include "absl/strings/str_cat.h"
#include "core/adjacency.h"

namespace meshadapt::core {
namespace {

using Point = std::array<double, 3>;

Point At(const Mesh& mesh, Id v) {
  const double* p = mesh.coords.data() + 3 * static_cast<int64_t>(v);
  return {p[0], p[1], p[2]};
}

Point Sub(const Point& a, const Point& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
double Dot(const Point& a, const Point& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
Point Cross(const Point& a, const Point& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
double Norm(const Point& a) { return std::sqrt(Dot(a, a)); }

double SegmentDistance(const Point& p, const Point& a, const Point& b) {
  const Point ab = Sub(b, a), ap = Sub(p, a);
  const double len2 = Dot(ab, ab);
  const double t = len2 > 0 ? std::clamp(Dot(ap, ab) / len2, 0.0, 1.0) : 0.0;
  return Norm(Sub(ap, {t * ab[0], t * ab[1], t * ab[2]}));
}

// Distance from p to triangle abc (Ericson's closest-point regions reduced to: inside the prism, or the
// nearest edge).
double TriangleDistance(const Point& p, const Point& a, const Point& b, const Point& c) {
  const Point n = Cross(Sub(b, a), Sub(c, a));
  const double nn = Norm(n);
  const double edges = std::min({SegmentDistance(p, a, b), SegmentDistance(p, b, c), SegmentDistance(p, c, a)});
  if (nn == 0) return edges;
  const Point ap = Sub(p, a);
  const bool inside = Dot(Cross(Sub(b, a), Sub(p, a)), n) >= 0 && Dot(Cross(Sub(c, b), Sub(p, b)), n) >= 0 &&
                      Dot(Cross(Sub(a, c), Sub(p, c)), n) >= 0;
  return inside ? std::abs(Dot(ap, n)) / nn : edges;
}

struct InputFacet {
  std::array<Point, 4> p;
  int n = 2;
  double tol = 0;
  std::vector<int> sets;  // side-set indices
};

bool Contains(const InputFacet& f, const Point& q) {
  if (f.n == 2) return SegmentDistance(q, f.p[0], f.p[1]) <= f.tol;
  // Either diagonal split of a (possibly warped) quad.
  return TriangleDistance(q, f.p[0], f.p[1], f.p[2]) <= f.tol || TriangleDistance(q, f.p[0], f.p[2], f.p[3]) <= f.tol ||
         TriangleDistance(q, f.p[0], f.p[1], f.p[3]) <= f.tol || TriangleDistance(q, f.p[1], f.p[2], f.p[3]) <= f.tol;
}

}  // namespace

// A uniform bucket grid over the set facets (cell size: the largest facet extent).
class SetGeometry::Index {
 public:
  explicit Index(std::vector<InputFacet> facets) : facets_(std::move(facets)) {
    for (const InputFacet& f : facets_) {
      for (int i = 0; i < f.n; ++i) {
        for (int j = 0; j < 3; ++j) h_ = std::max(h_, std::abs(f.p[i][j] - f.p[0][j]) + 2 * f.tol);
      }
    }
    if (h_ <= 0) h_ = 1;
    for (int k = 0; k < static_cast<int>(facets_.size()); ++k) {
      const InputFacet& f = facets_[k];
      std::array<int64_t, 3> lo, hi;
      for (int j = 0; j < 3; ++j) {
        double a = f.p[0][j], b = f.p[0][j];
        for (int i = 1; i < f.n; ++i) {
          a = std::min(a, f.p[i][j]);
          b = std::max(b, f.p[i][j]);
        }
        lo[j] = Cell(a - f.tol);
        hi[j] = Cell(b + f.tol);
      }
      for (int64_t x = lo[0]; x <= hi[0]; ++x) {
        for (int64_t y = lo[1]; y <= hi[1]; ++y) {
          for (int64_t z = lo[2]; z <= hi[2]; ++z) buckets_[{x, y, z}].push_back(k);
        }
      }
    }
  }

  // Side-set indices of the facets containing q, sorted and distinct.
  std::vector<int> SetsAt(const Point& q) const {
    std::vector<int> out;
    const auto it = buckets_.find({Cell(q[0]), Cell(q[1]), Cell(q[2])});
    if (it == buckets_.end()) return out;
    for (int k : it->second) {
      if (Contains(facets_[k], q)) out.insert(out.end(), facets_[k].sets.begin(), facets_[k].sets.end());
    }
    std::sort(out.begin(), out.end());
    out.erase(std::unique(out.begin(), out.end()), out.end());
    return out;
  }

 private:
  int64_t Cell(double x) const { return static_cast<int64_t>(std::floor(x / h_)); }

  std::vector<InputFacet> facets_;
  double h_ = 0;
  absl::flat_hash_map<std::array<int64_t, 3>, std::vector<int>> buckets_;
};

SetGeometry::SetGeometry(const Mesh& mesh, const MeshSets& sets) {
  const int nf = FacetsPerCell(mesh.cell_type);
  const int nfv = VertsPerFacet(mesh.cell_type);
  // One entry per facet, with every set it is in.
  std::vector<std::pair<int64_t, int>> members;
  for (int s = 0; s < static_cast<int>(sets.side_sets.size()); ++s) {
    const SideSet& set = sets.side_sets[s];
    for (Id k = 0; k < set.size(); ++k) members.push_back({static_cast<int64_t>(set.cells[k]) * nf + set.local_facets[k], s});
  }
  std::sort(members.begin(), members.end());
  std::vector<InputFacet> facets;
  Id fv[4];
  for (size_t i = 0; i < members.size();) {
    InputFacet in;
    in.n = nfv;
    FacetVerts(mesh, static_cast<Id>(members[i].first), fv);
    double size = 0;
    for (int j = 0; j < nfv; ++j) in.p[j] = At(mesh, fv[j]);
    for (int j = 0; j < nfv; ++j) size = std::max(size, Norm(Sub(in.p[j], in.p[(j + 1) % nfv])));
    in.tol = 1e-6 * size;
    const int64_t f = members[i].first;
    for (; i < members.size() && members[i].first == f; ++i) in.sets.push_back(members[i].second);
    facets.push_back(std::move(in));
  }
  index_ = std::make_shared<const Index>(std::move(facets));
}

std::vector<int> SetGeometry::SetsAt(const std::array<double, 3>& q) const { return index_->SetsAt(q); }

namespace {

std::string SetLabel(absl::string_view kind, int32_t id, const std::string& name) {
  return name.empty() ? absl::StrCat(kind, " ", id) : absl::StrCat(kind, " ", id, " (", name, ")");
}

}  // namespace

PassSets CarrySetsThroughPass(const Mesh& work, const MeshSets& sets, const Submesh& sub, const PassResult& pass,
                              const SetGeometry& geometry) {
  PassSets out;
  out.sets.block_names = sets.block_names;
  const int nf = FacetsPerCell(work.cell_type);
  const int nfv = VertsPerFacet(work.cell_type);
  const Mesh& res = pass.mesh;
  std::vector<Id> full2sub_cell(work.ncells(), kNone);
  for (Id c = 0; c < sub.mesh.ncells(); ++c) full2sub_cell[sub.sub2full_cell[c]] = c;
  std::vector<Id> outside_rank(work.ncells(), kNone);
  Id noutside = 0;
  for (Id c = 0; c < work.ncells(); ++c) {
    if (full2sub_cell[c] == kNone) outside_rank[c] = noutside++;
  }

  // Which sets each facet of a submesh cell is in: (submesh facet, side-set index), sorted.
  std::vector<std::pair<Id, int>> sub_membership;
  for (int s = 0; s < static_cast<int>(sets.side_sets.size()); ++s) {
    const SideSet& set = sets.side_sets[s];
    for (Id k = 0; k < set.size(); ++k) {
      const Id sc = full2sub_cell[set.cells[k]];
      if (sc != kNone) sub_membership.push_back({sc * nf + set.local_facets[k], s});
    }
  }
  std::sort(sub_membership.begin(), sub_membership.end());

  // Output boundary facets; exact images of input boundary facets take their sets.
  const std::vector<Id> res_f2o = BuildFacetAdjacency(res).value();
  absl::flat_hash_map<FacetKey, Id> res_boundary;
  Id fv[4];
  for (Id f = 0; f < static_cast<Id>(res_f2o.size()); ++f) {
    if (res_f2o[f] != kNone) continue;
    FacetVerts(res, f, fv);
    res_boundary.emplace(SortedKey(fv, nfv), f);
  }
  std::vector<uint8_t> res_matched(res_f2o.size(), 0);
  std::vector<std::pair<Id, int>> res_membership;
  const std::vector<Id> sub_f2o = BuildFacetAdjacency(sub.mesh).value();
  auto members = [&sub_membership](Id f) {
    auto lo = std::lower_bound(sub_membership.begin(), sub_membership.end(), std::make_pair(f, -1));
    auto hi = lo;
    while (hi != sub_membership.end() && hi->first == f) ++hi;
    return std::make_pair(lo, hi);
  };
  for (Id f = 0; f < static_cast<Id>(sub_f2o.size()); ++f) {
    if (sub_f2o[f] != kNone) continue;
    const auto [lo, hi] = members(f);
    FacetVerts(sub.mesh, f, fv);
    Id image[4];
    bool ok = true;
    for (int i = 0; i < nfv && ok; ++i) {
      image[i] = pass.input2output[fv[i]];
      ok = image[i] != kNone;
      for (int j = 0; j < i && ok; ++j) ok = image[j] != image[i];
    }
    if (!ok) continue;
    const auto it = res_boundary.find(SortedKey(image, nfv));
    if (it == res_boundary.end()) continue;
    res_matched[it->second] = 1;
    for (auto m = lo; m != hi; ++m) res_membership.push_back({it->second, m->second});
  }
  {
    for (Id f = 0; f < static_cast<Id>(res_f2o.size()); ++f) {
      if (res_f2o[f] != kNone || res_matched[f]) continue;
      FacetVerts(res, f, fv);
      std::array<Point, 4> p;
      for (int i = 0; i < nfv; ++i) p[i] = At(res, fv[i]);
      std::vector<Point> samples;
      if (nfv == 2) {
        for (double t : {0.25, 0.75}) {
          samples.push_back({p[0][0] + t * (p[1][0] - p[0][0]), p[0][1] + t * (p[1][1] - p[0][1]),
                             p[0][2] + t * (p[1][2] - p[0][2])});
        }
      } else {
        for (const auto& [u, v] : {std::pair{0.25, 0.25}, {0.75, 0.25}, {0.75, 0.75}, {0.25, 0.75}}) {
          Point q{};
          const double w[4] = {(1 - u) * (1 - v), u * (1 - v), u * v, (1 - u) * v};
          for (int i = 0; i < 4; ++i) {
            for (int j = 0; j < 3; ++j) q[j] += w[i] * p[i][j];
          }
          samples.push_back(q);
        }
      }
      std::map<int, int> hits;
      for (const Point& q : samples) {
        for (int s : geometry.SetsAt(q)) ++hits[s];
      }
      for (const auto& [s, n] : hits) {
        if (2 * n >= static_cast<int>(samples.size())) res_membership.push_back({f, s});
      }
    }
  }

  // Side sets of the stitched mesh: cells outside the submesh come first (in order), then the pass's cells.
  out.sets.side_sets.resize(sets.side_sets.size());
  for (size_t s = 0; s < sets.side_sets.size(); ++s) {
    const SideSet& in = sets.side_sets[s];
    SideSet& o = out.sets.side_sets[s];
    o.id = in.id;
    o.name = in.name;
    for (Id k = 0; k < in.size(); ++k) {
      const Id r = outside_rank[in.cells[k]];
      if (r == kNone) continue;
      o.cells.push_back(r);
      o.local_facets.push_back(in.local_facets[k]);
    }
  }
  for (const auto& [f, s] : res_membership) {
    out.sets.side_sets[s].cells.push_back(noutside + f / nf);
    out.sets.side_sets[s].local_facets.push_back(static_cast<int8_t>(f % nf));
  }

  // Node sets: survivors outside the submesh (and cut nodes) keep their node; the others follow the pass.
  std::vector<Id> full2sub_vert(work.nverts(), kNone);
  for (Id v = 0; v < sub.mesh.nverts(); ++v) full2sub_vert[sub.sub2full_vert[v]] = v;
  out.sets.node_sets.resize(sets.node_sets.size());
  out.node_full.resize(sets.node_sets.size());
  out.node_result.resize(sets.node_sets.size());
  for (size_t s = 0; s < sets.node_sets.size(); ++s) {
    const NodeSet& in = sets.node_sets[s];
    out.sets.node_sets[s].id = in.id;
    out.sets.node_sets[s].name = in.name;
    for (Id v : in.nodes) {
      const Id sv = full2sub_vert[v];
      if (sv == kNone || sub.vert_is_cut[sv]) {
        out.node_full[s].push_back(v);
      } else if (const Id r = pass.input2output[sv]; r != kNone) {
        out.node_result[s].push_back(r);
      }
    }
  }

  // A set the pass would empty: say which, and which output nodes its loss is next to.
  for (size_t s = 0; s < sets.side_sets.size(); ++s) {
    if (sets.side_sets[s].size() == 0 || out.sets.side_sets[s].size() > 0) continue;
    out.emptied.push_back(SetLabel("side set", sets.side_sets[s].id, sets.side_sets[s].name));
    for (const auto& [f, set] : sub_membership) {
      if (set != static_cast<int>(s)) continue;
      FacetVerts(sub.mesh, f, fv);
      for (int i = 0; i < nfv; ++i) {
        if (pass.input2output[fv[i]] != kNone) out.emptied_nodes.push_back(pass.input2output[fv[i]]);
      }
    }
  }
  for (size_t s = 0; s < sets.node_sets.size(); ++s) {
    if (sets.node_sets[s].size() == 0 || !out.node_full[s].empty() || !out.node_result[s].empty()) continue;
    out.emptied.push_back(SetLabel("node set", sets.node_sets[s].id, sets.node_sets[s].name));
  }
  return out;
}

std::vector<uint8_t> SetBoundaryNodes(const Mesh& mesh, const MeshSets& sets) {
  std::vector<uint8_t> out(mesh.nverts(), 0);
  if (sets.side_sets.empty()) return out;
  const std::vector<Id> facet2opp = BuildFacetAdjacency(mesh).value();
  const int nf = FacetsPerCell(mesh.cell_type);
  const int nfv = VertsPerFacet(mesh.cell_type);
  // Each facet's sets as a hash of their indices (0: none); a node where two of its boundary facets
  // differ ends a set.
  absl::flat_hash_map<int64_t, uint64_t> signature;
  for (size_t s = 0; s < sets.side_sets.size(); ++s) {
    const SideSet& set = sets.side_sets[s];
    for (Id k = 0; k < set.size(); ++k) {
      uint64_t& h = signature[static_cast<int64_t>(set.cells[k]) * nf + set.local_facets[k]];
      h = h * 0x9E3779B97F4A7C15ull + s + 1;
    }
  }
  std::vector<uint64_t> node_sig(mesh.nverts(), 0);
  std::vector<uint8_t> seen(mesh.nverts(), 0);
  Id fv[4];
  for (Id f = 0; f < static_cast<Id>(facet2opp.size()); ++f) {
    if (facet2opp[f] != kNone) continue;
    const auto it = signature.find(f);
    const uint64_t sig = it == signature.end() ? 0 : it->second;
    FacetVerts(mesh, f, fv);
    for (int i = 0; i < nfv; ++i) {
      if (seen[fv[i]] && node_sig[fv[i]] != sig) out[fv[i]] = 1;
      seen[fv[i]] = 1;
      node_sig[fv[i]] = sig;
    }
  }
  return out;
}

MeshSets FinishPassSets(PassSets carried, const std::vector<Id>& full2out, const std::vector<Id>& result2out) {
  MeshSets sets = std::move(carried.sets);
  for (size_t s = 0; s < sets.node_sets.size(); ++s) {
    std::vector<Id>& nodes = sets.node_sets[s].nodes;
    for (Id v : carried.node_full[s]) {
      if (full2out[v] != kNone) nodes.push_back(full2out[v]);
    }
    for (Id r : carried.node_result[s]) nodes.push_back(result2out[r]);
  }
  NormalizeSets(&sets);
  return sets;
}

void ReportSetCounts(const Mesh& in, const MeshSets& in_sets, const Mesh& out, const MeshSets& out_sets,
                     CoarsenDiagnostics* diag) {
  const std::map<int32_t, int64_t> before = CountBlocks(in), after = CountBlocks(out);
  for (const auto& [id, n] : before) {
    const auto name = in_sets.block_names.find(id);
    const auto left = after.find(id);
    diag->blocks.push_back({id, name == in_sets.block_names.end() ? "" : name->second, n,
                            left == after.end() ? 0 : left->second});
  }
  for (size_t s = 0; s < out_sets.side_sets.size(); ++s) {
    diag->side_sets.push_back({out_sets.side_sets[s].id, out_sets.side_sets[s].name, in_sets.side_sets[s].size(),
                               out_sets.side_sets[s].size()});
  }
  for (size_t s = 0; s < out_sets.node_sets.size(); ++s) {
    diag->node_sets.push_back({out_sets.node_sets[s].id, out_sets.node_sets[s].name, in_sets.node_sets[s].size(),
                               out_sets.node_sets[s].size()});
  }
}

}  // namespace meshadapt::core
