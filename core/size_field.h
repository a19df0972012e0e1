// SPDX-License-Identifier: Apache-2.0
// Size fields: a target cell size over the mesh (per node, per cell, or Gmsh's analytic Box, Ball and
// Threshold fields), a cell's current size, and how well a mesh fits its targets.
#ifndef MESHADAPT_CORE_SIZE_FIELD_H_
#define MESHADAPT_CORE_SIZE_FIELD_H_

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/coarsen.h"
#include "core/ids.h"
#include "core/mesh.h"
#include "core/mesh_sets.h"

namespace meshadapt::core {

// Gmsh's Threshold field: d = distance to the source; size_min where d <= dist_min, size_max where
// d >= dist_max, and in between linear, or (sigmoid) size_min + (size_max - size_min) * s with
// s = e^(12r-6) / (1 + e^(12r-6)), r = (d - dist_min) / (dist_max - dist_min), as Gmsh does.
struct ThresholdField {
  enum class Source : uint8_t { kPoints, kBox, kFacets };
  Source source = Source::kPoints;
  std::vector<double> points;          // kPoints: x y z per point
  std::array<double, 3> lo{}, hi{};    // kBox: distance 0 inside
  std::vector<Id> facet_nodes;         // kFacets: VertsPerFacet node ids of the input mesh per facet (a side set)
  // kFacets taken from a side set of CoarsenOptions::sets: its id, which the API sends instead of the facets.
  std::optional<int32_t> side_set_id;
  double dist_min = 0, dist_max = 1;
  double size_min = 1, size_max = 1;
  bool sigmoid = false;
};

// The target size of the cells. Analytic kinds follow Gmsh (Field "Box", "Ball", "Threshold"): Box is v_in
// where lo <= x <= hi, Ball is v_in where |x - centre| < radius; outside, v_in + (d / thickness) * (v_out -
// v_in) for a distance d <= thickness from the box / ball, else v_out. QUAD4 meshes ignore z throughout.
struct SizeField {
  enum class Kind : uint8_t { kNodeValues, kCellValues, kBox, kBall, kThreshold };
  Kind kind = Kind::kBox;
  std::vector<double> values;  // kNodeValues: one per input node; kCellValues: one per input cell
  std::array<double, 3> lo{}, hi{};  // kBox, inclusive
  std::array<double, 3> centre{};    // kBall
  double radius = 0;
  double v_in = 1, v_out = 1, thickness = 0;  // kBox, kBall
  ThresholdField threshold;                  // kThreshold
  // Gradation: before coarsening, the targets of the input cells are limited so that a target is at most
  // hgrad x the target of a node-sharing neighbour (GradeSizeField). > 1, default 2; 0: off.
  double hgrad = 2;
  // Set by GradeSizeField, one per input cell (empty: none): the graded target, +inf where the gradation
  // left the cell alone. TargetSizes caps a cell's target at the limit of the input cell it comes from.
  std::vector<double> cell_limits;
};

absl::string_view SizeFieldKindName(SizeField::Kind kind);  // "node_values", "cell_values", "box", "ball", "threshold"

// INVALID_ARGUMENT naming the field for a field that does not fit `input`: a value count other than the
// node / cell count, a size that is not finite and positive, lo > hi, radius <= 0, thickness < 0,
// dist_min > dist_max or negative, hgrad neither 0 nor finite and > 1, an empty point list, a facet list that is not whole facets, a node
// id out of range.
absl::Status CheckSizeField(const Mesh& input, const SizeField& field);

// The facets of `set` as ThresholdField::facet_nodes wants them (each facet's nodes in the cell's outward
// order). INVALID_ARGUMENT naming the set for a cell or local facet out of range.
absl::StatusOr<std::vector<Id>> SideSetFacetNodes(const Mesh& mesh, const SideSet& set);

// The value of an analytic field (kBox, kBall, kThreshold with points or box) at x; `dim` 2 ignores z.
double EvaluateSizeField(const SizeField& field, const std::array<double, 3>& x, int dim);

// Target size of every cell of `mesh`, a mesh derived from `input` (or `input` itself):
//   analytic kinds: the field at the cell's centroid;
//   kCellValues / kNodeValues: the value of the input cell it comes from (cell2input, ncells() ids of
//   `input`), or the mean of that cell's node values. The field is defined on the input mesh, so a cell
//   made from several input cells takes the value of the one the provenance map names.
// Precondition: CheckSizeField(input, field) is OK.
std::vector<double> TargetSizes(const SizeField& field, const Mesh& input, const Mesh& mesh,
                                const std::vector<Id>& cell2input);

// A cell's current size: sqrt(area) for QUAD4, cbrt(volume) for HEX8 (the edge of the square / cube of the
// same measure). Area by the shoelace formula in x-y; volume from the six tetrahedra around the 0-6 diagonal.
double CellSize(const Mesh& mesh, Id c);
std::vector<double> CellSizes(const Mesh& mesh);

// Histogram bin of achieved / target: 0: < 0.25, 1: [0.25, 0.5), 2: [0.5, 1), 3: [1, 2], 4: (2, 4], 5: > 4.
// Bins 2 and 3 are "within a factor of 2".
int SizeRatioBin(double ratio);

// Fills fit->histogram / cells / within_factor_2 from the cells of `mesh` (sizes / targets), and the
// coarsened_* members from the cells with coarsened[c] != 0.
void FillSizeFit(const std::vector<double>& sizes, const std::vector<double>& targets,
                 const std::vector<uint8_t>& coarsened, SizeFit* fit);

// The 7-bin histogram bin of achieved / target (SizeFitCounts): 0: < 0.25, 1: [0.25, 0.5), 2: [0.5, 0.7),
// 3: [0.7, 1.4], 4: (1.4, 2], 5: (2, 4], 6: > 4.
int SizeFitBin(double ratio);

// Counts achieved[i] / target[i] over the i with (mask empty or mask[i] != 0).
SizeFitCounts CountSizeFit(const std::vector<double>& achieved, const std::vector<double>& target,
                           const std::vector<uint8_t>& mask = {});

// Everything of *fit but level_region_cells and gradation, for `output` (cell2input: its provenance into
// `input`, the mesh `field` is defined on): FillSizeFit with `coarsened`, and the 7-bin cell, edge and
// asked-to-coarsen counts (SizeFit).
void ReportSizeFit(const SizeField& field, const Mesh& input, const Mesh& output, const std::vector<Id>& cell2input,
                   const std::vector<uint8_t>& coarsened, SizeFit* fit);

// Gradation. Limits `targets` (one per cell of `mesh`) so that no cell's target exceeds hgrad x the target
// of a cell sharing a node with it: a Dijkstra sweep from the smallest targets outward (t[j] = min(t[j],
// t[i] x hgrad), cells popped by (target, id), so deterministic); targets only go down. hgrad 0: nothing
// changes. Reports the cells lowered and the largest ratio between node-sharing cells before grading.
SizeGradation GradeTargets(const Mesh& mesh, double hgrad, std::vector<double>* targets);

// Grades `field` on `input` (the mesh it is defined on) with field->hgrad: sets field->cell_limits to the
// graded targets of the cells it lowered (none lowered: left empty). Precondition: CheckSizeField is OK.
SizeGradation GradeSizeField(const Mesh& input, SizeField* field);

// "the field asked for x5.3 between cells 123 and 124; limited to 2 (40 cells' targets lowered)", or with
// the gradation off "... (gradation off)"; empty when the largest ratio is within the limit.
std::string GradationNote(const SizeGradation& g);

}  // namespace meshadapt::core

#endif  // MESHADAPT_CORE_SIZE_FIELD_H_
