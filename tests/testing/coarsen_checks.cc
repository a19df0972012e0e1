// SPDX-License-Identifier: Apache-2.0
#include "tests/testing/coarsen_checks.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <set>

#include "core/adjacency.h"
#include "core/validate.h"
#include "tests/testing/mesh_builders.h"

namespace meshadapt::testing {
namespace {

using core::Id;
using core::Mesh;

// A quad's coordinates in cyclic order starting at its lexicographically smallest node: equal for the same
// cell whatever its numbering.
std::array<double, 8> CellKey(const Mesh& mesh, Id c) {
  const Id* v = mesh.cell(c);
  int first = 0;
  auto xy = [&](int i) {
    return std::make_pair(mesh.coords[3 * static_cast<int64_t>(v[i])], mesh.coords[3 * static_cast<int64_t>(v[i]) + 1]);
  };
  for (int i = 1; i < 4; ++i) {
    if (xy(i) < xy(first)) first = i;
  }
  std::array<double, 8> key;
  for (int i = 0; i < 4; ++i) {
    key[2 * i] = xy((first + i) % 4).first;
    key[2 * i + 1] = xy((first + i) % 4).second;
  }
  return key;
}

struct Boundary {
  std::vector<std::array<double, 4>> segments;
  std::vector<std::array<double, 2>> nodes;
  std::vector<std::array<double, 2>> corners;
};

Boundary BoundaryOf(const Mesh& mesh) {
  Boundary b;
  const std::vector<Id> facet2opp = core::BuildFacetAdjacency(mesh).value();
  std::vector<Id> next(mesh.nverts(), core::kNone), prev(mesh.nverts(), core::kNone);
  for (Id f = 0; f < static_cast<Id>(facet2opp.size()); ++f) {
    if (facet2opp[f] != core::kNone) continue;
    Id fv[2];
    core::FacetVerts(mesh, f, fv);
    next[fv[0]] = fv[1];
    prev[fv[1]] = fv[0];
    const double* p = &mesh.coords[3 * static_cast<int64_t>(fv[0])];
    const double* q = &mesh.coords[3 * static_cast<int64_t>(fv[1])];
    b.segments.push_back({p[0], p[1], q[0], q[1]});
  }
  for (Id v = 0; v < mesh.nverts(); ++v) {
    if (next[v] == core::kNone) continue;
    const double* p = &mesh.coords[3 * static_cast<int64_t>(v)];
    b.nodes.push_back({p[0], p[1]});
    const double* a = &mesh.coords[3 * static_cast<int64_t>(prev[v])];
    const double* c = &mesh.coords[3 * static_cast<int64_t>(next[v])];
    const double cross = (p[0] - a[0]) * (c[1] - p[1]) - (p[1] - a[1]) * (c[0] - p[0]);
    const double scale = std::hypot(p[0] - a[0], p[1] - a[1]) * std::hypot(c[0] - p[0], c[1] - p[1]);
    if (std::abs(cross) > 1e-9 * scale) b.corners.push_back({p[0], p[1]});
  }
  return b;
}

double DistanceToSegment(const std::array<double, 2>& p, const std::array<double, 4>& s) {
  const double dx = s[2] - s[0], dy = s[3] - s[1];
  const double len2 = dx * dx + dy * dy;
  double t = len2 > 0 ? ((p[0] - s[0]) * dx + (p[1] - s[1]) * dy) / len2 : 0;
  t = std::clamp(t, 0.0, 1.0);
  return std::hypot(p[0] - s[0] - t * dx, p[1] - s[1] - t * dy);
}

}  // namespace

::testing::AssertionResult MeetsCoarsenGuarantees(const Mesh& in, const Mesh& out,
                                                  const std::vector<uint8_t>& in_region) {
  if (const absl::Status s = core::CheckValid(out); !s.ok()) {
    return ::testing::AssertionFailure() << "output invalid: " << s.message();
  }
  std::vector<uint8_t> region_node(in.nverts(), 0);
  for (Id c = 0; c < in.ncells(); ++c) {
    if (!in_region[c]) continue;
    for (int i = 0; i < 4; ++i) region_node[in.cell(c)[i]] = 1;
  }
  std::set<std::array<double, 8>> out_keys;
  for (Id c = 0; c < out.ncells(); ++c) out_keys.insert(CellKey(out, c));
  for (Id c = 0; c < in.ncells(); ++c) {
    const Id* v = in.cell(c);
    if (region_node[v[0]] || region_node[v[1]] || region_node[v[2]] || region_node[v[3]]) continue;
    if (!out_keys.count(CellKey(in, c))) {
      return ::testing::AssertionFailure() << "input cell " << c << " shares no node with the region but changed";
    }
  }
  double lo[2] = {1e300, 1e300}, hi[2] = {-1e300, -1e300};
  for (Id v = 0; v < in.nverts(); ++v) {
    for (int k = 0; k < 2; ++k) {
      lo[k] = std::min(lo[k], in.coords[3 * static_cast<int64_t>(v) + k]);
      hi[k] = std::max(hi[k], in.coords[3 * static_cast<int64_t>(v) + k]);
    }
  }
  const double tol = 1e-9 * std::max(hi[0] - lo[0], hi[1] - lo[1]);
  const Boundary bin = BoundaryOf(in), bout = BoundaryOf(out);
  for (const auto& p : bout.nodes) {
    double d = 1e300;
    for (const auto& s : bin.segments) d = std::min(d, DistanceToSegment(p, s));
    if (d > tol)
      return ::testing::AssertionFailure() << "boundary node (" << p[0] << ", " << p[1] << ") left the boundary";
  }
  std::set<std::array<double, 2>> out_nodes(bout.nodes.begin(), bout.nodes.end());
  for (const auto& c : bin.corners) {
    if (!out_nodes.count(c))
      return ::testing::AssertionFailure() << "boundary corner (" << c[0] << ", " << c[1] << ") lost";
  }
  const double a_in = Measure(in), a_out = Measure(out);
  if (std::abs(a_in - a_out) > 1e-9 * std::abs(a_in)) {
    return ::testing::AssertionFailure() << "area changed: " << a_in << " -> " << a_out;
  }
  std::set<int32_t> bl_in(in.cell_blocks.begin(), in.cell_blocks.end()),
      bl_out(out.cell_blocks.begin(), out.cell_blocks.end());
  if (bl_in != bl_out) return ::testing::AssertionFailure() << "a block lost all its cells";
  return ::testing::AssertionSuccess();
}

int64_t CellsInBox(const Mesh& mesh, double x0, double y0, double x1, double y1) {
  int64_t n = 0;
  for (Id c = 0; c < mesh.ncells(); ++c) {
    double x = 0, y = 0;
    for (int i = 0; i < 4; ++i) {
      x += mesh.coords[3 * static_cast<int64_t>(mesh.cell(c)[i])] / 4;
      y += mesh.coords[3 * static_cast<int64_t>(mesh.cell(c)[i]) + 1] / 4;
    }
    n += x >= x0 && x <= x1 && y >= y0 && y <= y1;
  }
  return n;
}

}  // namespace meshadapt::testing
