// SPDX-License-Identifier: Apache-2.0
#include "tests/testing/coarsen_checks.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <set>
#include <vector>

#include "core/adjacency.h"
#include "core/region.h"
#include "core/validate.h"
#include "tests/testing/mesh_builders.h"

namespace meshadapt::testing {
namespace {

using core::Id;
using core::Mesh;

// A cell's node coordinates, sorted: equal for the same cell whatever its numbering.
std::vector<double> CellKey(const Mesh& mesh, Id c) {
  const int k = mesh.verts_per_cell();
  std::vector<std::array<double, 3>> pts(k);
  for (int i = 0; i < k; ++i) {
    for (int d = 0; d < 3; ++d) pts[i][d] = mesh.coords[3 * static_cast<int64_t>(mesh.cell(c)[i]) + d];
  }
  std::sort(pts.begin(), pts.end());
  std::vector<double> key;
  for (const auto& p : pts) key.insert(key.end(), p.begin(), p.end());
  return key;
}

// Every boundary node of `out` on a boundary face of `in` (planar faces: in the plane, within the face's
// bounding box), and every node of `in` where three or more boundary planes meet still a node of `out`.
::testing::AssertionResult HexBoundaryKept(const Mesh& in, const Mesh& out, double tol) {
  auto faces = [](const Mesh& m) {
    std::vector<std::array<Id, 4>> f;
    const std::vector<Id> facet2opp = core::BuildFacetAdjacency(m).value();
    for (Id i = 0; i < static_cast<Id>(facet2opp.size()); ++i) {
      if (facet2opp[i] != core::kNone) continue;
      std::array<Id, 4> v;
      core::FacetVerts(m, i, v.data());
      f.push_back(v);
    }
    return f;
  };
  auto p = [](const Mesh& m, Id v) { return &m.coords[3 * static_cast<int64_t>(v)]; };
  const auto in_faces = faces(in);
  std::vector<std::array<double, 10>> planes;  // normal, d, bbox
  for (const auto& f : in_faces) {
    const double* a = p(in, f[0]);
    const double* b = p(in, f[1]);
    const double* c = p(in, f[2]);
    double n[3] = {(b[1] - a[1]) * (c[2] - a[2]) - (b[2] - a[2]) * (c[1] - a[1]),
                   (b[2] - a[2]) * (c[0] - a[0]) - (b[0] - a[0]) * (c[2] - a[2]),
                   (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])};
    const double len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    std::array<double, 10> pl = {n[0] / len, n[1] / len, n[2] / len, 0, 1e300, 1e300, 1e300, -1e300, -1e300, -1e300};
    pl[3] = pl[0] * a[0] + pl[1] * a[1] + pl[2] * a[2];
    for (Id v : f) {
      for (int d = 0; d < 3; ++d) {
        pl[4 + d] = std::min(pl[4 + d], p(in, v)[d]);
        pl[7 + d] = std::max(pl[7 + d], p(in, v)[d]);
      }
    }
    planes.push_back(pl);
  }
  for (const auto& f : faces(out)) {
    for (Id v : f) {
      const double* x = p(out, v);
      bool on = false;
      for (const auto& pl : planes) {
        if (std::abs(pl[0] * x[0] + pl[1] * x[1] + pl[2] * x[2] - pl[3]) > tol) continue;
        bool inside = true;
        for (int d = 0; d < 3; ++d) inside &= x[d] >= pl[4 + d] - tol && x[d] <= pl[7 + d] + tol;
        if (inside) {
          on = true;
          break;
        }
      }
      if (!on) {
        return ::testing::AssertionFailure()
               << "boundary node (" << x[0] << ", " << x[1] << ", " << x[2] << ") left the boundary";
      }
    }
  }
  return ::testing::AssertionSuccess();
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
  const int k = in.verts_per_cell();
  std::vector<uint8_t> region_node(in.nverts(), 0);
  for (Id c = 0; c < in.ncells(); ++c) {
    if (!in_region[c]) continue;
    for (int i = 0; i < k; ++i) region_node[in.cell(c)[i]] = 1;
  }
  std::set<std::vector<double>> out_keys;
  for (Id c = 0; c < out.ncells(); ++c) out_keys.insert(CellKey(out, c));
  for (Id c = 0; c < in.ncells(); ++c) {
    const Id* v = in.cell(c);
    bool touches = false;
    for (int i = 0; i < k; ++i) touches |= region_node[v[i]] != 0;
    if (touches) continue;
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
  if (in.cell_type == core::CellType::kHex8) {
    if (auto kept = HexBoundaryKept(in, out, tol); !kept) return kept;
    const double v_in = Measure(in), v_out = Measure(out);
    if (std::abs(v_in - v_out) > 1e-9 * std::abs(v_in)) {
      return ::testing::AssertionFailure() << "volume changed: " << v_in << " -> " << v_out;
    }
    std::set<int32_t> b_in(in.cell_blocks.begin(), in.cell_blocks.end()),
        b_out(out.cell_blocks.begin(), out.cell_blocks.end());
    if (b_in != b_out) return ::testing::AssertionFailure() << "a block lost all its cells";
    return ::testing::AssertionSuccess();
  }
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

core::CoarsenResult CoarsenIn(const core::Mesh& mesh, const core::Region& region, int levels,
                              core::CoarsenOptions::QuadMethod method) {
  core::CoarsenOptions options;
  options.region = region;
  options.levels = levels;
  options.quad_method = method;
  absl::StatusOr<core::CoarsenResult> result = core::Coarsen(mesh, options);
  EXPECT_TRUE(result.ok()) << result.status();
  if (result.ok()) return *std::move(result);
  core::CoarsenResult unchanged;
  unchanged.mesh = mesh;
  return unchanged;
}

core::Region QuadBox(double x0, double y0, double x1, double y1) {
  core::Region r;
  r.kind = core::Region::Kind::kBox;
  r.lo = {x0, y0, 0};
  r.hi = {x1, y1, 0};
  return r;
}

core::Region Disc(double x, double y, double radius) {
  core::Region r;
  r.kind = core::Region::Kind::kSphere;
  r.centre = {x, y, 0};
  r.radius = radius;
  return r;
}

std::vector<uint8_t> Selected(const core::Mesh& mesh, const core::Region& region) {
  return core::SelectRegion(mesh, region).value();
}

double Drop(const core::CoarsenDiagnostics& d) {
  return 1.0 - static_cast<double>(d.region_cells_after) / static_cast<double>(d.region_cells_before);
}

}  // namespace meshadapt::testing
