// SPDX-License-Identifier: Apache-2.0
// Localized conforming coarsening: the public entry point, its options and its diagnostics.
#ifndef MESHADAPT_CORE_COARSEN_H_
#define MESHADAPT_CORE_COARSEN_H_

#include <array>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "core/ids.h"
#include "core/mesh.h"
#include "core/mesh_sets.h"

namespace meshadapt::core {

// Where to coarsen. A cell is in the region when its centroid is (kBox, kSphere), when it is listed
// (kCells), or when its block is listed (kBlocks).
struct Region {
  enum class Kind : uint8_t { kBox, kSphere, kCells, kBlocks };
  Kind kind = Kind::kBox;
  std::array<double, 3> lo{}, hi{};  // kBox: inclusive bounds; z is ignored for QUAD4 meshes
  std::array<double, 3> centre{};    // kSphere (a disc for QUAD4: z ignored)
  double radius = 0;
  std::vector<Id> cells;        // kCells
  std::vector<int32_t> blocks;  // kBlocks
};

struct SizeField;         // core/size_field.h
class BoundaryModel;      // core/boundary_model.h
struct ValidationReport;  // core/validate.h

// Set when the mesh given to Coarsen is a piece cut out of a larger mesh (core/region_piece.h): what the
// run needs of the whole mesh to do on the piece exactly what it would do there.
struct PieceContext {
  std::vector<uint8_t> frozen_nodes;  // piece nodes that cells outside the piece use: locked
  // Piece cells that stay out of the region: those at a seam of coincident nodes of the whole mesh (the
  // piece's run does not search its own).
  std::vector<uint8_t> frozen_cells;
  double input_min_quality = 1;       // the whole mesh's smallest scaled Jacobian (the gates follow it)
};

struct CoarsenOptions {
  Region region;
  int levels = 1;  // number of 2:1 passes, each on the surviving region
  // QUAD4: how each level coarsens. kAuto runs both the dual pass (pillow and chord pairs, the most
  // regular output on grids; it also coarsens along the mesh boundary) and local simplification
  // (core/quad_simplify.h: no pillow, any region shape, boundary nodes kept) and keeps the one that leaves
  // clearly fewer cells at acceptable quality; kDual and kLocal run one of them only. HEX8: always dual.
  enum class QuadMethod : uint8_t { kAuto, kDual, kLocal };
  QuadMethod quad_method = QuadMethod::kAuto;
  // Polled between stages and pairs; returning true stops the run with CANCELLED.
  std::function<bool()> should_stop;
  // Called with the share of the run's work done (core/level_progress.h: time spent over time spent plus
  // the measured estimate of what is left), in (0, 0.99], never decreasing; never 1: the run's return is
  // the end. It only observes: the result does not depend on it or on time.
  std::function<void(double)> on_progress;
  // Side sets, node sets and block names of `mesh` (ValidateSets must pass), carried to the result
  // (core/set_transfer.h); a pass that would empty a non-empty set is not done.
  MeshSets sets;
  // When set, `region` is ignored: each level's region comes from this target size field and `levels` is
  // the most levels run (core/size_coarsen.h).
  std::shared_ptr<const SizeField> size_field;
  // The boundary model (core/boundary_model.h). Boundary edges (QUAD4: the turn at a node) and faces (HEX8:
  // the dihedral angle) turning by more than feature_angle_deg are features: corners never move, feature
  // nodes (HEX8) move only along their curve, nodes of the smooth parts between them may merge and move and
  // are put back onto the input boundary. Default 45 degrees (MMG's -ar).
  double feature_angle_deg = 45;
  // The largest distance allowed from the output boundary to the input boundary; a pass step going further
  // is backed out. > 0: absolute; 0 (default): 0.1 x the length of the nearest input boundary element.
  double hausd = 0;
  // The boundary model to use instead of building one from `mesh` (built with the two options above): a
  // run of several Coarsen calls (CoarsenToSize) keeps the first input's boundary.
  std::shared_ptr<const BoundaryModel> boundary_model;
  // QUAD4 local simplification (CoarsenToSize sets it): a target size per cell of `mesh`, which the engine
  // takes as its ranking and stopping rule (QuadSimplifyOptions::target_sizes) instead of halving edges.
  std::shared_ptr<const std::vector<double>> local_target_sizes;
  // The caller ran core::Validate on this very mesh (the CLI and the server do, to reorient and to report):
  // Coarsen skips its own full check of the input, so a request validates its input once.
  bool input_validated = false;
  // With input_validated, may be set: that Validate's report (run with keep_quality): Coarsen takes the
  // input's cell quality and coincident nodes from it instead of computing them again.
  std::shared_ptr<const ValidationReport> validation;
  // Threads for the stages that sweep the whole mesh (selection, quality, the coincident-node search,
  // neighbourhood extraction, the report) and for the smoother's Laplacian (Jacobi) sweeps; its optimiser
  // is Gauss-Seidel and stays serial. The output is byte-identical for any count (core/parallel.h). 0: one
  // per hardware thread.
  int threads = 1;
  // Null for a whole mesh; see PieceContext.
  std::shared_ptr<const PieceContext> piece;
};

// One histogram of achieved / target size (a cell: CellSize; an edge: its length) in the bins of
// SizeFitBin (core/size_field.h): < 0.25, [0.25, 0.5), [0.5, 0.7), [0.7, 1.4], (1.4, 2], (2, 4], > 4.
// Bin 3 is MMG's "good" band; bins 2 to 4 are within a factor of 2 ([0.5, 2], the 6-bin figure).
struct SizeFitCounts {
  static constexpr int kBins = 7;
  std::array<int64_t, kBins> histogram{};
  int64_t count = 0;
  double within_07_14 = 0;     // share in bin 3
  double within_factor_2 = 0;  // share in bins 2 to 4
};

// What the gradation (GradeTargets, core/size_field.h) did to the target of the input cells.
struct SizeGradation {
  double hgrad = 0;            // the limit applied; 0: off
  int64_t cells_lowered = 0;   // input cells whose target it lowered
  double max_ratio = 1;        // the largest target ratio of the raw field between node-sharing input cells
  std::array<Id, 2> max_ratio_cells = {kNone, kNone};  // that pair, the smaller target first
};

// Shares of cells within a factor of 2 ([0.5, 2]) and within [0.7, 1.4] of their target size.
struct SizeShares {
  double within_2x = 0;
  double within_band = 0;
};

// One level of CoarsenToSize: its region and the fit over all cells before and after it. A level whose fit
// (within_2x + within_band) went down is not kept (kept = false) and ends the run; one that gains less than
// kMinSizeGain ends it after being kept.
struct SizeLevelGain {
  int level = 0;  // from 1
  int64_t region_cells = 0;
  int64_t cells_before = 0, cells_after = 0;
  SizeShares before, after;
  double ms = 0;
  bool kept = false;
};

// How well the output fits a size field: achieved / target size per output cell (core/size_field.h).
// Bins: < 0.25, [0.25, 0.5), [0.5, 1), [1, 2], (2, 4], > 4; bins 2 and 3 are within a factor of 2.
struct SizeFit {
  static constexpr int kBins = 6;
  std::array<int64_t, kBins> histogram{};  // every output cell
  int64_t cells = 0;
  double within_factor_2 = 0;  // fraction of the cells in bins 2 and 3
  // The coarsened cells: output cells that come from a cell of the first level's region (transition
  // included).
  std::array<int64_t, kBins> coarsened_histogram{};
  int64_t coarsened_cells = 0;
  double coarsened_within_factor_2 = 0;
  std::vector<int64_t> level_region_cells;  // cells in each level's region, as given to that level
  // The 7-bin report (MMG's quality report reads so). Edge targets: analytic fields at the edge's midpoint,
  // per-node / per-cell values the mean of the targets of the cells around the edge; both capped by the
  // gradation like the cells. "Asked": the input cells whose (graded) target is at least sqrt(2) x their
  // size, the output cells made from them (provenance) and those cells' edges.
  SizeFitCounts cell_fit, edge_fit;
  SizeFitCounts asked_cell_fit, asked_edge_fit;
  int64_t asked_input_cells = 0;
  SizeGradation gradation;
  std::vector<SizeLevelGain> levels;  // each level run, with the fit over all cells before and after it
};

// One stage's wall time, in pipeline order.
struct StageTime {
  std::string stage;
  double ms = 0;
};

struct CoarsenDiagnostics {
  Id input_cells = 0, input_nodes = 0;
  Id output_cells = 0, output_nodes = 0;
  Id region_cells_before = 0;  // input cells whose centroid is in the region
  Id region_cells_after = 0;   // output cells whose centroid is in the region (transition included); kCells:
                               // the coarsened cells and the listed cells left unchanged
  int levels_run = 0;
  int passes_run = 0;
  int passes_skipped = 0;  // estimated not to pay for their pillow
  // QUAD4: per level run, the method kept: "dual" (pillow, chord pairs) or "local" (core/quad_simplify.h);
  // both run on every level and the one leaving fewer cells at acceptable quality is kept (notes say by how much).
  std::vector<std::string> level_methods;
  int64_t chords_considered = 0;
  int64_t chords_paired = 0;  // chords in accepted pairs
  int64_t chords_extracted = 0;
  std::map<std::string, int64_t> chords_rejected;  // reason -> count
  int64_t operations_backed_out = 0;
  std::map<std::string, int64_t> backed_out;  // reason -> count
  int64_t doublets_removed = 0;
  double min_scaled_jacobian_before = 0, mean_scaled_jacobian_before = 0;
  double min_scaled_jacobian_after = 0, mean_scaled_jacobian_after = 0;
  Id inverted_cells_after = 0;
  bool conforming_after = false;
  std::map<int, int64_t> transition_valence;  // interior node valence -> count, nodes of changed cells
  std::vector<std::string> notes;             // e.g. why nothing was coarsened
  std::vector<StageTime> timing;
  // Blocks, side sets and node sets: entries before and after (cells, facets, nodes).
  struct Count {
    int32_t id = 0;
    std::string name;
    int64_t before = 0, after = 0;
  };
  std::vector<Count> blocks, side_sets, node_sets;
  int64_t set_guard_backouts = 0;  // pass attempts undone because they would empty a set
  double total_ms = 0;
  std::optional<SizeFit> size_fit;  // runs with a size field only
  // The output boundary against the input's (core/boundary_model.h), measured on the final mesh.
  struct Boundary {
    double max_deviation = 0;        // Hausdorff distance output boundary -> input boundary (sampled)
    double max_deviation_ratio = 0;  // the largest deviation / the hausd allowed there (<= 1)
    double measure_before = 0, measure_after = 0;  // area (QUAD4) or volume (HEX8)
    int64_t corners = 0, corners_kept = 0;  // input corner nodes; those still output nodes at their place
    int64_t feature_nodes = 0, feature_nodes_kept = 0;  // HEX8 feature-curve nodes; those still on it
    int32_t smooth_parts = 0, feature_curves = 0;
  } boundary;
};

struct CoarsenResult {
  Mesh mesh;
  CoarsenDiagnostics diagnostics;
  // Provenance. old_verts2new_verts: input nverts() entries, the output node each input node became
  // (merged nodes share one; kNone for the few removed with a doublet). new_cells2old_cells: output
  // ncells() entries, an input cell each output cell comes from (a pillow cell: the region cell it was
  // built on).
  std::vector<Id> old_verts2new_verts;
  std::vector<Id> new_cells2old_cells;
  MeshSets sets;  // options.sets on the output mesh
  // The first kept_cells output cells and the first kept_nodes output nodes are input cells and nodes no
  // committed pass replaced, in input order (the stitch of a piece, core/region_piece.h, relies on it).
  Id kept_cells = 0, kept_nodes = 0;
};

// Coarsens `mesh` (valid, QUAD4 for now) inside options.region, conformingly: the result is all-quad,
// conforming, has no cell with scaled Jacobian <= 0, the same boundary, blocks and area, and every cell
// that shares no node with a region cell is bit-identical (same nodes, same coordinates). A region too
// small or too thin to coarsen is not an error: the mesh comes back unchanged with a note saying why.
// Errors: INVALID_ARGUMENT for a bad region (empty, out-of-range cell ids, non-positive radius, inverted
// box), levels < 1 or an invalid mesh; UNIMPLEMENTED for HEX8 (issue 4); CANCELLED from should_stop;
// INTERNAL if a post-condition fails (a bug). With options.size_field set, runs CoarsenToSize
// (core/size_coarsen.h) instead.
absl::StatusOr<CoarsenResult> Coarsen(const Mesh& mesh, const CoarsenOptions& options);

// Fills diag->boundary for `output` against `model` (the model of `input`); input2output: the output node
// each input node became (kNone: removed); output_facet2opp: BuildFacetAdjacency(output) if the caller has
// it (else built here); changed_cells (may be null: all): the output cells that may differ from the input
// (the deviation is measured on their boundary facets only). facet_mesh (may be null: output): the mesh
// output_facet2opp and changed_cells describe, a neighbourhood of the changed cells cut out of `output`
// (core/submesh.h), so the deviation costs what changed and not the mesh.
void ReportBoundary(const BoundaryModel& model, const Mesh& input, const Mesh& output,
                    const std::vector<Id>& input2output, CoarsenDiagnostics* diag,
                    const std::vector<Id>* output_facet2opp = nullptr,
                    const std::vector<uint8_t>* changed_cells = nullptr, const Mesh* facet_mesh = nullptr);

}  // namespace meshadapt::core

#endif  // MESHADAPT_CORE_COARSEN_H_
