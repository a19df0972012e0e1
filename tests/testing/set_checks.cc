// SPDX-License-Identifier: Apache-2.0
#include "tests/testing/set_checks.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "core/adjacency.h"

namespace meshadapt::testing {
namespace {

using core::Id;
using core::Mesh;
using Point = std::array<double, 3>;

Point FacetCentroid(const Mesh& mesh, Id cell, int lf) {
  Id fv[4];
  core::FacetVerts(mesh, cell * core::FacetsPerCell(mesh.cell_type) + lf, fv);
  const int n = core::VertsPerFacet(mesh.cell_type);
  Point c{0, 0, 0};
  for (int i = 0; i < n; ++i) {
    for (int k = 0; k < 3; ++k) c[k] += mesh.coords[3 * static_cast<int64_t>(fv[i]) + k] / n;
  }
  return c;
}

// Whether q lies on facet (cell, lf) of `mesh` (closed, within tol): a segment, or a planar quad split in
// two triangles (the test meshes' boundaries are planar).
bool OnFacet(const Mesh& mesh, Id cell, int lf, const Point& q, double tol) {
  Id fv[4];
  core::FacetVerts(mesh, cell * core::FacetsPerCell(mesh.cell_type) + lf, fv);
  auto p = [&](int i) {
    const double* x = &mesh.coords[3 * static_cast<int64_t>(fv[i])];
    return Point{x[0], x[1], x[2]};
  };
  auto sub = [](const Point& a, const Point& b) { return Point{a[0] - b[0], a[1] - b[1], a[2] - b[2]}; };
  auto dot = [](const Point& a, const Point& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; };
  auto cross = [](const Point& a, const Point& b) {
    return Point{a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
  };
  if (mesh.cell_type == core::CellType::kQuad4) {
    const Point a = p(0), ab = sub(p(1), a), aq = sub(q, a);
    const double t = std::clamp(dot(aq, ab) / dot(ab, ab), 0.0, 1.0);
    const Point d = {aq[0] - t * ab[0], aq[1] - t * ab[1], aq[2] - t * ab[2]};
    return std::sqrt(dot(d, d)) <= tol;
  }
  for (const auto& tri : {std::array<int, 3>{0, 1, 2}, std::array<int, 3>{0, 2, 3}}) {
    const Point a = p(tri[0]), b = p(tri[1]), c = p(tri[2]);
    const Point n = cross(sub(b, a), sub(c, a));
    const double nn = std::sqrt(dot(n, n));
    if (nn == 0 || std::abs(dot(sub(q, a), n)) / nn > tol) continue;
    const double s = nn * tol;
    if (dot(cross(sub(b, a), sub(q, a)), n) >= -s && dot(cross(sub(c, b), sub(q, b)), n) >= -s &&
        dot(cross(sub(a, c), sub(q, c)), n) >= -s) {
      return true;
    }
  }
  return false;
}

// Points spread over facet (cell, lf): bilinear (u, v) in {1/4, 1/2, 3/4}^2 (quads: t in {1/4, 1/2, 3/4}).
std::vector<Point> FacetSamples(const Mesh& mesh, Id cell, int lf) {
  Id fv[4];
  core::FacetVerts(mesh, cell * core::FacetsPerCell(mesh.cell_type) + lf, fv);
  auto p = [&](int i, int k) { return mesh.coords[3 * static_cast<int64_t>(fv[i]) + k]; };
  std::vector<Point> out;
  for (double u : {0.25, 0.5, 0.75}) {
    if (mesh.cell_type == core::CellType::kQuad4) {
      out.push_back({(1 - u) * p(0, 0) + u * p(1, 0), (1 - u) * p(0, 1) + u * p(1, 1), (1 - u) * p(0, 2) + u * p(1, 2)});
      continue;
    }
    for (double v : {0.25, 0.5, 0.75}) {
      Point q;
      for (int k = 0; k < 3; ++k) {
        q[k] = (1 - u) * (1 - v) * p(0, k) + u * (1 - v) * p(1, k) + u * v * p(2, k) + (1 - u) * v * p(3, k);
      }
      out.push_back(q);
    }
  }
  return out;
}

}  // namespace

core::SideSet SideSetWhere(const Mesh& mesh, int32_t id, const std::string& name, const PointPredicate& where) {
  core::SideSet set;
  set.id = id;
  set.name = name;
  const std::vector<Id> facet2opp = core::BuildFacetAdjacency(mesh).value();
  const int nf = core::FacetsPerCell(mesh.cell_type);
  for (Id f = 0; f < static_cast<Id>(facet2opp.size()); ++f) {
    if (facet2opp[f] != core::kNone || !where(FacetCentroid(mesh, f / nf, f % nf))) continue;
    set.cells.push_back(f / nf);
    set.local_facets.push_back(static_cast<int8_t>(f % nf));
  }
  return set;
}

core::NodeSet NodeSetWhere(const Mesh& mesh, int32_t id, const std::string& name, const PointPredicate& where) {
  core::NodeSet set;
  set.id = id;
  set.name = name;
  for (Id v = 0; v < mesh.nverts(); ++v) {
    const double* x = &mesh.coords[3 * static_cast<int64_t>(v)];
    if (where({x[0], x[1], x[2]})) set.nodes.push_back(v);
  }
  return set;
}

::testing::AssertionResult MeetsSetGuarantees(const Mesh& in, const core::MeshSets& in_sets,
                                              const core::CoarsenResult& r) {
  const Mesh& out = r.mesh;
  const core::MeshSets& sets = r.sets;
  if (const absl::Status s = core::ValidateSets(out, sets); !s.ok()) {
    return ::testing::AssertionFailure() << "output sets invalid: " << s.message();
  }
  if (sets.side_sets.size() != in_sets.side_sets.size() || sets.node_sets.size() != in_sets.node_sets.size()) {
    return ::testing::AssertionFailure() << "set count changed";
  }
  if (sets.block_names != in_sets.block_names) return ::testing::AssertionFailure() << "block names changed";
  for (size_t s = 0; s < sets.side_sets.size(); ++s) {
    const core::SideSet& a = in_sets.side_sets[s];
    const core::SideSet& b = sets.side_sets[s];
    if (a.id != b.id || a.name != b.name) return ::testing::AssertionFailure() << "side set " << s << " renamed";
    if (a.size() > 0 && b.size() == 0) return ::testing::AssertionFailure() << "side set " << a.id << " emptied";
    double tol = 0;
    for (double x : in.coords) tol = std::max(tol, std::abs(x));
    tol = 1e-9 * (1 + tol);
    for (Id k = 0; k < b.size(); ++k) {
      const Point c = FacetCentroid(out, b.cells[k], b.local_facets[k]);
      bool on = false;
      for (const Point& q : FacetSamples(out, b.cells[k], b.local_facets[k])) {
        for (Id j = 0; j < a.size() && !on; ++j) on = OnFacet(in, a.cells[j], a.local_facets[j], q, tol);
      }
      if (!on) {
        return ::testing::AssertionFailure() << "side set " << a.id << ": output facet " << int{b.local_facets[k]}
                                             << " of cell " << b.cells[k] << " (centroid " << c[0] << " " << c[1]
                                             << " " << c[2] << ") lies on no input facet of the set";
      }
    }
  }
  for (size_t s = 0; s < sets.node_sets.size(); ++s) {
    const core::NodeSet& a = in_sets.node_sets[s];
    const core::NodeSet& b = sets.node_sets[s];
    if (a.id != b.id || a.name != b.name) return ::testing::AssertionFailure() << "node set " << s << " renamed";
    if (a.size() > 0 && b.size() == 0) return ::testing::AssertionFailure() << "node set " << a.id << " emptied";
    std::vector<Id> images;
    for (Id v : a.nodes) {
      if (r.old_verts2new_verts[v] != core::kNone) images.push_back(r.old_verts2new_verts[v]);
    }
    std::sort(images.begin(), images.end());
    images.erase(std::unique(images.begin(), images.end()), images.end());
    if (images != b.nodes) {
      return ::testing::AssertionFailure() << "node set " << a.id << ": " << b.size()
                                           << " nodes, but the input's surviving nodes map to " << images.size();
    }
  }
  const std::map<int32_t, int64_t> before = core::CountBlocks(in), after = core::CountBlocks(out);
  if (r.diagnostics.blocks.size() != before.size()) return ::testing::AssertionFailure() << "block counts missing";
  for (const auto& b : r.diagnostics.blocks) {
    if (before.at(b.id) != b.before || !after.count(b.id) || after.at(b.id) != b.after || b.after == 0) {
      return ::testing::AssertionFailure() << "block " << b.id << " count wrong or block lost";
    }
  }
  return ::testing::AssertionSuccess();
}

}  // namespace meshadapt::testing
