// SPDX-License-Identifier: Apache-2.0
// The refinement driver: levels of template refinement with provenance, sets, boundary and fields.
#include "core/refine.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <span>
#include <utility>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "core/adjacency.h"
#include "core/boundary_model.h"
#include "core/csr.h"
#include "core/quality.h"
#include "core/refine_templates.h"
#include "core/region.h"
#include "core/set_transfer.h"
#include "core/size_field.h"
#include "core/smooth.h"
#include "core/validate.h"

namespace meshadapt::core {
namespace {

using Clock = std::chrono::steady_clock;

double Ms(Clock::time_point since) { return std::chrono::duration<double, std::milli>(Clock::now() - since).count(); }

// The cells of `mesh` (made from `input` through cell2in) larger than ratio x their target.
std::vector<uint8_t> TooLarge(const SizeField& field, double ratio, const Mesh& input, const Mesh& mesh,
                              const std::vector<Id>& cell2in) {
  const std::vector<double> target = TargetSizes(field, input, mesh, cell2in);
  const std::vector<double> size = CellSizes(mesh);
  std::vector<uint8_t> mask(mesh.ncells(), 0);
  for (Id c = 0; c < mesh.ncells(); ++c) mask[c] = size[c] > ratio * target[c];
  return mask;
}

// Side sets through one level: each facet goes to the children's facets on it.
void RefineSideSets(const TemplateRefinement& t, Id parent_cells, std::vector<SideSet>* side_sets) {
  const int nf = FacetsPerCell(t.mesh.cell_type);
  const Csr children = InvertMap(t.cell_parent, parent_cells);
  for (SideSet& set : *side_sets) {
    SideSet out;
    out.id = set.id;
    out.name = std::move(set.name);
    for (Id k = 0; k < set.size(); ++k) {
      for (Id child : children.row(set.cells[k])) {
        for (int lf = 0; lf < nf; ++lf) {
          if (t.facet_on_parent[static_cast<int64_t>(child) * nf + lf] == set.local_facets[k]) {
            out.cells.push_back(child);
            out.local_facets.push_back(static_cast<int8_t>(lf));
          }
        }
      }
    }
    set = std::move(out);
  }
}

// Puts the new boundary nodes onto the input boundary (they are on the input's boundary facets already, up
// to round-off and, for hexes, the bilinear faces against the model's triangles); a move that would invert
// a cell is undone.
void ProjectNewBoundaryNodes(const BoundaryModel& model, const std::vector<Id>& facet2opp,
                             const std::vector<Id>& node2in, Mesh* mesh, RefineDiagnostics* diag) {
  const int fv = VertsPerFacet(mesh->cell_type);
  std::vector<uint8_t> on_boundary(mesh->nverts(), 0);
  Id fverts[4];
  for (Id f = 0; f < static_cast<Id>(facet2opp.size()); ++f) {
    if (facet2opp[f] != kNone) continue;
    FacetVerts(*mesh, f, fverts);
    for (int k = 0; k < fv; ++k) on_boundary[fverts[k]] = 1;
  }
  std::vector<std::pair<Id, std::array<double, 3>>> moved;  // node, old position
  for (Id v = 0; v < mesh->nverts(); ++v) {
    if (!on_boundary[v] || node2in[v] != kNone) continue;
    double* p = &mesh->coords[3 * static_cast<int64_t>(v)];
    double dist = 0;
    const int32_t part = model.NearestPart(p, &dist);
    diag->max_boundary_deviation = std::max(diag->max_boundary_deviation, dist);
    if (part < 0 || dist == 0) continue;
    const std::array<double, 3> q = model.Project(BoundaryClass{BoundaryKind::kSmooth, part}, p);
    moved.push_back({v, {p[0], p[1], p[2]}});
    std::copy(q.begin(), q.end(), p);
    ++diag->boundary_nodes_projected;
  }
  if (moved.empty()) return;
  const Csr vert2cells = BuildVertexToCells(*mesh);
  for (const auto& [v, old] : moved) {
    bool bad = false;
    for (Id c : vert2cells.row(v)) bad = bad || ScaledJacobian(*mesh, c) <= 0;
    if (bad) {
      std::copy(old.begin(), old.end(), &mesh->coords[3 * static_cast<int64_t>(v)]);
      --diag->boundary_nodes_projected;
    }
  }
}

// The nodes a transition template made inside its cell (new nodes all of whose cells have one parent, and a
// parent that was not fully refined): free for the smoother. Input nodes, nodes on input facets shared by
// two parents and the fully refined cells' nodes stay, so the refined cells keep their regular shape and
// every child stays inside its parent.
std::vector<uint8_t> TemplateInnerNodes(const TemplateRefinement& t, Id parent_cells) {
  const int full = t.mesh.cell_type == CellType::kQuad4 ? 9 : 27;
  std::vector<int> children(parent_cells, 0);
  for (Id p : t.cell_parent) ++children[p];
  std::vector<Id> node_parent(t.mesh.nverts(), kNone);  // kNone: none yet; -2: several
  const int nv = t.mesh.verts_per_cell();
  for (Id c = 0; c < t.mesh.ncells(); ++c) {
    for (int k = 0; k < nv; ++k) {
      Id& p = node_parent[t.mesh.cell(c)[k]];
      p = p == kNone || p == t.cell_parent[c] ? t.cell_parent[c] : -2;
    }
  }
  std::vector<uint8_t> free(t.mesh.nverts(), 0);
  for (Id v = 0; v < t.mesh.nverts(); ++v) {
    free[v] = t.node_parent[v] == kNone && node_parent[v] >= 0 && children[node_parent[v]] != full;
  }
  return free;
}

}  // namespace

absl::StatusOr<RefineResult> Refine(const Mesh& mesh, const RefineOptions& options) {
  const Clock::time_point start = Clock::now();
  if (options.levels < 1 || options.levels > 8) {
    return absl::InvalidArgumentError(absl::StrCat("levels must be in 1..8, got ", options.levels));
  }
  Clock::time_point t0 = Clock::now();
  RefineResult result;
  RefineDiagnostics& diag = result.diagnostics;
  if (!options.input_validated) {
    absl::Status valid = CheckValid(mesh);
    if (!valid.ok()) return absl::InvalidArgumentError(absl::StrCat("invalid input mesh: ", valid.message()));
  }
  if (absl::Status s = ValidateSets(mesh, options.sets); !s.ok()) return s;
  for (const Field& field : options.fields) {
    if (absl::Status s = CheckField(field, mesh.nverts(), mesh.ncells()); !s.ok()) return s;
  }
  if (options.size_field) {
    if (absl::Status s = CheckSizeField(mesh, *options.size_field); !s.ok()) return s;
  }
  std::vector<uint8_t> mask;
  if (options.size_field) {
    std::vector<Id> identity(mesh.ncells());
    for (Id c = 0; c < mesh.ncells(); ++c) identity[c] = c;
    mask = TooLarge(*options.size_field, options.size_ratio, mesh, mesh, identity);
  } else {
    absl::StatusOr<std::vector<uint8_t>> selected = SelectRegion(mesh, options.region, options.threads);
    if (!selected.ok()) return selected.status();
    mask = *std::move(selected);
  }
  const std::vector<uint8_t> region1 = mask;
  diag.input_cells = mesh.ncells();
  diag.input_nodes = mesh.nverts();
  for (uint8_t m : mask) diag.region_cells_before += m;
  // Per-cell quality, carried through the levels: unchanged cells keep theirs, only new cells cost.
  std::vector<double> sj = ScaledJacobians(mesh, options.threads);
  {
    const QualitySummary q = Summarize(sj);
    diag.min_scaled_jacobian_before = q.min;
    diag.mean_scaled_jacobian_before = q.mean;
  }
  diag.timing.push_back({"select", Ms(t0)});

  // Levels.
  t0 = Clock::now();
  Mesh cur;  // the last level's output (level 1 reads `mesh` itself: no copy of the input)
  std::vector<Id> cell2in(mesh.ncells()), node2in(mesh.nverts());
  for (Id c = 0; c < mesh.ncells(); ++c) cell2in[c] = c;
  for (Id v = 0; v < mesh.nverts(); ++v) node2in[v] = v;
  std::vector<SideSet> side_sets = options.sets.side_sets;
  std::vector<uint8_t> last_free;  // the last level's template inner nodes
  for (int level = 0; level < options.levels; ++level) {
    if (options.should_stop && options.should_stop()) return absl::CancelledError("refinement cancelled");
    const Mesh& src = level == 0 ? mesh : cur;
    std::vector<Id> cells;
    for (Id c = 0; c < src.ncells(); ++c)
      if (mask[c]) cells.push_back(c);
    diag.level_region_cells.push_back(static_cast<int64_t>(cells.size()));
    if (cells.empty()) {
      diag.notes.push_back(level == 0 ? "the region selects no cell: nothing to refine"
                                      : absl::StrCat("level ", level + 1, ": no cell to refine"));
      break;
    }
    absl::StatusOr<TemplateRefinement> t =
        src.cell_type == CellType::kQuad4 ? RefineQuadCells(src, cells) : RefineHexCells(src, cells);
    if (!t.ok()) {
      // The cells and the mesh are valid here, so INVALID_ARGUMENT is the hex templates refusing a parent too
      // distorted for them (an inverted child): the level is backed out, as one leaving inverted cells is.
      if (!absl::IsInvalidArgument(t.status())) return t.status();
      diag.notes.push_back(absl::StrCat("level ", level + 1, " backed out: ", t.status().message()));
      break;
    }
    // A level that leaves a cell inverted is backed out (the templates on a very distorted cell).
    // An unchanged cell (its parent's very nodes: the templates keep node ids) keeps its quality.
    const int nv = src.verts_per_cell();
    std::vector<double> next_sj(t->mesh.ncells());
    Id inverted = 0;
    for (Id c = 0; c < t->mesh.ncells(); ++c) {
      const Id p = t->cell_parent[c];
      next_sj[c] = std::equal(t->mesh.cell(c), t->mesh.cell(c) + nv, src.cell(p)) ? sj[p] : ScaledJacobian(t->mesh, c);
      inverted += next_sj[c] <= 0;
    }
    if (inverted > 0) {
      diag.notes.push_back(absl::StrCat("level ", level + 1, " backed out: it would leave ", inverted,
                                        " inverted cells"));
      break;
    }
    std::vector<Id> next_cell2in(t->mesh.ncells()), next_node2in(t->mesh.nverts());
    std::vector<uint8_t> next_mask(t->mesh.ncells(), 0);
    for (Id c = 0; c < t->mesh.ncells(); ++c) {
      next_cell2in[c] = cell2in[t->cell_parent[c]];
      next_mask[c] = mask[t->cell_parent[c]];
    }
    for (Id v = 0; v < t->mesh.nverts(); ++v) {
      next_node2in[v] = t->node_parent[v] == kNone ? kNone : node2in[t->node_parent[v]];
    }
    RefineSideSets(*t, src.ncells(), &side_sets);
    if (options.smooth_templates) last_free = TemplateInnerNodes(*t, src.ncells());
    sj = std::move(next_sj);
    diag.cells_refined += t->cells_refined;
    diag.cells_templated += t->cells_templated;
    cur = std::move(t->mesh);
    cell2in = std::move(next_cell2in);
    node2in = std::move(next_node2in);
    mask = options.size_field ? TooLarge(*options.size_field, options.size_ratio, mesh, cur, cell2in)
                              : std::move(next_mask);
    ++diag.levels_run;
  }
  if (diag.levels_run == 0) cur = mesh;
  diag.timing.push_back({"templates", Ms(t0)});
  // The last level's templates only: smoothing every level's measured worse (0.30 / 0.37 against 0.17 / 0.16
  // min scaled Jacobian, two levels on the gmsh plates), as the next level's templates land on the smoothed
  // cells. The optimiser alone: the Laplacian sweeps gave the same minimum, slower.
  if (!last_free.empty()) {
    if (options.should_stop && options.should_stop()) return absl::CancelledError("refinement cancelled");
    t0 = Clock::now();
    SmoothOptions smooth;
    smooth.threads = options.threads;
    smooth.laplacian_sweeps = 0;
    smooth.optimize_below = 1.0;
    Smooth(&cur, last_free, smooth);
    for (Id c = 0; c < cur.ncells(); ++c) {
      const Id* v = cur.cell(c);
      if (std::any_of(v, v + cur.verts_per_cell(), [&](Id n) { return last_free[n] != 0; })) {
        sj[c] = ScaledJacobian(cur, c);
      }
    }
    diag.timing.push_back({"smooth", Ms(t0)});
  }

  // Boundary and checks.
  t0 = Clock::now();
  absl::StatusOr<std::vector<Id>> facet2opp = BuildFacetAdjacency(cur);
  if (!facet2opp.ok()) {
    return absl::InternalError(absl::StrCat("refined mesh is not conforming: ", facet2opp.status().message()));
  }
  diag.conforming_after = true;
  if (diag.levels_run > 0) {
    BoundaryModelOptions bopts;
    bopts.feature_angle_deg = options.feature_angle_deg;
    bopts.hausd = options.hausd;
    absl::StatusOr<BoundaryModel> model = BoundaryModel::Build(mesh, bopts);
    if (!model.ok()) return model.status();
    ProjectNewBoundaryNodes(*model, *facet2opp, node2in, &cur, &diag);
    if (diag.boundary_nodes_projected > 0) sj = ScaledJacobians(cur, options.threads);
  }
  {
    const QualitySummary q = Summarize(sj);
    diag.min_scaled_jacobian_after = q.min;
    diag.mean_scaled_jacobian_after = q.mean;
    for (double s : sj) diag.inverted_cells_after += s <= 0;
  }
  if (diag.inverted_cells_after > 0) {
    return absl::InternalError(absl::StrCat("refined mesh has ", diag.inverted_cells_after, " inverted cells"));
  }
  diag.timing.push_back({"boundary_and_checks", Ms(t0)});

  // Sets: side sets went level by level; input nodes keep their ids, so node sets are as given.
  t0 = Clock::now();
  result.sets = options.sets;
  result.sets.side_sets = std::move(side_sets);
  NormalizeSets(&result.sets);
  {
    CoarsenDiagnostics counts;
    ReportSetCounts(mesh, options.sets, cur, result.sets, &counts);
    diag.blocks = std::move(counts.blocks);
    diag.side_sets = std::move(counts.side_sets);
    diag.node_sets = std::move(counts.node_sets);
  }
  for (Id c = 0; c < cur.ncells(); ++c) diag.region_cells_after += region1[cell2in[c]];
  result.old_verts2new_verts.resize(mesh.nverts());
  for (Id v = 0; v < mesh.nverts(); ++v) result.old_verts2new_verts[v] = v;
  for (Id v = 0; v < cur.nverts(); ++v) {
    if (node2in[v] != kNone && node2in[v] != v) {
      return absl::InternalError(absl::StrCat("input node ", node2in[v], " did not keep its id (", v, ")"));
    }
  }
  if (!options.fields.empty()) {
    absl::StatusOr<FieldTransfer> transfer = FieldTransfer::Build(mesh, cur, result.old_verts2new_verts, cell2in);
    if (!transfer.ok()) return transfer.status();
    absl::StatusOr<std::vector<Field>> fields = TransferFields(*transfer, options.fields, &diag.field_reports);
    if (!fields.ok()) return fields.status();
    result.fields = *std::move(fields);
  }
  diag.timing.push_back({"sets_and_fields", Ms(t0)});

  diag.output_cells = cur.ncells();
  diag.output_nodes = cur.nverts();
  result.mesh = std::move(cur);
  result.new_cells2old_cells = std::move(cell2in);
  result.new_verts2old_verts = std::move(node2in);
  diag.total_ms = Ms(start);
  return result;
}

}  // namespace meshadapt::core
