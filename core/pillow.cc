// SPDX-License-Identifier: Apache-2.0
#include "core/pillow.h"

#include <algorithm>
#include <array>
#include <cmath>

#include "core/adjacency.h"
#include "core/boundary_model.h"
#include "core/csr.h"
#include "core/reference_cell.h"

namespace meshadapt::core {
namespace {

constexpr double kPillowDepth = 0.3;

}  // namespace

Pillowed PillowCells(const Mesh& mesh, const std::vector<Id>& facet2opp, const std::vector<uint8_t>& cell_in_set,
                     const BoundaryModel* boundary) {
  const int nk = mesh.verts_per_cell();
  const int nf = FacetsPerCell(mesh.cell_type);
  const int nfv = VertsPerFacet(mesh.cell_type);
  Pillowed out;
  out.mesh = mesh;
  for (Id c = 0; c < mesh.ncells(); ++c) {
    if (!cell_in_set[c]) continue;
    for (int lf = 0; lf < nf; ++lf) {
      const Id g = facet2opp[static_cast<int64_t>(nf) * c + lf];
      if (g != kNone && !cell_in_set[g / nf]) out.pillow2facet.push_back(nf * c + lf);
    }
  }
  if (out.pillow2facet.empty()) return out;
  const Csr vert2cells = BuildVertexToCells(mesh);
  std::vector<Id> copy(mesh.nverts(), kNone);
  std::vector<BoundaryClass> cls;
  if (boundary) cls = boundary->Classify(mesh, facet2opp);
  auto at = [&mesh](Id v, int k) { return mesh.coords[3 * static_cast<int64_t>(v) + k]; };
  Id fv[4];
  for (Id f : out.pillow2facet) {
    FacetVerts(mesh, f, fv);
    for (int i = 0; i < nfv; ++i) {
      const Id v = fv[i];
      if (copy[v] != kNone) continue;
      copy[v] = static_cast<Id>(out.mesh.coords.size() / 3);
      out.copy2vert.push_back(v);
      // The copy moves toward the mean centroid of the set cells at v, unless v lies on features of the set:
      // its facets on the mesh boundary (first choice) or between set cells of two blocks. Then it moves
      // toward the mean of v's edge neighbours (in set cells) that lie in the line or plane of every such
      // facet, so it stays on the boundary, the boundary edge or the interface.
      double centroid[3] = {0, 0, 0};
      int ncells = 0;
      std::vector<std::array<double, 3>> normals[2];  // facet normals (2D: edge directions) per feature kind
      std::vector<Id> neighbours;
      for (Id c : vert2cells.row(v)) {
        if (!cell_in_set[c]) continue;
        ++ncells;
        const Id* cv = mesh.cell(c);
        int lc = 0;
        while (cv[lc] != v) ++lc;
        for (int j = 0; j < nk; ++j) {
          for (int k = 0; k < 3; ++k) centroid[k] += at(cv[j], k) / nk;
        }
        if (mesh.cell_type == CellType::kQuad4) {
          for (int8_t n : Quad4::kCorner2Verts[lc]) neighbours.push_back(cv[n]);
        } else {
          for (int8_t n : Hex8::kCorner2Verts[lc]) neighbours.push_back(cv[n]);
        }
        for (int lf = 0; lf < nf; ++lf) {
          const Id g = facet2opp[static_cast<int64_t>(nf) * c + lf];
          const int kind = g == kNone                                                                 ? 0
                           : (cell_in_set[g / nf] && mesh.cell_blocks[g / nf] != mesh.cell_blocks[c]) ? 1
                                                                                                      : -1;
          if (kind < 0) continue;
          Id gv[4];
          FacetVerts(mesh, nf * c + lf, gv);
          if (std::find(gv, gv + nfv, v) == gv + nfv) continue;
          std::array<double, 3> n = {0, 0, 0};
          if (nfv == 2) {
            for (int k = 0; k < 3; ++k) n[k] = at(gv[1], k) - at(gv[0], k);  // a direction, not a normal
          } else {
            for (int j = 0; j < 4; ++j) {  // Newell normal
              const Id a = gv[j], b = gv[(j + 1) % 4];
              n[0] += (at(a, 1) - at(b, 1)) * (at(a, 2) + at(b, 2));
              n[1] += (at(a, 2) - at(b, 2)) * (at(a, 0) + at(b, 0));
              n[2] += (at(a, 0) - at(b, 0)) * (at(a, 1) + at(b, 1));
            }
          }
          normals[kind].push_back(n);
        }
      }
      std::sort(neighbours.begin(), neighbours.end());
      neighbours.erase(std::unique(neighbours.begin(), neighbours.end()), neighbours.end());
      // QUAD4: the boundary first, else the interface. HEX8: both, so that the copy of a node where a block
      // interface meets the boundary stays on their shared line.
      const int kind = !normals[0].empty() ? 0 : 1;
      if (mesh.cell_type == CellType::kHex8 && !normals[0].empty() && !normals[1].empty()) {
        normals[0].insert(normals[0].end(), normals[1].begin(), normals[1].end());
      }
      double target[3];
      for (int k = 0; k < 3; ++k) target[k] = centroid[k] / std::max(ncells, 1);
      const bool on_model = boundary && kind == 0 && normals[1].empty() &&
                            (cls[v].kind == BoundaryKind::kSmooth || cls[v].kind == BoundaryKind::kFeature);
      if (on_model) {
        // A smooth or feature node: toward the mean of its neighbours of the same part / curve (or on its
        // border), then back onto the input boundary.
        double sum[3] = {0, 0, 0};
        int count = 0;
        for (Id q : neighbours) {
          const BoundaryClass& c = cls[q];
          const bool along = c == cls[v] || c.kind == BoundaryKind::kCorner ||
                             (cls[v].kind == BoundaryKind::kSmooth && c.kind == BoundaryKind::kFeature);
          if (!along) continue;
          for (int k = 0; k < 3; ++k) sum[k] += at(q, k);
          ++count;
        }
        double p[3];
        for (int k = 0; k < 3; ++k) p[k] = count > 0 ? at(v, k) + kPillowDepth * (sum[k] / count - at(v, k)) : at(v, k);
        const std::array<double, 3> q = count > 0 ? boundary->Project(cls[v], p) : std::array<double, 3>{p[0], p[1], p[2]};
        out.mesh.coords.insert(out.mesh.coords.end(), q.begin(), q.end());
        if (mesh.cell_type == CellType::kQuad4) out.mesh.coords.back() = at(v, 2);
        continue;
      }
      if (!normals[kind].empty()) {
        double sum[3] = {0, 0, 0};
        int count = 0;
        for (Id q : neighbours) {
          double d[3];
          for (int k = 0; k < 3; ++k) d[k] = at(q, k) - at(v, k);
          bool on_all = true;
          for (const auto& n : normals[kind]) {
            const double nn = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
            const double dd = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
            if (nfv == 2) {  // on the edge's line: d parallel to the direction
              const double cx = n[1] * d[2] - n[2] * d[1], cy = n[2] * d[0] - n[0] * d[2],
                           cz = n[0] * d[1] - n[1] * d[0];
              on_all &= std::sqrt(cx * cx + cy * cy + cz * cz) <= 1e-9 * nn * dd;
            } else {  // in the face's plane
              on_all &= std::abs(n[0] * d[0] + n[1] * d[1] + n[2] * d[2]) <= 1e-9 * nn * dd;
            }
          }
          if (!on_all) continue;
          for (int k = 0; k < 3; ++k) sum[k] += at(q, k);
          ++count;
        }
        // No neighbour on every feature (a corner of the boundary): the copy stays put (a flat pillow cell
        // there, which the caller's checks reject) rather than leave the boundary.
        for (int k = 0; k < 3; ++k) target[k] = count > 0 ? sum[k] / count : at(v, k);
      }
      for (int k = 0; k < 3; ++k) out.mesh.coords.push_back(at(v, k) + kPillowDepth * (target[k] - at(v, k)));
      if (mesh.cell_type == CellType::kQuad4) out.mesh.coords.back() = at(v, 2);
    }
  }
  for (Id c = 0; c < mesh.ncells(); ++c) {
    if (!cell_in_set[c]) continue;
    for (int i = 0; i < nk; ++i) {
      Id& v = out.mesh.cell2verts[static_cast<int64_t>(nk) * c + i];
      if (copy[v] != kNone) v = copy[v];
    }
  }
  for (Id f : out.pillow2facet) {
    FacetVerts(mesh, f, fv);
    if (mesh.cell_type == CellType::kQuad4) {
      out.mesh.cell2verts.insert(out.mesh.cell2verts.end(), {fv[0], fv[1], copy[fv[1]], copy[fv[0]]});
    } else {
      out.mesh.cell2verts.insert(out.mesh.cell2verts.end(),
                                 {copy[fv[0]], copy[fv[1]], copy[fv[2]], copy[fv[3]], fv[0], fv[1], fv[2], fv[3]});
    }
    out.mesh.cell_blocks.push_back(mesh.cell_blocks[f / nf]);
  }
  return out;
}

}  // namespace meshadapt::core
