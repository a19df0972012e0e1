// SPDX-License-Identifier: Apache-2.0
// The coarsening driver: region selection, levels of two passes (one chord family each), smoothing, the
// validity gate that backs out pairs leaving inverted cells, and the diagnostics.
#include "core/coarsen.h"

#include <algorithm>
#include <chrono>
#include <numeric>
#include <optional>
#include <set>

#include "absl/strings/str_cat.h"
#include "core/adjacency.h"
#include "core/hex_pass.h"
#include "core/quad_pass.h"
#include "core/quality.h"
#include "core/region.h"
#include "core/set_transfer.h"
#include "core/size_coarsen.h"
#include "core/smooth.h"
#include "core/status_macros.h"
#include "core/submesh.h"
#include "core/validate.h"

namespace meshadapt::core {
namespace {

using Clock = std::chrono::steady_clock;

// HEX8: how many times one pass may trim staircase steps out of its region and plan again. Once is best
// (sphere r = 0.3 in a 40^3 grid, kStepWeight 2: 1 -> -61%, 3 -> -53%, 6 -> -45%): the pairs whose bands
// still hold steps are left to the gate, and most of them smooth valid; each further round trims as many
// cells again.
constexpr int kMaxStepTrims = 1;

class StageTimer {
 public:
  explicit StageTimer(CoarsenDiagnostics* diag) : diag_(diag), last_(Clock::now()) {}
  void Lap(const std::string& stage) {
    const auto now = Clock::now();
    const double ms = std::chrono::duration<double, std::milli>(now - last_).count();
    last_ = now;
    for (StageTime& t : diag_->timing) {
      if (t.stage == stage) {
        t.ms += ms;
        return;
      }
    }
    diag_->timing.push_back({stage, ms});
  }

 private:
  CoarsenDiagnostics* diag_;
  Clock::time_point last_;
};

// Output cells "in the region": the selection rule for boxes, spheres and blocks (the same code as the
// input's), and for explicit cell lists the coarsened cells (survivors and transition) plus the listed
// cells left as they were (dropped by shaping or trimmed from a pass: `listed`, by input cell).
Id CountRegionCells(const Mesh& mesh, const Region& region, const std::vector<CellRole>& roles,
                    const std::vector<uint8_t>& listed, const std::vector<Id>& cell2input) {
  if (region.kind == Region::Kind::kCells) {
    Id n = 0;
    for (Id c = 0; c < mesh.ncells(); ++c) n += roles[c] != CellRole::kOutside || listed[cell2input[c]];
    return n;
  }
  const absl::StatusOr<std::vector<uint8_t>> mask = SelectRegion(mesh, region);
  return mask.ok() ? static_cast<Id>(std::count(mask->begin(), mask->end(), 1)) : 0;
}

// Nodes of region and transition cells, less block-interface nodes (the smoother keeps the mesh boundary
// but knows nothing of blocks, so interface nodes stay where the pipeline put them).
std::vector<uint8_t> FreeNodes(const Mesh& mesh, const std::vector<CellRole>& roles,
                               const std::vector<uint8_t>& locked) {
  std::vector<uint8_t> free(mesh.nverts(), 0);
  std::vector<int32_t> block(mesh.nverts(), 0);
  std::vector<uint8_t> seen(mesh.nverts(), 0), interface(mesh.nverts(), 0);
  for (Id c = 0; c < mesh.ncells(); ++c) {
    for (int i = 0; i < mesh.verts_per_cell(); ++i) {
      const Id v = mesh.cell(c)[i];
      if (roles[c] != CellRole::kOutside) free[v] = 1;
      if (seen[v] && block[v] != mesh.cell_blocks[c]) interface[v] = 1;
      seen[v] = 1;
      block[v] = mesh.cell_blocks[c];
    }
  }
  for (Id v = 0; v < mesh.nverts(); ++v) free[v] &= !interface[v] && !locked[v];
  return free;
}

}  // namespace

absl::StatusOr<CoarsenResult> Coarsen(const Mesh& mesh, const CoarsenOptions& options) {
  if (options.size_field) return CoarsenToSize(mesh, *options.size_field, options);
  const auto start = Clock::now();
  CoarsenResult result;
  CoarsenDiagnostics& diag = result.diagnostics;
  StageTimer timer(&diag);
  if (options.levels < 1) {
    return absl::InvalidArgumentError(absl::StrCat("levels must be at least 1, got ", options.levels));
  }
  RETURN_IF_ERROR(CheckValid(mesh));
  RETURN_IF_ERROR(ValidateSets(mesh, options.sets));
  ASSIGN_OR_RETURN(std::vector<uint8_t> mask, SelectRegion(mesh, options.region));
  diag.input_cells = mesh.ncells();
  diag.input_nodes = mesh.nverts();
  std::vector<CellRole> roles(mesh.ncells(), CellRole::kOutside);
  for (Id c = 0; c < mesh.ncells(); ++c) {
    if (mask[c]) roles[c] = CellRole::kRegion;
  }
  std::vector<Id> identity(mesh.ncells());
  std::iota(identity.begin(), identity.end(), 0);
  diag.region_cells_before = CountRegionCells(mesh, options.region, roles, mask, identity);
  {
    const QualitySummary q = Summarize(ScaledJacobians(mesh));
    diag.min_scaled_jacobian_before = q.min;
    diag.mean_scaled_jacobian_before = q.mean;
  }
  timer.Lap("select");

  Mesh work = mesh;
  MeshSets sets = options.sets;
  const bool has_sets = !sets.side_sets.empty() || !sets.node_sets.empty();
  const std::optional<SetGeometry> set_geometry =
      has_sets ? std::optional<SetGeometry>(std::in_place, mesh, sets) : std::nullopt;
  std::vector<Id> input2work(mesh.nverts()), work2input_cell(mesh.ncells());
  std::iota(input2work.begin(), input2work.end(), 0);
  std::iota(work2input_cell.begin(), work2input_cell.end(), 0);
  if (std::count(mask.begin(), mask.end(), 1) == 0) {
    diag.notes.push_back("the region selects no cells");
  } else {
    std::vector<uint8_t> locked(work.nverts(), 1);
    for (Id c = 0; c < work.ncells(); ++c) {
      if (mask[c]) {
        for (int i = 0; i < work.verts_per_cell(); ++i) locked[work.cell(c)[i]] = 0;
      }
    }
    if (has_sets) {
      const std::vector<uint8_t> ends = SetBoundaryNodes(work, sets);
      for (Id v = 0; v < work.nverts(); ++v) locked[v] |= ends[v];
    }
    bool shaped = false;
    for (int level = 0; level < options.levels; ++level) {
      bool any = false;
      int family_rank = 0;  // a hex pass that changed nothing makes the next one try another family
      const int families = mesh.cell_type == CellType::kHex8 ? 3 : 2;  // one pass per direction
      for (int family = 0; family < families; ++family) {
        const int runs_before = diag.passes_run;
        if (options.should_stop && options.should_stop()) return absl::CancelledError("coarsening cancelled");
        // Work on the region and the cells around it only: every cost below follows the region's size.
        std::vector<uint8_t> seed(work.ncells(), 0);
        for (Id c = 0; c < work.ncells(); ++c) seed[c] = roles[c] == CellRole::kRegion;
        const Submesh sub = ExtractNeighbourhood(work, seed);
        std::vector<CellRole> sub_roles(sub.mesh.ncells());
        for (Id c = 0; c < sub.mesh.ncells(); ++c) sub_roles[c] = roles[sub.sub2full_cell[c]];
        std::vector<uint8_t> sub_locked(sub.mesh.nverts());
        for (Id v = 0; v < sub.mesh.nverts(); ++v) sub_locked[v] = locked[sub.sub2full_vert[v]] || sub.vert_is_cut[v];
        timer.Lap("extract");
        std::vector<Id> sub_facet2opp;  // for shaping (the first pass; every HEX8 pass and trim)
        if (!shaped || mesh.cell_type == CellType::kHex8) {
          ASSIGN_OR_RETURN(sub_facet2opp, BuildFacetAdjacency(sub.mesh));
        }
        // No growth: cells outside the requested region that share no node with it must stay untouched.
        // `global`: the cells dropped leave the region of the later passes too.
        auto shape = [&](bool global) {
          std::vector<uint8_t> sub_mask(sub.mesh.ncells());
          for (Id c = 0; c < sub.mesh.ncells(); ++c) sub_mask[c] = sub_roles[c] == CellRole::kRegion;
          ShapeRegion(sub.mesh, sub_facet2opp, 0.0, &sub_mask);
          for (Id c = 0; c < sub.mesh.ncells(); ++c) {
            if (sub_roles[c] == CellRole::kRegion && !sub_mask[c]) {
              sub_roles[c] = CellRole::kOutside;
              if (global) roles[sub.sub2full_cell[c]] = CellRole::kOutside;
            }
          }
        };
        // HEX8: every pass, as a pass's survivors can touch themselves along an irregular edge too (seen on
        // octree transition templates); their pillow would be non-manifold.
        if (!shaped || mesh.cell_type == CellType::kHex8) {
          shape(true);
          shaped = true;
          timer.Lap("shape");
        }
        std::set<PairKey> banned;
        // HEX8: a pair must also leave no cell below this (half the input's worst cell, at most 0.2):
        // a barely valid hex transition is worse than no coarsening.
        const double quality_floor =
            mesh.cell_type == CellType::kHex8 ? std::clamp(0.5 * diag.min_scaled_jacobian_before, 0.0, 0.2) : 0.0;
        // HEX8: a family whose bands cross staircase steps (a round region) is passed over for the next
        // one; when no family is free of steps, the first such family runs on the region less the cells under
        // its steps (kMaxStepTrims rounds), and the gate backs out the pairs still left invalid. Trimmed cells
        // stay out of the later passes.
        std::vector<Id> first_steps;
        int first_steps_rank = 0, trims = 0;
        bool trimming = false;
        auto trim_steps = [&](const std::vector<Id>& cells) {
          for (Id c : cells) sub_roles[c] = CellRole::kOutside;
          shape(false);  // trimming can leave the region touching itself along an edge
          ++trims;
          trimming = true;
          banned.clear();
        };
        // Out of families: go back to the first one with steps, trimmed. False when there is none.
        auto fall_back_to_trim = [&]() {
          if (trimming || first_steps.empty()) return false;
          trim_steps(first_steps);
          family_rank = first_steps_rank;
          return true;
        };
        // Up to four tries per sheet family (each bans the pairs that left inverted cells), three families.
        for (int attempt = 0, family_attempts = 0; attempt < 12; ++attempt) {
          PassResult pass =
              mesh.cell_type == CellType::kHex8
                  ? RunHexPass(sub.mesh, sub_roles, sub_locked, banned, &diag, family_rank, trims < kMaxStepTrims)
                  : RunQuadPass(sub.mesh, sub_roles, sub_locked, banned, &diag);
          timer.Lap("pass");
          if (!pass.changed && !pass.step_cells.empty()) {
            // Neither counts as an attempt: no smoothing ran.
            --attempt;
            if (trimming) {
              trim_steps(pass.step_cells);
            } else {
              if (first_steps.empty()) {
                first_steps = std::move(pass.step_cells);
                first_steps_rank = family_rank;
              }
              ++family_rank;
              banned.clear();
              family_attempts = 0;
            }
            continue;
          }
          if (!pass.changed && pass.try_next_family) {
            ++family_rank;
            banned.clear();
            family_attempts = 0;
            continue;
          }
          if (!pass.changed && fall_back_to_trim()) {
            family_attempts = 0;
            continue;
          }
          if (!pass.changed) {
            for (std::string& note : pass.notes) {
              diag.notes.push_back(absl::StrCat("level ", level + 1, " pass ", family + 1, ": ", note));
            }
            break;
          }
          if (options.should_stop && options.should_stop()) return absl::CancelledError("coarsening cancelled");
          SmoothOptions smooth;
          smooth.should_stop = options.should_stop;
          // HEX8: the optimiser works on cells worse than (about) the input's worst, not on every poor input
          // cell of a poor mesh (gmsh's tet-to-hex subdivision has a mean of 0.5).
          if (mesh.cell_type == CellType::kHex8) {
            smooth.optimize_below = std::min(smooth.optimize_below, 0.9 * diag.min_scaled_jacobian_before);
          }
          Smooth(&pass.mesh, FreeNodes(pass.mesh, pass.cell_roles, pass.vert_locked), smooth);
          if (options.should_stop && options.should_stop()) return absl::CancelledError("coarsening cancelled");
          timer.Lap("smooth");
          // The gate: pairs whose nodes touch a cell left inverted (or, HEX8, below the floor) are banned and
          // the pass rerun.
          std::vector<uint8_t> bad_node(pass.mesh.nverts(), 0);
          bool inverted = false;
          for (Id c = 0; c < pass.mesh.ncells(); ++c) {
            if (ScaledJacobian(pass.mesh, c) > quality_floor) continue;
            inverted = true;
            for (int i = 0; i < pass.mesh.verts_per_cell(); ++i) bad_node[pass.mesh.cell(c)[i]] = 1;
          }
          const bool conforming = BuildFacetAdjacency(pass.mesh).ok();
          const int64_t removed = static_cast<int64_t>(sub.mesh.ncells()) - pass.mesh.ncells();
          if (!inverted && conforming && pass.other_families && 2 * removed < pass.planned_net) {
            // Most of the family's pairs were backed out: another family may do better on this mesh.
            ++family_rank;
            banned.clear();
            family_attempts = 0;
            continue;
          }
          if (!inverted && conforming && pass.mesh.ncells() >= sub.mesh.ncells()) {
            // The pillow cost more than the pairs removed: never leave more cells than were there.
            diag.notes.push_back(absl::StrCat("level ", level + 1, " pass ", family + 1, ": undone, it would go from ",
                                              sub.mesh.ncells(), " to ", pass.mesh.ncells(), " cells"));
            ++diag.passes_skipped;
            break;
          }
          // The set guard: a pass that would empty a side set or node set has the pairs near it backed out.
          std::optional<PassSets> carried;
          if (!inverted && conforming && has_sets) carried = CarrySetsThroughPass(work, sets, sub, pass, *set_geometry);
          const bool sets_ok = !carried || carried->emptied.empty();
          if (!inverted && conforming && sets_ok) {
            std::vector<CellRole> new_roles;
            std::vector<uint8_t> new_locked;
            // Locked marks nodes that belong to no cell of the user's region; cut nodes were locked only
            // for this pass.
            std::vector<uint8_t> result_locked(pass.mesh.nverts());
            for (Id v = 0; v < pass.mesh.nverts(); ++v) {
              const Id s = pass.vert2input[v];
              result_locked[v] =
                  s == kNone ? 0 : (sub.vert_is_cut[s] ? locked[sub.sub2full_vert[s]] : pass.vert_locked[v]);
            }
            std::vector<Id> full2out, result2out;
            Mesh stitched = Stitch(work, sub, pass.mesh, pass.vert2input, roles, pass.cell_roles, &new_roles, locked,
                                   result_locked, &new_locked, &full2out, &result2out);
            // Provenance through the pass: submesh nodes go through the pass's map, the others through the
            // stitch; cells through the submesh's cell map.
            std::vector<Id> full2sub(work.nverts(), kNone);
            for (Id v = 0; v < sub.mesh.nverts(); ++v) full2sub[sub.sub2full_vert[v]] = v;
            for (Id& w : input2work) {
              if (w == kNone) continue;
              if (full2out[w] != kNone || full2sub[w] == kNone) {
                w = full2out[w];
              } else {
                const Id r = pass.input2output[full2sub[w]];
                w = r == kNone ? kNone : result2out[r];
              }
            }
            std::vector<uint8_t> in_sub(work.ncells(), 0);
            for (Id c : sub.sub2full_cell) in_sub[c] = 1;
            std::vector<Id> next_cells;
            next_cells.reserve(stitched.ncells());
            for (Id c = 0; c < work.ncells(); ++c) {
              if (!in_sub[c]) next_cells.push_back(work2input_cell[c]);
            }
            for (Id c : pass.cell2input) next_cells.push_back(work2input_cell[sub.sub2full_cell[c]]);
            work2input_cell = std::move(next_cells);
            if (carried) sets = FinishPassSets(std::move(*carried), full2out, result2out);
            work = std::move(stitched);
            roles = std::move(new_roles);
            locked = std::move(new_locked);
            ++diag.passes_run;
            any = true;
            timer.Lap("stitch");
            break;
          }
          size_t before = banned.size();
          std::string reason = conforming ? "left inverted cells after smoothing" : "non-conforming result";
          if (!sets_ok) {
            reason = absl::StrCat("would empty ", carried->emptied[0]);
            for (Id v : carried->emptied_nodes) bad_node[v] = 1;
            ++diag.set_guard_backouts;
            diag.notes.push_back(absl::StrCat("level ", level + 1, " pass ", family + 1, ": pairs backed out, the pass ",
                                              reason));
          }
          for (const auto& [key, nodes] : pass.pair_nodes) {
            for (Id v : nodes) {
              if (bad_node[v] || !conforming) {
                banned.insert(key);
                break;
              }
            }
          }
          if (banned.size() == before) {
            for (const auto& [key, nodes] : pass.pair_nodes) banned.insert(key);
          }
          diag.operations_backed_out += static_cast<int64_t>(banned.size() - before);
          diag.backed_out[reason] += static_cast<int64_t>(banned.size() - before);
          timer.Lap("gate");
          if (++family_attempts == 4) {
            if (!pass.other_families && fall_back_to_trim()) {
              family_attempts = 0;
              continue;
            }
            if (!pass.other_families) break;
            ++family_rank;
            banned.clear();
            family_attempts = 0;
          }
        }
        family_rank = diag.passes_run > runs_before ? 0 : family_rank + 1;
      }
      if (!any) break;
      ++diag.levels_run;
    }
  }

  // Post-conditions: a failure here is a bug, never a silently wrong mesh.
  const absl::Status valid = CheckValid(work);
  if (!valid.ok()) return absl::InternalError(absl::StrCat("coarsening produced an invalid mesh: ", valid.message()));
  diag.conforming_after = true;
  const std::vector<double> q = ScaledJacobians(work);
  const QualitySummary summary = Summarize(q);
  diag.min_scaled_jacobian_after = summary.min;
  diag.mean_scaled_jacobian_after = summary.mean;
  diag.inverted_cells_after = static_cast<Id>(std::count_if(q.begin(), q.end(), [](double x) { return x <= 0; }));
  diag.output_cells = work.ncells();
  diag.output_nodes = work.nverts();
  diag.region_cells_after = CountRegionCells(work, options.region, roles, mask, work2input_cell);
  {
    const Csr vert2cells = BuildVertexToCells(work);
    std::vector<uint8_t> on_boundary(work.nverts(), 0);
    const std::vector<Id> facet2opp = BuildFacetAdjacency(work).value();
    for (Id f = 0; f < static_cast<Id>(facet2opp.size()); ++f) {
      if (facet2opp[f] != kNone) continue;
      Id fv[4];
      FacetVerts(work, f, fv);
      for (int i = 0; i < VertsPerFacet(work.cell_type); ++i) on_boundary[fv[i]] = 1;
    }
    const std::vector<uint8_t> changed = FreeNodes(work, roles, std::vector<uint8_t>(work.nverts(), 0));
    for (Id v = 0; v < work.nverts(); ++v) {
      if (changed[v] && !on_boundary[v]) ++diag.transition_valence[static_cast<int>(vert2cells.row(v).size())];
    }
  }
  timer.Lap("report");
  result.mesh = std::move(work);
  result.old_verts2new_verts = std::move(input2work);
  result.new_cells2old_cells = std::move(work2input_cell);
  ReportSetCounts(mesh, options.sets, result.mesh, sets, &diag);
  result.sets = std::move(sets);
  diag.total_ms = std::chrono::duration<double, std::milli>(Clock::now() - start).count();
  return result;
}

}  // namespace meshadapt::core
