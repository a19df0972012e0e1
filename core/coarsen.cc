// SPDX-License-Identifier: Apache-2.0
// The coarsening driver: region selection, levels of two passes (one chord family each), smoothing, the
// validity gate that backs out pairs leaving inverted cells, and the diagnostics.
#include "core/coarsen.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>
#include <numeric>
#include <optional>
#include <set>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "core/adjacency.h"
#include "core/boundary_model.h"
#include "core/coincident.h"
#include "core/hex_pass.h"
#include "core/level_progress.h"
#include "core/parallel.h"
#include "core/quad_method_choice.h"
#include "core/quad_pass.h"
#include "core/quad_simplify.h"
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

// The local engine's quality floor, and the quality a level's result needs to be acceptable (or the input's
// worst cell, when that is lower).
constexpr double kLocalQualityFloor = 0.3;
constexpr double kLocalRemoveFraction = 0.75;  // a local level's aim: edges twice as long, as a dual level

class StageTimer {
 public:
  explicit StageTimer(std::vector<StageTime>* timing) : timing_(timing), last_(Clock::now()) {}
  void Lap(const std::string& stage) {
    const auto now = Clock::now();
    const double ms = std::chrono::duration<double, std::milli>(now - last_).count();
    last_ = now;
    for (StageTime& t : *timing_) {
      if (t.stage == stage) {
        t.ms += ms;
        return;
      }
    }
    timing_->push_back({stage, ms});
  }

 private:
  std::vector<StageTime>* timing_;
  Clock::time_point last_;
};

// Output cells "in the region": the selection rule for boxes, spheres and blocks (the same code as the
// input's), and for explicit cell lists the coarsened cells (survivors and transition) plus the listed
// cells left as they were (dropped by shaping or trimmed from a pass: `listed`, by input cell).
Id CountRegionCells(const Mesh& mesh, const Region& region, const std::vector<CellRole>& roles,
                    const std::vector<uint8_t>& listed, const std::vector<Id>& cell2input, int threads) {
  if (region.kind == Region::Kind::kCells) {
    Id n = 0;
    for (Id c = 0; c < mesh.ncells(); ++c) n += roles[c] != CellRole::kOutside || listed[cell2input[c]];
    return n;
  }
  const absl::StatusOr<std::vector<uint8_t>> mask = SelectRegion(mesh, region, threads);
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

// Puts the boundary nodes a pass moved (merged nodes at a mean, not locked) back onto the input boundary.
void ProjectMovedBoundary(const BoundaryModel& model, const std::vector<uint8_t>& locked, Mesh* mesh) {
  const absl::StatusOr<std::vector<Id>> facet2opp = BuildFacetAdjacency(*mesh);
  if (!facet2opp.ok()) return;
  const std::vector<BoundaryClass> cls = model.Classify(*mesh, *facet2opp);
  for (Id v = 0; v < mesh->nverts(); ++v) {
    if (locked[v] || (cls[v].kind != BoundaryKind::kSmooth && cls[v].kind != BoundaryKind::kFeature)) continue;
    double* p = mesh->coords.data() + 3 * static_cast<int64_t>(v);
    const std::array<double, 3> q = model.Project(cls[v], p);
    std::copy(q.begin(), q.end(), p);
  }
}

// Nodes of boundary facets that left the input boundary by more than hausd (facets with a free node only).
bool MarkDeviating(const BoundaryModel& model, const Mesh& mesh, const std::vector<uint8_t>& free,
                   std::vector<uint8_t>* bad_node) {
  const absl::StatusOr<std::vector<Id>> facet2opp = BuildFacetAdjacency(mesh);
  if (!facet2opp.ok()) return false;
  const int fverts = VertsPerFacet(mesh.cell_type);
  std::vector<uint8_t> mask(facet2opp->size(), 0);
  Id fv[4];
  for (Id f = 0; f < static_cast<Id>(facet2opp->size()); ++f) {
    if ((*facet2opp)[f] != kNone) continue;
    FacetVerts(mesh, f, fv);
    for (int k = 0; k < fverts; ++k) mask[f] |= free[fv[k]];
  }
  std::vector<uint8_t> bad_facet;
  BoundaryDeviation(model, mesh, *facet2opp, mask, &bad_facet);
  bool any = false;
  for (Id f = 0; f < static_cast<Id>(bad_facet.size()); ++f) {
    if (!bad_facet[f]) continue;
    any = true;
    FacetVerts(mesh, f, fv);
    for (int k = 0; k < fverts; ++k) (*bad_node)[fv[k]] = 1;
  }
  return any;
}

// The mesh being coarsened and what the driver carries through every committed pass.
struct WorkState {
  // The mesh being coarsened: the input itself (`input`, not copied) until the first pass is committed,
  // then `own`. So a pass's peak memory does not hold a second copy of the whole mesh before it has to.
  const Mesh* input = nullptr;
  Mesh own;
  const Mesh& work() const { return input ? *input : own; }
  std::vector<CellRole> roles;
  std::vector<uint8_t> locked;  // nodes of no cell of the user's region, and set boundary nodes
  MeshSets sets;
  std::vector<Id> input2work, work2input_cell;
  // Work cells a committed pass handed back (any of their nodes may have moved); the others are input cells
  // as they were, so their quality and measure are the input's.
  std::vector<uint8_t> touched;
  // HEX8: of the passes the last dual level skipped for their pillow, the largest planned gain / pillow.
  double closest_miss = 0;
  // The last neighbourhood cut out of `work`, while no pass has been committed since: regions only shrink
  // between commits, so the next cut is taken out of this one instead of the whole mesh.
  std::shared_ptr<const Submesh> last_cut;
  // The first kept_nodes work nodes are input nodes no commit replaced (CoarsenResult::kept_nodes).
  Id kept_nodes = 0;
};

// What every pass of a run shares.
struct RunContext {
  const Mesh& input;
  const CoarsenOptions& options;
  bool has_sets;
  const std::optional<SetGeometry>& set_geometry;
  StageTimer* timer;
  const BoundaryModel& boundary;  // the input's boundary: dual passes may move boundary nodes within it
  LevelProgress* progress;
  double dual_share;  // of a level's work, the dual pass's (QUAD4 kAuto also runs local simplification)
  int threads;        // ResolveThreads(options.threads)
};

// The region and the cells around it, with their roles and locks: every cost of a pass follows its size.
// Every region cell is in s.last_cut (if set): every cell sharing a node with one is in it too, and a node
// is cut if a cell outside the inner cut uses it, inside the outer cut or beyond it, so the result is the
// one a cut out of the whole mesh gives (same cells and nodes, in the same order).
std::shared_ptr<const Submesh> ExtractRegion(WorkState* s, int threads, std::vector<CellRole>* sub_roles, std::vector<uint8_t>* sub_locked) {
  Submesh sub;
  if (s->last_cut) {
    const Submesh& outer = *s->last_cut;
    std::vector<uint8_t> seed(outer.mesh.ncells(), 0);
    for (Id c = 0; c < outer.mesh.ncells(); ++c) seed[c] = s->roles[outer.sub2full_cell[c]] == CellRole::kRegion;
    sub = ExtractNeighbourhood(outer.mesh, seed, threads);
    for (Id& c : sub.sub2full_cell) c = outer.sub2full_cell[c];
    for (Id v = 0; v < sub.mesh.nverts(); ++v) {
      const Id o = sub.sub2full_vert[v];
      sub.vert_is_cut[v] |= outer.vert_is_cut[o];
      sub.sub2full_vert[v] = outer.sub2full_vert[o];
    }
  } else {
    std::vector<uint8_t> seed(s->work().ncells(), 0);
    ParallelFor(s->work().ncells(), threads, [&](int64_t c) { seed[c] = s->roles[c] == CellRole::kRegion; });
    sub = ExtractNeighbourhood(s->work(), seed, threads);
  }
  const WorkState& state = *s;
  sub_roles->resize(sub.mesh.ncells());
  for (Id c = 0; c < sub.mesh.ncells(); ++c) (*sub_roles)[c] = state.roles[sub.sub2full_cell[c]];
  sub_locked->resize(sub.mesh.nverts());
  for (Id v = 0; v < sub.mesh.nverts(); ++v) {
    (*sub_locked)[v] = state.locked[sub.sub2full_vert[v]] || sub.vert_is_cut[v];
  }
  auto cut = std::make_shared<const Submesh>(std::move(sub));
  s->last_cut = cut;
  return cut;
}

// Puts an accepted pass's result back into the work mesh, with provenance, roles, locks and sets. The same
// numbering as Stitch (core/submesh.h: cells and nodes outside the submesh first, in their order, then the
// pass's), done in place: the mesh is not copied, so a pass costs a few linear sweeps and no second mesh.
void CommitPass(const Submesh& sub, const PassResult& pass, std::optional<PassSets> carried, WorkState* s) {
  // Read from src, written to dst: the same mesh (in place: every write goes to an index at most the one
  // read), or, at the first commit, the input and a new mesh.
  const Mesh& src = s->work();
  Mesh& dst = s->own;
  if (s->input) {
    dst.cell_type = src.cell_type;
    dst.coords.resize(src.coords.size());
    dst.cell2verts.resize(src.cell2verts.size());
    dst.cell_blocks.resize(src.cell_blocks.size());
  }
  const int k = src.verts_per_cell();
  const Id ncells = src.ncells(), nverts = src.nverts();
  // Locked marks nodes that belong to no cell of the user's region; cut nodes were locked only for this pass.
  std::vector<uint8_t> result_locked(pass.mesh.nverts());
  for (Id v = 0; v < pass.mesh.nverts(); ++v) {
    const Id o = pass.vert2input[v];
    result_locked[v] = o == kNone ? 0 : (sub.vert_is_cut[o] ? s->locked[sub.sub2full_vert[o]] : pass.vert_locked[v]);
  }
  std::vector<uint8_t> in_sub(ncells, 0);
  for (Id c : sub.sub2full_cell) in_sub[c] = 1;
  std::vector<Id> sub2input_cell(sub.sub2full_cell.size());
  for (size_t i = 0; i < sub2input_cell.size(); ++i) sub2input_cell[i] = s->work2input_cell[sub.sub2full_cell[i]];
  // Full nodes that survive: those of cells outside the submesh (cut nodes among them).
  std::vector<Id> full2out(nverts, kNone);
  for (Id c = 0; c < ncells; ++c) {
    if (in_sub[c]) continue;
    for (int i = 0; i < k; ++i) full2out[src.cell(c)[i]] = 0;
  }
  Id n = 0, kept = 0;
  for (Id v = 0; v < nverts; ++v) {
    if (full2out[v] == kNone) continue;
    full2out[v] = n;
    const auto from = src.coords.begin() + 3 * static_cast<int64_t>(v);
    std::copy(from, from + 3, dst.coords.begin() + 3 * static_cast<int64_t>(n));
    s->locked[n] = s->locked[v];
    kept += v < s->kept_nodes;
    ++n;
  }
  s->kept_nodes = kept;
  // Result nodes that continue a cut node take its id; the others are new.
  std::vector<Id> result2out(pass.mesh.nverts());
  dst.coords.resize(3 * static_cast<size_t>(n));
  s->locked.resize(n);
  for (Id r = 0; r < pass.mesh.nverts(); ++r) {
    const Id o = pass.vert2input[r];
    if (o != kNone && sub.vert_is_cut[o]) {
      result2out[r] = full2out[sub.sub2full_vert[o]];
      continue;
    }
    result2out[r] = n++;
    s->locked.push_back(result_locked[r]);
    const auto at = pass.mesh.coords.begin() + 3 * static_cast<int64_t>(r);
    dst.coords.insert(dst.coords.end(), at, at + 3);
  }
  Id m = 0;
  for (Id c = 0; c < ncells; ++c) {
    if (in_sub[c]) continue;
    for (int i = 0; i < k; ++i) dst.cell2verts[k * static_cast<int64_t>(m) + i] = full2out[src.cell(c)[i]];
    dst.cell_blocks[m] = src.cell_blocks[c];
    s->roles[m] = s->roles[c];
    s->work2input_cell[m] = s->work2input_cell[c];
    s->touched[m] = s->touched[c];
    ++m;
  }
  s->input = nullptr;  // src is no longer read
  dst.cell2verts.resize(k * static_cast<size_t>(m));
  dst.cell_blocks.resize(m);
  s->roles.resize(m);
  s->work2input_cell.resize(m);
  s->touched.resize(m);
  for (Id c = 0; c < pass.mesh.ncells(); ++c) {
    for (int i = 0; i < k; ++i) dst.cell2verts.push_back(result2out[pass.mesh.cell(c)[i]]);
    dst.cell_blocks.push_back(pass.mesh.cell_blocks[c]);
    s->roles.push_back(pass.cell_roles[c]);
    s->work2input_cell.push_back(sub2input_cell[pass.cell2input[c]]);
    s->touched.push_back(1);
  }
  // Provenance through the pass: submesh nodes go through the pass's map, the others through the stitch.
  std::vector<Id> full2sub(nverts, kNone);
  for (Id v = 0; v < sub.mesh.nverts(); ++v) full2sub[sub.sub2full_vert[v]] = v;
  for (Id& w : s->input2work) {
    if (w == kNone) continue;
    if (full2out[w] != kNone || full2sub[w] == kNone) {
      w = full2out[w];
    } else {
      const Id r = pass.input2output[full2sub[w]];
      w = r == kNone ? kNone : result2out[r];
    }
  }
  if (carried) s->sets = FinishPassSets(std::move(*carried), full2out, result2out);
  s->last_cut.reset();
}

// No growth: cells outside the requested region that share no node with it must stay untouched.
absl::Status ShapeInitialRegion(WorkState* s, int threads) {
  std::vector<CellRole> sub_roles;
  std::vector<uint8_t> sub_locked;
  const std::shared_ptr<const Submesh> cut = ExtractRegion(s, threads, &sub_roles, &sub_locked);
  const Submesh& sub = *cut;
  std::vector<uint8_t> sub_mask(sub.mesh.ncells());
  for (Id c = 0; c < sub.mesh.ncells(); ++c) sub_mask[c] = sub_roles[c] == CellRole::kRegion;
  ASSIGN_OR_RETURN(std::vector<Id> facet2opp, BuildFacetAdjacency(sub.mesh));
  ShapeRegion(sub.mesh, facet2opp, 0.0, &sub_mask);
  for (Id c = 0; c < sub.mesh.ncells(); ++c) {
    if (sub_roles[c] == CellRole::kRegion && !sub_mask[c]) s->roles[sub.sub2full_cell[c]] = CellRole::kOutside;
  }
  return absl::OkStatus();
}

// One level of the dual method: one pass per chord / sheet family, each with its validity gate (pairs
// leaving inverted cells are banned and the pass rerun). Returns whether any pass was kept.
absl::StatusOr<bool> RunDualLevel(const RunContext& ctx, int level, WorkState* s, CoarsenDiagnostics& diag) {
  const Mesh& mesh = ctx.input;
  const CoarsenOptions& options = ctx.options;
  StageTimer& timer = *ctx.timer;
  bool any = false;
  s->closest_miss = 0;
  int family_rank = 0;  // a hex pass that changed nothing makes the next one try another family
  const int families = mesh.cell_type == CellType::kHex8 ? 3 : 2;  // one pass per direction
  for (int family = 0; family < families; ++family) {
    const int runs_before = diag.passes_run;
    if (options.should_stop && options.should_stop()) return absl::CancelledError("coarsening cancelled");
    std::vector<CellRole> sub_roles;
    std::vector<uint8_t> sub_locked;
    const std::shared_ptr<const Submesh> cut = ExtractRegion(s, ctx.threads, &sub_roles, &sub_locked);
    const Submesh& sub = *cut;
    timer.Lap("extract");
    // No growth: cells outside the requested region that share no node with it must stay untouched.
    // `global`: the cells dropped leave the region of the later passes too.
    std::vector<Id> sub_facet2opp;
    auto shape = [&](bool global) {
      std::vector<uint8_t> sub_mask(sub.mesh.ncells());
      for (Id c = 0; c < sub.mesh.ncells(); ++c) sub_mask[c] = sub_roles[c] == CellRole::kRegion;
      ShapeRegion(sub.mesh, sub_facet2opp, 0.0, &sub_mask);
      for (Id c = 0; c < sub.mesh.ncells(); ++c) {
        if (sub_roles[c] == CellRole::kRegion && !sub_mask[c]) {
          sub_roles[c] = CellRole::kOutside;
          if (global) s->roles[sub.sub2full_cell[c]] = CellRole::kOutside;
        }
      }
    };
    // HEX8: every pass, as a pass's survivors can touch themselves along an irregular edge too (seen on
    // octree transition templates); their pillow would be non-manifold.
    if (mesh.cell_type == CellType::kHex8) {
      ASSIGN_OR_RETURN(sub_facet2opp, BuildFacetAdjacency(sub.mesh));
      shape(true);
      timer.Lap("shape");
    }
    std::set<PairKey> banned;
    const BoundaryModel& boundary = ctx.boundary;
    // A pair must also leave no cell below this (half the input's worst cell, at most 0.2 for hexes and
    // 0.3 for quads): a barely valid transition is worse than no coarsening. (QUAD4: where a curved
    // boundary lets two boundary edges of one quad meet at almost 180 degrees, the cell is valid but flat.)
    const double quality_floor =
        std::clamp(0.5 * diag.min_scaled_jacobian_before, 0.0, mesh.cell_type == CellType::kHex8 ? 0.2 : 0.3);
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
    // Up to four tries per sheet family (each bans the pairs that left inverted cells), three families;
    // tries that only left the boundary too far from the input's are not counted (up to 24 tries in all).
    for (int attempt = 0, family_attempts = 0; attempt < 24; ++attempt) {
      PassResult pass = mesh.cell_type == CellType::kHex8
                            ? RunHexPass(sub.mesh, sub_roles, sub_locked, banned, &diag, family_rank, &boundary,
                                         trims < kMaxStepTrims)
                            : RunQuadPass(sub.mesh, sub_roles, sub_locked, banned, &diag, &boundary);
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
        if (pass.skipped_pillow > 0) {
          s->closest_miss = std::max(s->closest_miss, static_cast<double>(pass.skipped_gain) /
                                                          static_cast<double>(pass.skipped_pillow));
        }
        for (std::string& note : pass.notes) {
          diag.notes.push_back(absl::StrCat("level ", level + 1, " pass ", family + 1, ": ", note));
        }
        break;
      }
      if (options.should_stop && options.should_stop()) return absl::CancelledError("coarsening cancelled");
      ProjectMovedBoundary(boundary, pass.vert_locked, &pass.mesh);
      SmoothOptions smooth;
      smooth.should_stop = options.should_stop;
      smooth.boundary = &boundary;
      smooth.threads = ctx.threads;
      // HEX8: the optimiser works on cells worse than (about) the input's worst, not on every poor input
      // cell of a poor mesh (gmsh's tet-to-hex subdivision has a mean of 0.5).
      if (mesh.cell_type == CellType::kHex8) {
        smooth.optimize_below = std::min(smooth.optimize_below, 0.9 * diag.min_scaled_jacobian_before);
      }
      const std::vector<uint8_t> free_nodes = FreeNodes(pass.mesh, pass.cell_roles, pass.vert_locked);
      Smooth(&pass.mesh, free_nodes, smooth);
      if (options.should_stop && options.should_stop()) return absl::CancelledError("coarsening cancelled");
      timer.Lap("smooth");
      // The gate: pairs whose nodes touch a cell left inverted (or, HEX8, below the floor) are banned and
      // the pass rerun.
      std::vector<uint8_t> bad_node(pass.mesh.nverts(), 0);
      bool inverted = false;
      const std::vector<double> pass_quality = ScaledJacobians(pass.mesh, ctx.threads);
      for (Id c = 0; c < pass.mesh.ncells(); ++c) {
        if (pass_quality[c] > quality_floor) continue;
        inverted = true;
        for (int i = 0; i < pass.mesh.verts_per_cell(); ++i) bad_node[pass.mesh.cell(c)[i]] = 1;
      }
      // Boundary facets further than hausd from the input boundary count as bad cells do. Their nodes are
      // the free ones and those merged (not locked).
      std::vector<uint8_t> moved(pass.mesh.nverts());
      for (Id v = 0; v < pass.mesh.nverts(); ++v) moved[v] = free_nodes[v] || !pass.vert_locked[v];
      const bool deviates = !inverted && MarkDeviating(boundary, pass.mesh, moved, &bad_node);
      inverted |= deviates;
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
      if (!inverted && conforming && ctx.has_sets) {
        carried = CarrySetsThroughPass(s->work(), s->sets, sub, pass, *ctx.set_geometry);
      }
      const bool sets_ok = !carried || carried->emptied.empty();
      if (!inverted && conforming && sets_ok) {
        CommitPass(sub, pass, std::move(carried), s);
        diag.doublets_removed += pass.doublets_removed;
        ++diag.passes_run;
        any = true;
        timer.Lap("stitch");
        break;
      }
      size_t before = banned.size();
      std::string reason = !conforming ? "non-conforming result"
                           : deviates  ? "moved the boundary more than hausd"
                                       : "left inverted cells after smoothing";
      if (conforming && !deviates && !pass.doublet_nodes.empty()) {
        // HEX8: cells below the floor at the hex doublets the pass pillowed (core/hex_doublet.h).
        std::vector<uint8_t> at_doublet(pass.mesh.nverts(), 0);
        for (Id v : pass.doublet_nodes) at_doublet[v] = 1;
        for (Id c = 0; c < pass.mesh.ncells(); ++c) {
          const Id* cv = pass.mesh.cell(c);
          if (std::any_of(cv, cv + 8, [&](Id v) { return at_doublet[v] != 0; }) &&
              ScaledJacobian(pass.mesh, c) <= quality_floor) {
            reason = "left a hex doublet below the floor after smoothing";
            break;
          }
        }
      }
      if (!sets_ok) {
        reason = absl::StrCat("would empty ", carried->emptied[0]);
        for (Id v : carried->emptied_nodes) bad_node[v] = 1;
        ++diag.set_guard_backouts;
        diag.notes.push_back(
            absl::StrCat("level ", level + 1, " pass ", family + 1, ": pairs backed out, the pass ", reason));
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
      // Backing out what left the boundary is cheap and exact (the facets are known): only inverted or
      // non-conforming results use up a family's four tries.
      if (!(deviates && conforming) && ++family_attempts == 4) {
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
    ctx.progress->Step(ctx.dual_share * (family + 1) / families);
  }
  return any;
}

// HEX8 region trimming: a thin layer of region cells along one side of the region (a layer of another cell
// size, transition templates cut by the region's edge) adds pillow faces its sheets do not pay back, and
// can keep every family of the region from paying; on a round region the gate backs out the pairs that
// meet its outermost cells (a sphere through an extruded plate, where the layers' cross-sections differ).
// When a level removed less than kTrimBelow of its region cells and a skipped family came within kTrimMiss
// of paying, or it removed less than kTrimBackedOutBelow and the gate backed out pairs (a sphere r = 0.7
// through the 8-layer plate_hole_hex.msh: 0% -> -18.2%), the level is run again with one or two layers of
// region cells peeled off each of the six sides (two even where one did not help: on the octree box of
// HexRegionTest.OctreeTransitionMesh the first coarse layer alone gains little, both together most); the
// run removing the most cells is kept. Peeled cells stay as they are (outside for the later levels too), so
// locality holds for the region coarsened. Only regions up to kTrimMaxRegion cells are tried (the trials
// cost up to twelve more levels, and the level keeps a copy of the work state to restart from).
constexpr double kTrimBelow = 0.3, kTrimMiss = 0.75, kTrimBackedOutBelow = 0.1;
constexpr int64_t kTrimMaxRegion = 20000;

// The region cells of `s` in the first `layers` layers on one side (axis 0-2, side 0: low, 1: high): cells
// with a node on the extreme plane of the region's nodes, repeatedly.
std::vector<Id> PeelLayers(const WorkState& s, int axis, int side, int layers) {
  const Mesh& m = s.work();
  std::vector<uint8_t> in(m.ncells());
  for (Id c = 0; c < m.ncells(); ++c) in[c] = s.roles[c] == CellRole::kRegion;
  auto coord = [&](Id v) { return m.coords[3 * static_cast<int64_t>(v) + axis] * (side == 0 ? -1.0 : 1.0); };
  std::vector<Id> peeled;
  for (int layer = 0; layer < layers; ++layer) {
    double ext = -std::numeric_limits<double>::infinity(), lo = std::numeric_limits<double>::infinity();
    for (Id c = 0; c < m.ncells(); ++c) {
      if (!in[c]) continue;
      for (int k = 0; k < 8; ++k) {
        ext = std::max(ext, coord(m.cell(c)[k]));
        lo = std::min(lo, coord(m.cell(c)[k]));
      }
    }
    if (!(ext > lo)) break;
    const double tol = 1e-9 * (ext - lo);
    for (Id c = 0; c < m.ncells(); ++c) {
      if (!in[c]) continue;
      bool touches = false;
      for (int k = 0; k < 8; ++k) touches |= coord(m.cell(c)[k]) >= ext - tol;
      if (touches) {
        in[c] = 0;
        peeled.push_back(c);
      }
    }
  }
  return peeled;
}

// Runs the trims after a HEX8 level left `*s` (from `start`, with `start_diag`); replaces *s and *diag
// with the best trimmed run when it removes more cells. Returns whether the kept level changed anything.
absl::StatusOr<bool> TryTrimmedLevels(const RunContext& ctx, int level, const WorkState& start,
                                      const CoarsenDiagnostics& start_diag, bool any, WorkState* s,
                                      CoarsenDiagnostics* diag) {
  const int64_t region = std::count(start.roles.begin(), start.roles.end(), CellRole::kRegion);
  const Id removed = start.work().ncells() - s->work().ncells();
  // Pairs the gate backed out at a round region's edge (staircase or doublet cells) count as a near miss
  // when the level removed almost nothing (a sphere r = 0.5 in plate_hole_hex.msh, -21% untrimmed: no trim
  // removed more, and the trials took 27.6 s CPU instead of 2.4 s).
  const bool backed_out = diag->operations_backed_out > start_diag.operations_backed_out &&
                          removed < kTrimBackedOutBelow * static_cast<double>(region);
  if (region == 0 || (s->closest_miss < kTrimMiss && !backed_out) ||
      removed >= kTrimBelow * static_cast<double>(region)) {
    return any;
  }
  static constexpr const char* kSides[3][2] = {{"low x", "high x"}, {"low y", "high y"}, {"low z", "high z"}};
  std::optional<WorkState> best;
  std::optional<CoarsenDiagnostics> best_diag;
  Id best_removed = removed;
  std::string best_what;
  for (int axis = 0; axis < 3; ++axis) {
    for (int side = 0; side < 2; ++side) {
      for (int layers = 1; layers <= 2; ++layers) {
        const std::vector<Id> peeled = PeelLayers(start, axis, side, layers);
        if (peeled.empty() || static_cast<int64_t>(peeled.size()) >= region) continue;
        WorkState trial = start;
        for (Id c : peeled) trial.roles[c] = CellRole::kOutside;
        CoarsenDiagnostics trial_diag = start_diag;
        ASSIGN_OR_RETURN(const bool trial_any, RunDualLevel(ctx, level, &trial, trial_diag));
        const Id trial_removed = start.work().ncells() - trial.work().ncells();
        if (!trial_any || trial_removed <= best_removed) continue;
        best_removed = trial_removed;
        best_what = absl::StrCat(layers, layers == 1 ? " layer" : " layers", " of ", peeled.size(),
                                 " region cells at its ", kSides[axis][side], " side");
        best = std::move(trial);
        best_diag = std::move(trial_diag);
      }
    }
  }
  if (!best) return any;
  std::vector<StageTime> timing = std::move(diag->timing);  // the timer writes to *diag's
  *s = *std::move(best);
  *diag = *std::move(best_diag);
  diag->timing = std::move(timing);
  diag->notes.push_back(absl::StrCat("level ", level + 1, ": region trimmed by ", best_what, ": ", best_removed,
                                     " cells removed against ", removed, " untrimmed"));
  return true;
}

// One level of local quad simplification (core/quad_simplify.h): one pass, the driver's smoothing and the
// same gate and set guard as a dual pass, but a failing gate drops the pass (its operations were each
// checked already). Returns whether it was kept.
absl::StatusOr<bool> RunLocalLevel(const RunContext& ctx, int level, WorkState* s, CoarsenDiagnostics& diag) {
  const CoarsenOptions& options = ctx.options;
  StageTimer& timer = *ctx.timer;
  if (options.should_stop && options.should_stop()) return absl::CancelledError("coarsening cancelled");
  std::vector<CellRole> sub_roles;
  std::vector<uint8_t> sub_locked;
  const std::shared_ptr<const Submesh> cut = ExtractRegion(s, ctx.threads, &sub_roles, &sub_locked);
  const Submesh& sub = *cut;
  timer.Lap("extract");
  QuadSimplifyOptions simplify;
  simplify.should_stop = options.should_stop;
  simplify.quality_floor = kLocalQualityFloor;
  simplify.remove_fraction = kLocalRemoveFraction;
  simplify.boundary = &ctx.boundary;
  if (options.local_target_sizes) {
    simplify.remove_fraction = 1.0;  // the targets say where to stop
    simplify.target_sizes.resize(sub.mesh.ncells());
    for (Id c = 0; c < sub.mesh.ncells(); ++c) {
      simplify.target_sizes[c] = (*options.local_target_sizes)[s->work2input_cell[sub.sub2full_cell[c]]];
    }
  }
  PassResult pass = RunQuadSimplify(sub.mesh, sub_roles, sub_locked, simplify, &diag);
  timer.Lap("local");
  const std::string prefix = absl::StrCat("level ", level + 1, " local: ");
  for (const std::string& note : pass.notes) diag.notes.push_back(prefix + note);
  if (!pass.changed) return false;
  if (options.should_stop && options.should_stop()) return absl::CancelledError("coarsening cancelled");
  SmoothOptions smooth;
  smooth.should_stop = options.should_stop;
  smooth.boundary = &ctx.boundary;
  smooth.threads = ctx.threads;
  const std::vector<uint8_t> free_nodes = FreeNodes(pass.mesh, pass.cell_roles, pass.vert_locked);
  Smooth(&pass.mesh, free_nodes, smooth);
  if (options.should_stop && options.should_stop()) return absl::CancelledError("coarsening cancelled");
  timer.Lap("smooth");
  // The same hausd gate as a dual pass (each operation kept its boundary edges within hausd; smoothing may
  // not have): the pass is dropped if a boundary facet with a moved node left the band.
  std::vector<uint8_t> moved(pass.mesh.nverts()), bad_node(pass.mesh.nverts(), 0);
  for (Id v = 0; v < pass.mesh.nverts(); ++v) moved[v] = free_nodes[v] || !pass.vert_locked[v];
  if (MarkDeviating(ctx.boundary, pass.mesh, moved, &bad_node)) {
    diag.notes.push_back(prefix + "undone, it moved the boundary more than hausd");
    ++diag.operations_backed_out;
    diag.backed_out["local simplification moved the boundary more than hausd"] += 1;
    return false;
  }
  bool inverted = false;
  for (Id c = 0; c < pass.mesh.ncells() && !inverted; ++c) inverted = ScaledJacobian(pass.mesh, c) <= 0;
  if (inverted || !BuildFacetAdjacency(pass.mesh).ok()) {
    diag.notes.push_back(prefix + "undone, it left an invalid cell");
    ++diag.operations_backed_out;
    diag.backed_out["local simplification left an invalid cell"] += 1;
    return false;
  }
  std::optional<PassSets> carried;
  if (ctx.has_sets) carried = CarrySetsThroughPass(s->work(), s->sets, sub, pass, *ctx.set_geometry);
  if (carried && !carried->emptied.empty()) {
    diag.notes.push_back(absl::StrCat(prefix, "undone, it would empty ", carried->emptied[0]));
    ++diag.set_guard_backouts;
    return false;
  }
  CommitPass(sub, pass, std::move(carried), s);
  ++diag.passes_run;
  timer.Lap("stitch");
  return true;
}

int64_t CountNonOutside(const std::vector<CellRole>& roles) {
  return std::count_if(roles.begin(), roles.end(), [](CellRole r) { return r != CellRole::kOutside; });
}

// The worst cell a pass handed back (1 if none). Only compared with a threshold at most the input's worst
// cell, which the other (input) cells cannot be below, so the decision is that of the whole mesh's minimum.
double MinQuality(const WorkState& s, int threads) {
  std::vector<double> chunk_min(NumChunks(s.work().ncells()), 1.0);
  ParallelForChunks(s.work().ncells(), threads, [&](int64_t chunk, int64_t begin, int64_t end) {
    for (int64_t c = begin; c < end; ++c) {
      if (s.touched[c]) chunk_min[chunk] = std::min(chunk_min[chunk], ScaledJacobian(s.work(), static_cast<Id>(c)));
    }
  });
  return chunk_min.empty() ? 1.0 : *std::min_element(chunk_min.begin(), chunk_min.end());
}

// kAuto, QUAD4: on an unstructured region (core/quad_method_choice.h) local simplification runs alone: there
// the dual pass, whose pillow such regions do not pay for, never came within 10% of it on a test case.
// Returns whether its result was kept (else the state is as it was, and the driver runs both methods).
absl::StatusOr<bool> RunLocalFirst(const RunContext& ctx, int level, double acceptable, WorkState* s,
                                   CoarsenDiagnostics& diag) {
  const RegionIrregularity irregular = MeasureRegionIrregularity(s->work(), s->roles);
  if (irregular.interior_nodes < kUnstructuredMinNodes || irregular.share() <= kUnstructuredIrregularShare) {
    return false;
  }
  const int64_t level_cells = CountNonOutside(s->roles);
  const Id cells_before = s->work().ncells();
  WorkState local_state = *s;
  CoarsenDiagnostics local_diag = diag;
  ASSIGN_OR_RETURN(const bool any, RunLocalLevel(ctx, level, &local_state, local_diag));
  if (!any || MinQuality(local_state, ctx.threads) < acceptable) return false;
  std::vector<StageTime> timing = std::move(diag.timing);
  diag = std::move(local_diag);
  diag.timing = std::move(timing);
  *s = std::move(local_state);
  diag.level_methods.push_back("local");
  diag.notes.push_back(absl::StrFormat(
      "level %d: local simplification (-%.0f%%); the dual pass not run (an unstructured region: %.0f%% of its "
      "interior nodes are irregular)",
      level + 1, 100.0 * static_cast<double>(cells_before - s->work().ncells()) / static_cast<double>(level_cells),
      100 * irregular.share()));
  return true;
}

}  // namespace

namespace {

// ReportBoundary; measures (may be null: computed here): the input's and the output's MeshMeasure.
void ReportBoundaryImpl(const BoundaryModel& model, const Mesh& input, const Mesh& output,
                        const std::vector<Id>& input2output, CoarsenDiagnostics* diag,
                        const std::vector<Id>* output_facet2opp, const std::vector<uint8_t>* changed_cells,
                        const Mesh* facet_mesh, const std::array<double, 2>* measures) {
  CoarsenDiagnostics::Boundary& b = diag->boundary;
  b = {};
  const Mesh& fmesh = facet_mesh ? *facet_mesh : output;
  std::optional<absl::StatusOr<std::vector<Id>>> own;
  if (!output_facet2opp) {
    own.emplace(BuildFacetAdjacency(fmesh));
    if (!own->ok()) return;
  }
  const std::vector<Id>& facet2opp = output_facet2opp ? *output_facet2opp : **own;
  std::vector<uint8_t> mask;  // empty: every boundary facet
  if (changed_cells) {
    const int nf = FacetsPerCell(output.cell_type);
    mask.resize(facet2opp.size());
    for (Id f = 0; f < static_cast<Id>(mask.size()); ++f) mask[f] = (*changed_cells)[f / nf];
  }
  const Deviation dev = BoundaryDeviation(model, fmesh, facet2opp, mask, nullptr);
  b.max_deviation = dev.max;
  b.max_deviation_ratio = dev.max_ratio;
  b.measure_before = measures ? (*measures)[0] : MeshMeasure(input);
  b.measure_after = measures ? (*measures)[1] : MeshMeasure(output);
  b.smooth_parts = model.nparts();
  b.feature_curves = model.ncurves();
  for (Id v = 0; v < input.nverts(); ++v) {
    const BoundaryClass c = model.InputClass(v);
    const Id w = input2output[v];
    if (c.kind != BoundaryKind::kCorner && c.kind != BoundaryKind::kFeature) continue;
    const double* p = input.coords.data() + 3 * static_cast<int64_t>(v);
    const double* q = w == kNone ? nullptr : output.coords.data() + 3 * static_cast<int64_t>(w);
    const bool same = q && std::equal(p, p + 3, q);
    if (c.kind == BoundaryKind::kCorner) {
      ++b.corners;
      b.corners_kept += same;
    } else {
      // Still on its curve (it may have slid along it).
      ++b.feature_nodes;
      if (same) {
        ++b.feature_nodes_kept;
      } else if (q) {
        const std::array<double, 3> on = model.Project(c, q);
        const double d = std::hypot(on[0] - q[0], on[1] - q[1], on[2] - q[2]);
        b.feature_nodes_kept += d <= 1e-9 * std::max(1.0, model.LocalSize(q));
      }
    }
  }
}

}  // namespace

void ReportBoundary(const BoundaryModel& model, const Mesh& input, const Mesh& output,
                    const std::vector<Id>& input2output, CoarsenDiagnostics* diag,
                    const std::vector<Id>* output_facet2opp, const std::vector<uint8_t>* changed_cells,
                    const Mesh* facet_mesh) {
  ReportBoundaryImpl(model, input, output, input2output, diag, output_facet2opp, changed_cells, facet_mesh, nullptr);
}

absl::StatusOr<CoarsenResult> Coarsen(const Mesh& mesh, const CoarsenOptions& options) {
  if (options.size_field) return CoarsenToSize(mesh, *options.size_field, options);
  const auto start = Clock::now();
  CoarsenResult result;
  CoarsenDiagnostics& diag = result.diagnostics;
  StageTimer timer(&diag.timing);
  if (options.levels < 1) {
    return absl::InvalidArgumentError(absl::StrCat("levels must be at least 1, got ", options.levels));
  }
  LevelProgress progress(options.on_progress, options.levels);
  const int threads = ResolveThreads(options.threads);
  if (!options.input_validated) {
    ValidationReport check;
    check.threads = threads;
    RETURN_IF_ERROR(CheckValid(mesh, &check));
  }
  // What the caller's Validate computed already, when it is this mesh's.
  const ValidationReport* validation =
      options.input_validated && options.validation &&
              options.validation->cell_quality.size() == static_cast<size_t>(mesh.ncells()) &&
              (options.validation->coincident.pairs == 0 ||
               options.validation->coincident.vert_is_coincident.size() == static_cast<size_t>(mesh.nverts()))
          ? options.validation.get()
          : nullptr;
  RETURN_IF_ERROR(ValidateSets(mesh, options.sets));
  std::optional<BoundaryModel> own_model;
  if (!options.boundary_model) {
    ASSIGN_OR_RETURN(own_model, BoundaryModel::Build(mesh, {.feature_angle_deg = options.feature_angle_deg,
                                                            .hausd = options.hausd}));
  }
  const BoundaryModel& boundary = options.boundary_model ? *options.boundary_model : *own_model;
  ASSIGN_OR_RETURN(std::vector<uint8_t> mask, SelectRegion(mesh, options.region, threads));
  diag.input_cells = mesh.ncells();
  diag.input_nodes = mesh.nverts();
  WorkState state;
  std::vector<CellRole>& roles = state.roles;
  roles.assign(mesh.ncells(), CellRole::kOutside);
  for (Id c = 0; c < mesh.ncells(); ++c) {
    if (mask[c]) roles[c] = CellRole::kRegion;
  }
  // Every kind: the selection itself (CountRegionCells on the input, roles as the mask).
  diag.region_cells_before = static_cast<Id>(std::count(mask.begin(), mask.end(), 1));
  // Once per input cell: the output's cells no pass touched are input cells, with this quality.
  std::vector<double> own_quality;
  if (!validation) own_quality = ScaledJacobians(mesh, threads);
  const std::vector<double>& input_quality = validation ? validation->cell_quality : own_quality;
  {
    const QualitySummary q = Summarize(input_quality);
    diag.min_scaled_jacobian_before = q.min;
    diag.mean_scaled_jacobian_before = q.mean;
    // A piece: the gates and the smoother's thresholds follow the whole mesh's worst cell.
    if (options.piece) diag.min_scaled_jacobian_before = options.piece->input_min_quality;
  }
  // The user's selection, for the region counts; `mask` below is what the passes may change.
  const std::vector<uint8_t> selection = mask;
  {
    // A seam of coincident nodes (a crack, parts meshed separately) is not an interface the passes know:
    // coarsening one side would leave nodes on the other without a partner. Its cells stay as they are.
    // A piece: the whole mesh's search decided (PieceContext::frozen_cells), not one on the piece's bounds.
    std::optional<CoincidentNodes> own_coincident;
    if (options.piece) {
      own_coincident.emplace();
    } else if (!validation) {
      own_coincident = FindCoincidentNodes(mesh, threads);
    }
    const CoincidentNodes& coincident = own_coincident ? *own_coincident : validation->coincident;
    if (coincident.pairs > 0) {
      const std::vector<uint8_t> near = CellsNearSeam(mesh, coincident);
      int64_t left_out = 0;
      for (Id c = 0; c < mesh.ncells(); ++c) {
        if (!mask[c] || !near[c]) continue;
        mask[c] = 0;
        roles[c] = CellRole::kOutside;
        ++left_out;
      }
      diag.notes.push_back(SeamNote(coincident, left_out));
    }
  }
  if (options.piece) {
    const PieceContext& piece = *options.piece;
    if (piece.frozen_cells.size() != static_cast<size_t>(mesh.ncells()) ||
        piece.frozen_nodes.size() != static_cast<size_t>(mesh.nverts())) {
      return absl::InvalidArgumentError(absl::StrFormat(
          "piece: %d frozen cell flags and %d frozen node flags for %d cells and %d nodes",
          piece.frozen_cells.size(), piece.frozen_nodes.size(), mesh.ncells(), mesh.nverts()));
    }
    for (Id c = 0; c < mesh.ncells(); ++c) {
      if (!piece.frozen_cells[c]) continue;
      mask[c] = 0;
      roles[c] = CellRole::kOutside;
    }
  }
  timer.Lap("select");

  state.input = &mesh;
  state.sets = options.sets;
  const bool has_sets = !state.sets.side_sets.empty() || !state.sets.node_sets.empty();
  const std::optional<SetGeometry> set_geometry =
      has_sets ? std::optional<SetGeometry>(std::in_place, mesh, state.sets) : std::nullopt;
  state.input2work.resize(mesh.nverts());
  state.kept_nodes = mesh.nverts();
  state.work2input_cell.resize(mesh.ncells());
  std::iota(state.input2work.begin(), state.input2work.end(), 0);
  std::iota(state.work2input_cell.begin(), state.work2input_cell.end(), 0);
  state.touched.assign(mesh.ncells(), 0);
  const bool auto_quad =
      mesh.cell_type == CellType::kQuad4 && options.quad_method == CoarsenOptions::QuadMethod::kAuto;
  const RunContext ctx{mesh,      options,  has_sets, set_geometry, &timer, boundary, &progress, auto_quad ? 0.5 : 1.0,
                       threads};
  if (std::count(mask.begin(), mask.end(), 1) == 0) {
    diag.notes.push_back("the region selects no cells");
  } else {
    state.locked.assign(mesh.nverts(), 1);
    for (Id c = 0; c < mesh.ncells(); ++c) {
      if (mask[c]) {
        for (int i = 0; i < mesh.verts_per_cell(); ++i) state.locked[mesh.cell(c)[i]] = 0;
      }
    }
    if (has_sets) {
      const std::vector<uint8_t> ends = SetBoundaryNodes(mesh, state.sets);
      for (Id v = 0; v < mesh.nverts(); ++v) state.locked[v] |= ends[v];
    }
    if (options.piece) {
      for (Id v = 0; v < mesh.nverts(); ++v) state.locked[v] |= options.piece->frozen_nodes[v];
    }
    RETURN_IF_ERROR(ShapeInitialRegion(&state, threads));
    timer.Lap("shape");
    progress.SetupDone();
    // Below this the local engine's output is not acceptable; the dual pass's result is judged the same way.
    const double acceptable = std::min(kLocalQualityFloor, diag.min_scaled_jacobian_before);
    for (int level = 0; level < options.levels; ++level) {
      progress.StartLevel();
      if (mesh.cell_type == CellType::kHex8) {
        const bool may_trim =
            std::count(state.roles.begin(), state.roles.end(), CellRole::kRegion) <= kTrimMaxRegion;
        std::optional<WorkState> start;
        std::optional<CoarsenDiagnostics> start_diag;
        if (may_trim) {
          start = state;
          start_diag = diag;
        }
        ASSIGN_OR_RETURN(bool any, RunDualLevel(ctx, level, &state, diag));
        if (may_trim) {
          ASSIGN_OR_RETURN(any, TryTrimmedLevels(ctx, level, *start, *start_diag, any, &state, &diag));
        }
        if (!any) break;
        ++diag.levels_run;
        progress.LevelDone();
        continue;
      }
      // QUAD4: both methods on the same state; keep the one with fewer cells at acceptable quality.
      using Method = CoarsenOptions::QuadMethod;
      const int64_t level_cells = CountNonOutside(state.roles);
      const Id cells_before = state.work().ncells();
      const auto share = [&](Id cells_after) {
        return level_cells == 0 ? 0.0
                                : static_cast<double>(cells_before - cells_after) / static_cast<double>(level_cells);
      };
      bool dual_any = false, local_any = false;
      if (options.quad_method == Method::kAuto) {
        ASSIGN_OR_RETURN(local_any, RunLocalFirst(ctx, level, acceptable, &state, diag));
      }
      if (local_any) {
        // an unstructured region: local simplification was kept, the dual pass not run
      } else if (options.quad_method == Method::kDual) {
        ASSIGN_OR_RETURN(dual_any, RunDualLevel(ctx, level, &state, diag));
        if (dual_any) {
          diag.level_methods.push_back("dual");
          diag.notes.push_back(
              absl::StrFormat("level %d: the dual pass (-%.0f%%)", level + 1, 100 * share(state.work().ncells())));
        }
      } else if (options.quad_method == Method::kLocal) {
        ASSIGN_OR_RETURN(local_any, RunLocalLevel(ctx, level, &state, diag));
        if (local_any) {
          diag.level_methods.push_back("local");
          diag.notes.push_back(
              absl::StrFormat("level %d: local simplification (-%.0f%%)", level + 1, 100 * share(state.work().ncells())));
        }
      } else {
        // The dual pass on a copy; the local engine (when it may win) on the state itself.
        WorkState dual_state = state;
        CoarsenDiagnostics dual_diag = diag;
        ASSIGN_OR_RETURN(dual_any, RunDualLevel(ctx, level, &dual_state, dual_diag));
        // The local engine stops at kLocalRemoveFraction of the level's cells: where the dual pass already
        // removed so much that it cannot beat it by the margin below, it is not run (large boxes in grids).
        const int64_t dual_removed = cells_before - dual_state.work().ncells();
        const bool local_can_win =
            dual_removed * 11 <
            static_cast<int64_t>(10 * (kLocalRemoveFraction * static_cast<double>(level_cells) + 8));
        bool local_wins = false;
        std::string dual_text = dual_any
                                    ? absl::StrFormat("the dual pass (-%.0f%%)", 100 * share(dual_state.work().ncells()))
                                    : std::string("the dual pass (nothing)");
        std::string local_text = "local simplification (not run: it could not remove clearly more)";
        if (local_can_win) {
          CoarsenDiagnostics local_diag = diag;
          ASSIGN_OR_RETURN(local_any, RunLocalLevel(ctx, level, &state, local_diag));
          local_text = local_any ? absl::StrFormat("local simplification (-%.0f%%)", 100 * share(state.work().ncells()))
                                 : std::string("local simplification (nothing)");
          // The dual pass's output is more regular (grids stay grids): the local engine must remove clearly more.
          const bool dual_ok = dual_any && MinQuality(dual_state, ctx.threads) >= acceptable;
          if (dual_any && !dual_ok) dual_text += " (poor cells)";
          const bool local_ok = local_any && MinQuality(state, ctx.threads) >= acceptable;
          const int64_t local_removed = cells_before - state.work().ncells();
          local_wins = local_ok && (!dual_any || !dual_ok || local_removed * 10 > dual_removed * 11);
          std::vector<StageTime> timing = std::move(diag.timing);
          diag = std::move(local_wins ? local_diag : dual_diag);
          diag.timing = std::move(timing);
          // A dual level that changed nothing left its copy as the state was.
          if (!local_wins) state = std::move(dual_state);
          if (!local_wins && !dual_any) local_any = false;  // nothing kept
        } else {
          std::vector<StageTime> timing = std::move(diag.timing);
          diag = std::move(dual_diag);
          diag.timing = std::move(timing);
          state = std::move(dual_state);
        }
        if (local_wins || dual_any) {
          diag.level_methods.push_back(local_wins ? "local" : "dual");
          diag.notes.push_back(absl::StrCat("level ", level + 1, ": ", local_wins ? local_text : dual_text, " beat ",
                                            local_wins ? dual_text : local_text));
        }
      }
      if (!dual_any && !local_any) break;
      ++diag.levels_run;
      progress.LevelDone();
    }
  }
  if (state.input) {
    state.own = mesh;  // nothing committed: the output is a copy of the input
    state.input = nullptr;
  }
  Mesh& work = state.own;
  MeshSets& sets = state.sets;
  std::vector<Id>& input2work = state.input2work;
  std::vector<Id>& work2input_cell = state.work2input_cell;

  // Post-conditions: a failure here is a bug, never a silently wrong mesh. Cells no pass touched are input
  // cells, valid and of known quality, so the checks and the report look at the changed cells and the cells
  // around them only (every facet, edge and node fan of a changed cell lies in that neighbourhood).
  std::vector<uint8_t> changed(work.ncells());
  for (Id c = 0; c < work.ncells(); ++c) changed[c] = state.touched[c] || roles[c] != CellRole::kOutside;
  const Submesh around = ExtractNeighbourhood(work, changed, threads);
  std::vector<uint8_t> around_region(around.mesh.ncells());
  std::vector<CellRole> around_roles(around.mesh.ncells());
  for (Id c = 0; c < around.mesh.ncells(); ++c) {
    around_roles[c] = roles[around.sub2full_cell[c]];
    around_region[c] = around_roles[c] != CellRole::kOutside;
  }
  if (around.mesh.ncells() > 0) {
    ValidationReport check;
    check.threads = threads;
    const absl::Status valid = CheckValid(around.mesh, &check);
    if (!valid.ok()) {
      return absl::InternalError(absl::StrCat("coarsening produced an invalid mesh: ", valid.message(),
                                              " (ids of the changed part)"));
    }
  }
  diag.conforming_after = true;
  std::vector<double> q(work.ncells());
  ParallelFor(work.ncells(), threads, [&](int64_t c) {
    q[c] = state.touched[c] ? ScaledJacobian(work, static_cast<Id>(c)) : input_quality[work2input_cell[c]];
  });
  const QualitySummary summary = Summarize(q);
  diag.min_scaled_jacobian_after = summary.min;
  diag.mean_scaled_jacobian_after = summary.mean;
  diag.inverted_cells_after = static_cast<Id>(std::count_if(q.begin(), q.end(), [](double x) { return x <= 0; }));
  // Done with both: the report's peak is the work mesh, the input and what follows.
  std::vector<double>().swap(q);
  std::vector<double>().swap(own_quality);
  diag.output_cells = work.ncells();
  diag.output_nodes = work.nverts();
  if (options.region.kind == Region::Kind::kCells) {
    diag.region_cells_after = CountRegionCells(work, options.region, roles, selection, work2input_cell, threads);
  } else {
    // Untouched cells keep the input cell's centroid and block, so its selection.
    ASSIGN_OR_RETURN(const std::vector<uint8_t> around_mask, SelectRegion(around.mesh, options.region, threads));
    Id n = 0;
    for (Id c = 0; c < work.ncells(); ++c) n += !state.touched[c] && selection[work2input_cell[c]];
    for (Id c = 0; c < around.mesh.ncells(); ++c) n += state.touched[around.sub2full_cell[c]] && around_mask[c];
    diag.region_cells_after = n;
  }
  const std::vector<Id> facet2opp = BuildFacetAdjacency(around.mesh).value();
  {
    const Csr vert2cells = BuildVertexToCells(around.mesh);
    std::vector<uint8_t> on_boundary(around.mesh.nverts(), 0);
    for (Id f = 0; f < static_cast<Id>(facet2opp.size()); ++f) {
      if (facet2opp[f] != kNone) continue;
      Id fv[4];
      FacetVerts(around.mesh, f, fv);
      for (int i = 0; i < VertsPerFacet(work.cell_type); ++i) on_boundary[fv[i]] = 1;
    }
    // Every cell around a node of a changed cell is in the submesh, and so is the cell across each of its
    // facets: such a node, the only kind counted, has the valence and boundary facets it has in `work`.
    const std::vector<uint8_t> free =
        FreeNodes(around.mesh, around_roles, std::vector<uint8_t>(around.mesh.nverts(), 0));
    for (Id v = 0; v < around.mesh.nverts(); ++v) {
      if (free[v] && !on_boundary[v]) ++diag.transition_valence[static_cast<int>(vert2cells.row(v).size())];
    }
  }
  {
    // Summed in cell order as MeshMeasure does, untouched cells with their input measure.
    std::array<double, 2> measures = {0, 0};
    std::vector<double> input_measure(mesh.ncells());
    ParallelFor(mesh.ncells(), threads, [&](int64_t c) { input_measure[c] = CellMeasure(mesh, static_cast<Id>(c)); });
    for (Id c = 0; c < mesh.ncells(); ++c) measures[0] += input_measure[c];
    // In cell order, serial: only the changed cells are measured here.
    for (Id c = 0; c < work.ncells(); ++c) {
      measures[1] += state.touched[c] ? CellMeasure(work, c) : input_measure[work2input_cell[c]];
    }
    ReportBoundaryImpl(boundary, mesh, work, input2work, &diag, &facet2opp, &around_region, &around.mesh,
                       &measures);
  }
  timer.Lap("report");
  result.mesh = std::move(work);
  result.old_verts2new_verts = std::move(input2work);
  result.new_cells2old_cells = std::move(work2input_cell);
  // Untouched cells come first: a commit keeps the cells outside its cut in order and appends its own.
  result.kept_cells = static_cast<Id>(std::count(state.touched.begin(), state.touched.end(), 0));
  result.kept_nodes = state.kept_nodes;
  ReportSetCounts(mesh, options.sets, result.mesh, sets, &diag);
  result.sets = std::move(sets);
  diag.total_ms = std::chrono::duration<double, std::milli>(Clock::now() - start).count();
  return result;
}

}  // namespace meshadapt::core
