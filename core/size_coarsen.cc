// SPDX-License-Identifier: Apache-2.0
#include "core/size_coarsen.h"

#include <algorithm>
#include <chrono>
#include <map>
#include <memory>
#include <numeric>
#include <string>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "core/boundary_model.h"
#include "core/level_progress.h"
#include "core/mesh_sets.h"
#include "core/quality.h"
#include "core/set_transfer.h"
#include "core/status_macros.h"
#include "core/validate.h"

namespace meshadapt::core {
namespace {

using Clock = std::chrono::steady_clock;

// One layer of dilation (grow = true: add every cell sharing a node with the set) or erosion (drop every
// cell sharing a node with a cell outside it).
void Morph(const Mesh& mesh, bool grow, std::vector<uint8_t>* mask) {
  const int k = mesh.verts_per_cell();
  std::vector<uint8_t> node(mesh.nverts(), 0);
  for (Id c = 0; c < mesh.ncells(); ++c) {
    if (((*mask)[c] != 0) != grow) continue;
    for (int i = 0; i < k; ++i) node[mesh.cell(c)[i]] = 1;
  }
  for (Id c = 0; c < mesh.ncells(); ++c) {
    bool any = false;
    for (int i = 0; i < k && !any; ++i) any = node[mesh.cell(c)[i]] != 0;
    if (any) (*mask)[c] = grow ? 1 : 0;
  }
}

void AddCounts(const std::map<std::string, int64_t>& from, std::map<std::string, int64_t>* to) {
  for (const auto& [key, n] : from) (*to)[key] += n;
}

// Folds one level's diagnostics into the run's. Each level is a one-level Coarsen, so its notes say
// "level 1"; they are renumbered.
void MergeLevel(const CoarsenDiagnostics& d, int level, CoarsenDiagnostics* run) {
  run->passes_run += d.passes_run;
  run->passes_skipped += d.passes_skipped;
  run->level_methods.insert(run->level_methods.end(), d.level_methods.begin(), d.level_methods.end());
  run->chords_considered += d.chords_considered;
  run->chords_paired += d.chords_paired;
  run->chords_extracted += d.chords_extracted;
  AddCounts(d.chords_rejected, &run->chords_rejected);
  run->operations_backed_out += d.operations_backed_out;
  AddCounts(d.backed_out, &run->backed_out);
  run->doublets_removed += d.doublets_removed;
  run->set_guard_backouts += d.set_guard_backouts;
  for (const auto& [valence, n] : d.transition_valence) run->transition_valence[valence] += n;
  const std::string prefix = absl::StrCat("level ", level + 1);
  for (const std::string& note : d.notes) {
    const bool numbered = absl::StartsWith(note, "level 1 ") || absl::StartsWith(note, "level 1:");
    run->notes.push_back(numbered ? absl::StrCat(prefix, note.substr(7)) : absl::StrCat(prefix, ": ", note));
  }
  for (const StageTime& t : d.timing) {
    auto it = std::find_if(run->timing.begin(), run->timing.end(), [&](const StageTime& s) { return s.stage == t.stage; });
    if (it == run->timing.end()) {
      run->timing.push_back(t);
    } else {
      it->ms += t.ms;
    }
  }
  run->min_scaled_jacobian_after = d.min_scaled_jacobian_after;
  run->mean_scaled_jacobian_after = d.mean_scaled_jacobian_after;
  run->inverted_cells_after = d.inverted_cells_after;
  run->conforming_after = d.conforming_after;
}

}  // namespace

MarkOptions DefaultMarkOptions(CellType type) {
  MarkOptions m;
  if (type == CellType::kQuad4) {
    m.opening = 0;
    m.grow = 1;
  }
  return m;
}

SizeShares MeasureSizeShares(const std::vector<double>& sizes, const std::vector<double>& targets) {
  SizeShares s;
  if (sizes.empty()) return s;
  int64_t in2 = 0, band = 0;
  for (size_t c = 0; c < sizes.size(); ++c) {
    const double r = sizes[c] / targets[c];
    in2 += r >= 0.5 && r <= 2.0;
    band += r >= 0.7 && r <= 1.4;
  }
  const auto n = static_cast<double>(sizes.size());
  s.within_2x = static_cast<double>(in2) / n;
  s.within_band = static_cast<double>(band) / n;
  return s;
}

void ErodeCells(const Mesh& mesh, int layers, std::vector<uint8_t>* mask) {
  for (int i = 0; i < layers; ++i) Morph(mesh, false, mask);
}

std::vector<uint8_t> MarkForCoarsening(const Mesh& mesh, const std::vector<double>& target,
                                       const std::vector<double>& size, const std::vector<uint8_t>& allowed,
                                       const MarkOptions& options) {
  const Id n = mesh.ncells();
  auto ok = [&](Id c) { return allowed.empty() || allowed[c] != 0; };
  std::vector<uint8_t> mask(n, 0);
  for (Id c = 0; c < n; ++c) mask[c] = ok(c) && target[c] >= options.ratio * size[c];
  // Closing: gaps and pockets a pair could not coarsen around join the region.
  for (int i = 0; i < options.closing; ++i) Morph(mesh, true, &mask);
  for (int i = 0; i < options.closing; ++i) Morph(mesh, false, &mask);
  for (Id c = 0; c < n; ++c) mask[c] = mask[c] && ok(c);
  // Opening: what is left must hold at least one pair with its bridge and spacer.
  const std::vector<uint8_t> closed = mask;
  for (int i = 0; i < options.opening; ++i) Morph(mesh, false, &mask);
  for (int i = 0; i < options.opening; ++i) Morph(mesh, true, &mask);
  for (Id c = 0; c < n; ++c) mask[c] = mask[c] && closed[c];
  for (int i = 0; i < options.grow; ++i) Morph(mesh, true, &mask);
  for (Id c = 0; c < n; ++c) mask[c] = mask[c] && ok(c);
  return mask;
}

absl::StatusOr<CoarsenResult> CoarsenToSize(const Mesh& mesh, const SizeField& raw_field, const CoarsenOptions& options,
                                            const MarkOptions* mark_given, std::vector<SizeLevelGain>* gains) {
  const auto start = Clock::now();
  if (options.levels < 1) {
    return absl::InvalidArgumentError(absl::StrCat("levels must be at least 1, got ", options.levels));
  }
  RETURN_IF_ERROR(CheckValid(mesh));
  RETURN_IF_ERROR(CheckSizeField(mesh, raw_field));
  // Gradation first: every level's targets, and the report, are the graded ones.
  SizeField graded = raw_field;
  const SizeGradation gradation = GradeSizeField(mesh, &graded);
  const SizeField& field = graded;
  // Checked here too: a run whose first level marks nothing never reaches Coarsen.
  RETURN_IF_ERROR(ValidateSets(mesh, options.sets));
  const MarkOptions mark = mark_given ? *mark_given : DefaultMarkOptions(mesh.cell_type);
  const bool quad = mesh.cell_type == CellType::kQuad4;
  // QUAD4, kAuto: the local engine reaches each cell's own target; a dual level can only halve edges.
  const bool sized_local = quad && options.quad_method == CoarsenOptions::QuadMethod::kAuto;
  // One boundary model for every level: each level's boundary stays within hausd of the input's, not of
  // the level before.
  ASSIGN_OR_RETURN(BoundaryModel model, BoundaryModel::Build(mesh, {.feature_angle_deg = options.feature_angle_deg,
                                                                   .hausd = options.hausd}));
  const auto shared_model = std::make_shared<const BoundaryModel>(std::move(model));
  LevelProgress progress(options.on_progress, options.levels);
  progress.SetupDone();
  CoarsenResult result;
  CoarsenDiagnostics& diag = result.diagnostics;
  SizeFit fit;
  fit.gradation = gradation;
  if (std::string note = GradationNote(gradation); !note.empty()) diag.notes.push_back(std::move(note));
  double size_ms = 0;
  auto lap = [](Clock::time_point since) {
    return std::chrono::duration<double, std::milli>(Clock::now() - since).count();
  };

  Mesh current = mesh;
  MeshSets sets = options.sets;  // on `current`
  std::vector<Id> cell2input(mesh.ncells()), input2current(mesh.nverts());
  std::iota(cell2input.begin(), cell2input.end(), 0);
  std::iota(input2current.begin(), input2current.end(), 0);
  std::vector<uint8_t> allowed;    // empty: every cell may be marked
  std::vector<uint8_t> coarsened;  // current cells made from the first level's region
  std::vector<double> target = TargetSizes(field, mesh, current, cell2input);
  std::vector<double> size = CellSizes(current);
  for (int level = 0; level < options.levels; ++level) {
    if (options.should_stop && options.should_stop()) return absl::CancelledError("coarsening cancelled");
    const auto level_start = Clock::now();
    const std::vector<uint8_t> mask = MarkForCoarsening(current, target, size, allowed, mark);
    size_ms += lap(level_start);
    CoarsenOptions one;
    one.region.kind = Region::Kind::kCells;
    for (Id c = 0; c < current.ncells(); ++c) {
      if (mask[c]) one.region.cells.push_back(c);
    }
    fit.level_region_cells.push_back(static_cast<int64_t>(one.region.cells.size()));
    if (level == 0) {
      coarsened = mask;
      diag.region_cells_before = static_cast<Id>(one.region.cells.size());
    }
    if (one.region.cells.empty()) {
      diag.notes.push_back(absl::StrCat("level ", level + 1, ": no region wide enough where the target size is at least ",
                                        mark.ratio, " times the cell size"));
      break;
    }
    one.levels = 1;
    one.quad_method = options.quad_method;
    one.should_stop = options.should_stop;
    progress.StartLevel();
    one.on_progress = [&progress](double share) { progress.Step(share); };
    one.feature_angle_deg = options.feature_angle_deg;
    one.hausd = options.hausd;
    one.threads = options.threads;
    one.boundary_model = shared_model;
    one.sets = sets;
    // One level run with `o`, and the fit it leaves.
    struct Candidate {
      CoarsenResult step;
      std::vector<Id> cell2input;
      std::vector<double> target, size;
      SizeShares after;
      double score = -1;  // within_2x + within_band; -1: changed nothing
    };
    auto run_level = [&](const CoarsenOptions& o) -> absl::StatusOr<Candidate> {
      Candidate k;
      ASSIGN_OR_RETURN(k.step, Coarsen(current, o));
      if (k.step.diagnostics.passes_run == 0) return k;
      const auto fit_start = Clock::now();
      k.cell2input.resize(k.step.mesh.ncells());
      for (Id c = 0; c < k.step.mesh.ncells(); ++c) k.cell2input[c] = cell2input[k.step.new_cells2old_cells[c]];
      k.target = TargetSizes(field, mesh, k.step.mesh, k.cell2input);
      k.size = CellSizes(k.step.mesh);
      k.after = MeasureSizeShares(k.size, k.target);
      k.score = k.after.within_2x + k.after.within_band;
      size_ms += lap(fit_start);
      return k;
    };
    Candidate best;
    if (sized_local) {
      // The target-ranked local level, and the level kAuto runs (on grids its dual pass keeps the grid and
      // may fit as well): the better fit is kept, the targeted one on a tie.
      CoarsenOptions targeted = one;
      targeted.quad_method = CoarsenOptions::QuadMethod::kLocal;
      targeted.local_target_sizes = std::make_shared<const std::vector<double>>(target);
      ASSIGN_OR_RETURN(best, run_level(targeted));
      ASSIGN_OR_RETURN(Candidate plain, run_level(one));
      if (plain.score > best.score ||
          (plain.score == best.score && plain.score >= 0 && plain.step.mesh.ncells() < best.step.mesh.ncells())) {
        diag.notes.push_back(
            best.score < 0 ? absl::StrFormat("level %d: the target-ranked level changed nothing; the plain one kept",
                                             level + 1)
                           : absl::StrFormat("level %d: the level without targets fits better (%.3f against %.3f)",
                                             level + 1, plain.score, best.score));
        best = std::move(plain);
      }
    } else {
      ASSIGN_OR_RETURN(best, run_level(one));
    }
    CoarsenResult& step = best.step;
    if (best.score < 0) {
      MergeLevel(step.diagnostics, level, &diag);
      break;
    }
    const Id n = step.mesh.ncells();
    std::vector<Id> next_cell2input = std::move(best.cell2input);
    std::vector<double> next_target = std::move(best.target);
    std::vector<double> next_size = std::move(best.size);
    SizeLevelGain gain;
    gain.level = level + 1;
    gain.region_cells = static_cast<int64_t>(one.region.cells.size());
    gain.cells_before = current.ncells();
    gain.cells_after = n;
    gain.before = MeasureSizeShares(size, target);
    gain.after = best.after;
    gain.ms = lap(level_start);
    const double delta = (gain.after.within_2x + gain.after.within_band) - (gain.before.within_2x + gain.before.within_band);
    gain.kept = delta >= 0;
    if (gain.kept) MergeLevel(step.diagnostics, level, &diag);
    diag.notes.push_back(absl::StrFormat(
        "level %d: size fit within 2x %.1f%% -> %.1f%%, within [0.7, 1.4] %.1f%% -> %.1f%% (%d -> %d cells, region %d)%s",
        level + 1, 100 * gain.before.within_2x, 100 * gain.after.within_2x, 100 * gain.before.within_band,
        100 * gain.after.within_band, gain.cells_before, gain.cells_after, gain.region_cells,
        gain.kept ? "" : "; not kept, the fit went down"));
    fit.levels.push_back(gain);
    if (gains) gains->push_back(gain);
    if (!gain.kept) break;
    if (level == 0) {
      diag.min_scaled_jacobian_before = step.diagnostics.min_scaled_jacobian_before;
      diag.mean_scaled_jacobian_before = step.diagnostics.mean_scaled_jacobian_before;
    }
    ++diag.levels_run;
    progress.LevelDone();
    for (Id& w : input2current) {
      if (w != kNone) w = step.old_verts2new_verts[w];
    }
    std::vector<uint8_t> next_coarsened(n), next_allowed(n);
    for (Id c = 0; c < n; ++c) {
      const Id old = step.new_cells2old_cells[c];
      next_coarsened[c] = coarsened[old];
      next_allowed[c] = quad ? coarsened[old] : mask[old];
    }
    // The next region stays a layer inside this one (HEX8) or the first one (QUAD4): its transition must not
    // sit on this level's (HEX8), nor reach cells sharing no node with the first region.
    ErodeCells(step.mesh, 1, &next_allowed);
    cell2input = std::move(next_cell2input);
    coarsened = std::move(next_coarsened);
    allowed = std::move(next_allowed);
    current = std::move(step.mesh);
    sets = std::move(step.sets);
    target = std::move(next_target);
    size = std::move(next_size);
    if (delta < kMinSizeGain) {
      diag.notes.push_back(absl::StrFormat("level %d: the fit gained less than %.1f points: stopped", level + 1,
                                           100 * kMinSizeGain));
      break;
    }
  }

  const auto fit_start = Clock::now();
  if (diag.levels_run == 0) {
    // Unchanged: the Coarsen runs (if any) left the mesh as it was; report it as it is.
    const std::vector<double> q = ScaledJacobians(current);
    const QualitySummary s = Summarize(q);
    diag.min_scaled_jacobian_before = diag.min_scaled_jacobian_after = s.min;
    diag.mean_scaled_jacobian_before = diag.mean_scaled_jacobian_after = s.mean;
    diag.inverted_cells_after = static_cast<Id>(std::count_if(q.begin(), q.end(), [](double x) { return x <= 0; }));
    diag.conforming_after = true;
  }
  diag.input_cells = mesh.ncells();
  diag.input_nodes = mesh.nverts();
  diag.output_cells = current.ncells();
  diag.output_nodes = current.nverts();
  diag.region_cells_after = static_cast<Id>(std::count(coarsened.begin(), coarsened.end(), 1));
  ReportSizeFit(field, mesh, current, cell2input, coarsened, &fit);
  diag.size_fit = std::move(fit);
  diag.timing.push_back({"size", size_ms + lap(fit_start)});
  result.mesh = std::move(current);
  result.old_verts2new_verts = std::move(input2current);
  result.new_cells2old_cells = std::move(cell2input);
  ReportSetCounts(mesh, options.sets, result.mesh, sets, &diag);  // as Coarsen reports them
  ReportBoundary(*shared_model, mesh, result.mesh, result.old_verts2new_verts, &diag);
  result.sets = std::move(sets);
  diag.total_ms = lap(start);
  return result;
}

}  // namespace meshadapt::core
