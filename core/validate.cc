// SPDX-License-Identifier: Apache-2.0
#include "core/validate.h"

#include <algorithm>
#include <cmath>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "core/adjacency.h"
#include "core/coincident.h"
#include "core/orient.h"
#include "core/parallel.h"
#include "core/quality.h"
#include "core/status_macros.h"

namespace meshadapt::core {
namespace {

absl::Status CheckArrays(const Mesh& mesh) {
  const int k = mesh.verts_per_cell();
  if (mesh.coords.size() % 3 != 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("coords has ", mesh.coords.size(), " values; expected 3 per node (x y z)"));
  }
  if (mesh.cell2verts.size() % k != 0) {
    return absl::InvalidArgumentError(absl::StrCat("cell2verts has ", mesh.cell2verts.size(), " ids; expected ", k,
                                                   " per ", CellTypeName(mesh.cell_type), " cell"));
  }
  RETURN_IF_ERROR(CheckCounts(mesh.cell_type, static_cast<int64_t>(mesh.coords.size() / 3),
                              static_cast<int64_t>(mesh.cell2verts.size() / k)));
  if (mesh.ncells() == 0) return absl::InvalidArgumentError("mesh is empty: it has no cells");
  if (mesh.nverts() == 0) return absl::InvalidArgumentError("mesh has cells but no nodes");
  if (mesh.cell_blocks.size() != static_cast<size_t>(mesh.ncells())) {
    return absl::InvalidArgumentError(absl::StrCat("cell_blocks has ", mesh.cell_blocks.size(),
                                                   " entries; expected one per cell (", mesh.ncells(), ")"));
  }
  return absl::OkStatus();
}

// The first chunk's error in chunk order (core/parallel.h): the error a serial sweep finds first.
absl::Status FirstError(const std::vector<absl::Status>& per_chunk) {
  for (const absl::Status& s : per_chunk) {
    if (!s.ok()) return s;
  }
  return absl::OkStatus();
}

absl::Status CheckCoords(const Mesh& mesh, int threads) {
  static constexpr const char* kAxis[] = {"x", "y", "z"};
  const double z0 = mesh.coords[2];
  std::vector<absl::Status> errors(NumChunks(mesh.nverts()));
  ParallelForChunks(mesh.nverts(), threads, [&](int64_t chunk, int64_t begin, int64_t end) {
    for (Id v = static_cast<Id>(begin); v < end; ++v) {
      for (int d = 0; d < 3; ++d) {
        const double x = mesh.coords[3 * static_cast<int64_t>(v) + d];
        if (!std::isfinite(x)) {
          errors[chunk] = absl::InvalidArgumentError(
              absl::StrCat("node ", v, " has a non-finite coordinate: ", kAxis[d], " = ", x));
          return;
        }
      }
    }
  });
  RETURN_IF_ERROR(FirstError(errors));
  if (mesh.cell_type == CellType::kQuad4) {
    ParallelForChunks(mesh.nverts(), threads, [&](int64_t chunk, int64_t begin, int64_t end) {
      for (Id v = static_cast<Id>(std::max<int64_t>(begin, 1)); v < end; ++v) {
        const double z = mesh.coords[3 * static_cast<int64_t>(v) + 2];
        if (z != z0) {
          errors[chunk] = absl::InvalidArgumentError(absl::StrFormat(
              "node %d has z = %g but node 0 has z = %g: a QUAD4 mesh must lie in one plane z = const", v, z, z0));
          return;
        }
      }
    });
    RETURN_IF_ERROR(FirstError(errors));
  }
  return absl::OkStatus();
}

absl::Status CheckOneCell(const Mesh& mesh, Id c) {
  const int k = mesh.verts_per_cell();
  const Id nverts = mesh.nverts();
  const Id* cell = mesh.cell(c);
  for (int i = 0; i < k; ++i) {
    if (cell[i] < 0 || cell[i] >= nverts) {
      return absl::InvalidArgumentError(absl::StrCat("cell ", c, " corner ", i, " references node ", cell[i],
                                                     " but the mesh has ", nverts, " nodes (0..", nverts - 1, ")"));
    }
  }
  for (int i = 0; i < k; ++i) {
    for (int j = i + 1; j < k; ++j) {
      if (cell[i] == cell[j]) {
        return absl::InvalidArgumentError(
            absl::StrCat("cell ", c, " uses node ", cell[i], " twice (corners ", i, " and ", j, ")"));
      }
    }
  }
  return absl::OkStatus();
}

absl::Status CheckCellVerts(const Mesh& mesh, ValidationReport* report) {
  const Id nverts = mesh.nverts();
  std::vector<absl::Status> errors(NumChunks(mesh.ncells()));
  ParallelForChunks(mesh.ncells(), report->threads, [&](int64_t chunk, int64_t begin, int64_t end) {
    for (Id c = static_cast<Id>(begin); c < end && errors[chunk].ok(); ++c) errors[chunk] = CheckOneCell(mesh, c);
  });
  RETURN_IF_ERROR(FirstError(errors));
  std::vector<uint8_t> vert_is_used(nverts, 0);
  for (Id v : mesh.cell2verts) vert_is_used[v] = 1;
  Id first_unused = kNone;
  for (Id v = 0; v < nverts; ++v) {
    if (vert_is_used[v]) continue;
    if (first_unused == kNone) first_unused = v;
    ++report->unused_verts;
  }
  if (report->unused_verts > 0) {
    report->warnings.push_back(
        absl::StrCat(report->unused_verts, " node(s) are used by no cell (first: node ", first_unused, ")"));
  }
  return absl::OkStatus();
}

// Non-positive corner Jacobians. Sets *all_inverted when every corner of every cell is negative; quality
// (may be null) receives every cell's ScaledJacobian when no corner is bad.
absl::Status CheckJacobians(const Mesh& mesh, int threads, bool* all_inverted, std::vector<double>* quality) {
  const int k = mesh.verts_per_cell();
  struct Bad {
    Id cell = kNone;
    int corner = 0;
    double value = 0;
    bool all_inverted = true;
  };
  std::vector<Bad> per_chunk(NumChunks(mesh.ncells()));
  if (quality) quality->resize(mesh.ncells());
  ParallelForChunks(mesh.ncells(), threads, [&](int64_t chunk, int64_t begin, int64_t end) {
    Bad& bad = per_chunk[chunk];
    double corners[8];
    for (Id c = static_cast<Id>(begin); c < end; ++c) {
      CornerScaledJacobians(mesh, c, corners);
      const int lc = static_cast<int>(std::min_element(corners, corners + k) - corners);
      if (*std::max_element(corners, corners + k) >= 0) bad.all_inverted = false;
      if (corners[lc] <= 0 && bad.cell == kNone) bad = {c, lc, corners[lc], bad.all_inverted};
      if (bad.cell != kNone && !bad.all_inverted) break;
      if (quality) (*quality)[c] = ScaledJacobianFromCorners(mesh, c, corners);
    }
  });
  *all_inverted = true;
  Bad first;
  for (const Bad& b : per_chunk) {
    if (first.cell == kNone) first = b;
    *all_inverted = *all_inverted && b.all_inverted;
  }
  if (first.cell == kNone) {
    *all_inverted = false;
    return absl::OkStatus();
  }
  if (quality) quality->clear();
  return absl::InvalidArgumentError(absl::StrFormat(
      "cell %d is %s: scaled Jacobian %.6g at corner %d (node %d); every corner must be positive", first.cell,
      first.value < 0 ? "inverted" : "degenerate", first.value, first.corner, mesh.cell(first.cell)[first.corner]));
}

absl::Status Check(const Mesh& mesh, ValidationReport* report, bool* all_inverted) {
  RETURN_IF_ERROR(CheckArrays(mesh));
  RETURN_IF_ERROR(CheckCoords(mesh, report->threads));
  RETURN_IF_ERROR(CheckCellVerts(mesh, report));
  absl::StatusOr<std::vector<Id>> facet2opp = BuildFacetAdjacency(mesh);
  RETURN_IF_ERROR(facet2opp.status());
  RETURN_IF_ERROR(
      CheckJacobians(mesh, report->threads, all_inverted, report->keep_quality ? &report->cell_quality : nullptr));
  if (report->keep_facet2opp) report->facet2opp = *std::move(facet2opp);
  return absl::OkStatus();
}

// A warning, not an error: each side of the seam is a valid boundary, but the user probably wants to know.
void ReportCoincident(const Mesh& mesh, ValidationReport* report) {
  report->coincident = FindCoincidentNodes(mesh, report->threads);
  const CoincidentNodes& coincident = report->coincident;
  if (coincident.pairs == 0) return;
  report->coincident_pairs = coincident.pairs;
  report->first_coincident[0] = coincident.first[0];
  report->first_coincident[1] = coincident.first[1];
  const Id a = coincident.first[0];
  report->warnings.push_back(absl::StrFormat(
      "%d pair(s) of coincident nodes: distinct nodes at one point (a crack, or parts meshed separately), first: "
      "nodes %d and %d at (%.17g, %.17g, %.17g); coarsening leaves the cells at such a seam unchanged",
      coincident.pairs, a, coincident.first[1], mesh.coords[3 * a], mesh.coords[3 * a + 1], mesh.coords[3 * a + 2]));
}

}  // namespace

absl::Status CheckCounts(CellType type, int64_t nverts, int64_t ncells) {
  if (nverts < 0 || nverts > kMaxId) {
    return absl::InvalidArgumentError(
        absl::StrCat("mesh has ", nverts, " nodes; at most ", kMaxId, " fit in int32 ids"));
  }
  const int64_t per_cell = std::max({VertsPerCell(type), FacetsPerCell(type), EdgesPerCell(type)});
  if (ncells < 0 || ncells > kMaxId / per_cell) {
    return absl::InvalidArgumentError(absl::StrCat("mesh has ", ncells, " ", CellTypeName(type), " cells; at most ",
                                                   kMaxId / per_cell,
                                                   " fit (their corners, facets and edges need int32 ids)"));
  }
  return absl::OkStatus();
}

absl::Status Validate(Mesh* mesh, ValidationReport* report) {
  ValidationReport local;
  if (report == nullptr) report = &local;
  bool all_inverted = false;
  absl::Status status = Check(*mesh, report, &all_inverted);
  if (status.ok()) ReportCoincident(*mesh, report);
  if (status.ok() || !all_inverted) return status;
  FlipAllCells(mesh);
  report->facet2opp.clear();  // local facet numbers change with the flip
  RETURN_IF_ERROR(
      CheckJacobians(*mesh, report->threads, &all_inverted, report->keep_quality ? &report->cell_quality : nullptr));
  ReportCoincident(*mesh, report);
  report->reoriented = true;
  report->warnings.push_back(absl::StrCat("all ", mesh->ncells(), " cells were numbered ",
                                          mesh->cell_type == CellType::kHex8 ? "left-handed" : "clockwise",
                                          "; they have been renumbered to the standard orientation"));
  return absl::OkStatus();
}

absl::Status CheckValid(const Mesh& mesh, ValidationReport* report) {
  ValidationReport local;
  bool all_inverted = false;
  return Check(mesh, report ? report : &local, &all_inverted);
}

}  // namespace meshadapt::core
