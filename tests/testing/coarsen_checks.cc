// SPDX-License-Identifier: Apache-2.0
#include "tests/testing/coarsen_checks.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <set>
#include <vector>

#include "core/adjacency.h"
#include "core/boundary_model.h"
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

// The boundary under the model of `in` (default feature angle and hausd): every output boundary facet
// within hausd of the input boundary, and on it to `tol` where its nearest input part is straight / planar;
// every input corner still a node at its place; the area / volume unchanged to 1e-9 when every part is
// straight / planar, else within the hausd band around the curved parts.
::testing::AssertionResult BoundaryWithinModel(const Mesh& in, const Mesh& out, double tol) {
  const core::BoundaryModel model = core::BoundaryModel::Build(in).value();
  const bool is2d = in.cell_type == core::CellType::kQuad4;
  const int nfv = core::VertsPerFacet(in.cell_type);
  auto pt = [is2d](const Mesh& m, Id v) {
    const double* c = &m.coords[3 * static_cast<int64_t>(v)];
    return std::array<double, 3>{c[0], c[1], is2d ? 0.0 : c[2]};
  };
  const std::vector<Id> out_adj = core::BuildFacetAdjacency(out).value();
  Id fv[4];
  std::array<double, 3> pts[4];
  for (Id f = 0; f < static_cast<Id>(out_adj.size()); ++f) {
    if (out_adj[f] != core::kNone) continue;
    core::FacetVerts(out, f, fv);
    for (int k = 0; k < nfv; ++k) pts[k] = pt(out, fv[k]);
    for (int k = 0; k < nfv; ++k) {
      const int32_t part = model.NearestPart(pts[k].data());
      const double d = model.Distance(pts[k].data());
      const bool flat = model.IsFlat({core::BoundaryKind::kSmooth, part});
      if (d > (flat ? tol : model.Hausd(pts[k].data()) * (1 + 1e-9))) {
        return ::testing::AssertionFailure() << "boundary node (" << pts[k][0] << ", " << pts[k][1] << ", " << pts[k][2]
                                             << ") left the boundary by " << d << (flat ? " (a straight part)" : "");
      }
    }
    if (model.FacetDeviation(pts, nfv) > 1 + 1e-9) {
      return ::testing::AssertionFailure() << "a boundary facet at (" << pts[0][0] << ", " << pts[0][1] << ", "
                                           << pts[0][2] << ") is further than hausd from the input boundary";
    }
  }
  std::set<std::array<double, 3>> out_nodes;
  for (Id v = 0; v < out.nverts(); ++v) out_nodes.insert(pt(out, v));
  for (Id v = 0; v < in.nverts(); ++v) {
    if (model.InputClass(v).kind != core::BoundaryKind::kCorner) continue;
    if (!out_nodes.count(pt(in, v))) {
      const auto p = pt(in, v);
      return ::testing::AssertionFailure() << "boundary corner (" << p[0] << ", " << p[1] << ", " << p[2] << ") lost";
    }
  }
  // The band: sum over curved input facets of size x hausd.
  double band = 0;
  const std::vector<Id> in_adj = core::BuildFacetAdjacency(in).value();
  for (Id f = 0; f < static_cast<Id>(in_adj.size()); ++f) {
    if (in_adj[f] != core::kNone) continue;
    core::FacetVerts(in, f, fv);
    std::array<double, 3> c = {0, 0, 0};
    for (int k = 0; k < nfv; ++k) {
      for (int d = 0; d < 3; ++d) c[d] += pt(in, fv[k])[d] / nfv;
    }
    if (model.IsFlat({core::BoundaryKind::kSmooth, model.NearestPart(c.data())})) continue;
    const double size = model.LocalSize(c.data());
    band += (is2d ? size : size * size) * model.Hausd(c.data());
  }
  const double m_in = Measure(in), m_out = Measure(out);
  if (std::abs(m_in - m_out) > 1e-9 * std::abs(m_in) + band) {
    return ::testing::AssertionFailure() << (is2d ? "area" : "volume") << " changed: " << m_in << " -> " << m_out
                                         << " (allowed " << band << ")";
  }
  return ::testing::AssertionSuccess();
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
  if (auto kept = BoundaryWithinModel(in, out, tol); !kept) return kept;
  if (in.cell_type == core::CellType::kHex8) {
    std::set<int32_t> b_in(in.cell_blocks.begin(), in.cell_blocks.end()),
        b_out(out.cell_blocks.begin(), out.cell_blocks.end());
    if (b_in != b_out) return ::testing::AssertionFailure() << "a block lost all its cells";
    return ::testing::AssertionSuccess();
  }
  std::set<int32_t> bl_in(in.cell_blocks.begin(), in.cell_blocks.end()),
      bl_out(out.cell_blocks.begin(), out.cell_blocks.end());
  if (bl_in != bl_out) return ::testing::AssertionFailure() << "a block lost all its cells";
  return ::testing::AssertionSuccess();
}

core::Region BoxRegion(double x0, double y0, double z0, double x1, double y1, double z1) {
  core::Region r;
  r.kind = core::Region::Kind::kBox;
  r.lo = {x0, y0, z0};
  r.hi = {x1, y1, z1};
  return r;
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

core::Region QuadBox(double x0, double y0, double x1, double y1) { return BoxRegion(x0, y0, 0, x1, y1, 0); }

core::Region SphereRegion(double cx, double cy, double cz, double radius) {
  core::Region r;
  r.kind = core::Region::Kind::kSphere;
  r.centre = {cx, cy, cz};
  r.radius = radius;
  return r;
}

core::Region Disc(double x, double y, double radius) { return SphereRegion(x, y, 0, radius); }

std::vector<uint8_t> Selected(const core::Mesh& mesh, const core::Region& region) {
  return core::SelectRegion(mesh, region).value();
}

double Drop(const core::CoarsenDiagnostics& d) {
  return 1.0 - static_cast<double>(d.region_cells_after) / static_cast<double>(d.region_cells_before);
}

void ExpectSameDiagnostics(const core::CoarsenDiagnostics& a, const core::CoarsenDiagnostics& b) {
  EXPECT_EQ(a.input_cells, b.input_cells);
  EXPECT_EQ(a.input_nodes, b.input_nodes);
  EXPECT_EQ(a.output_cells, b.output_cells);
  EXPECT_EQ(a.output_nodes, b.output_nodes);
  EXPECT_EQ(a.region_cells_before, b.region_cells_before);
  EXPECT_EQ(a.region_cells_after, b.region_cells_after);
  EXPECT_EQ(a.levels_run, b.levels_run);
  EXPECT_EQ(a.passes_run, b.passes_run);
  EXPECT_EQ(a.passes_skipped, b.passes_skipped);
  EXPECT_EQ(a.chords_considered, b.chords_considered);
  EXPECT_EQ(a.chords_paired, b.chords_paired);
  EXPECT_EQ(a.chords_extracted, b.chords_extracted);
  EXPECT_EQ(a.chords_rejected, b.chords_rejected);
  EXPECT_EQ(a.operations_backed_out, b.operations_backed_out);
  EXPECT_EQ(a.backed_out, b.backed_out);
  EXPECT_EQ(a.doublets_removed, b.doublets_removed);
  EXPECT_EQ(a.min_scaled_jacobian_before, b.min_scaled_jacobian_before);
  EXPECT_EQ(a.mean_scaled_jacobian_before, b.mean_scaled_jacobian_before);
  EXPECT_EQ(a.min_scaled_jacobian_after, b.min_scaled_jacobian_after);
  EXPECT_EQ(a.mean_scaled_jacobian_after, b.mean_scaled_jacobian_after);
  EXPECT_EQ(a.inverted_cells_after, b.inverted_cells_after);
  EXPECT_EQ(a.conforming_after, b.conforming_after);
  EXPECT_EQ(a.transition_valence, b.transition_valence);
  EXPECT_EQ(a.notes, b.notes);
  ASSERT_EQ(a.timing.size(), b.timing.size());
  for (size_t i = 0; i < a.timing.size(); ++i) EXPECT_EQ(a.timing[i].stage, b.timing[i].stage);
}

}  // namespace meshadapt::testing
