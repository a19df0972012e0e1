// SPDX-License-Identifier: Apache-2.0
// Coarsening to a target size field: nested regions and levels derived from the field (design
// coarsening.md section 2.5), each level one Coarsen run on the cells still twice too fine.
#ifndef MESHADAPT_CORE_SIZE_COARSEN_H_
#define MESHADAPT_CORE_SIZE_COARSEN_H_

#include <cstdint>
#include <vector>

#include "absl/status/statusor.h"
#include "core/coarsen.h"
#include "core/mesh.h"
#include "core/size_field.h"

namespace meshadapt::core {

// How a level's region is derived from the targets.
struct MarkOptions {
  // Mark cells whose target >= ratio * current size. sqrt(2): coarsen where the coarsened size (twice the
  // current) is nearer the target than the current size, in ratio, so results straddle their targets
  // (within [1/sqrt(2), sqrt(2)] ideally). With 2, every cell ends finer than its target and each level's
  // transition lands where the target is twice its size (measured: 57-73% of the coarsened cells within a
  // factor of 2, against 86-96% with sqrt(2), on the tests' quad fields).
  double ratio = 1.4142135623730951;
  int closing = 1;     // layers of morphological closing: fills gaps and holes up to 2 * closing cells
  int opening = 2;     // layers of opening: drops parts narrower than 2 * opening + 1 cells (no pair fits)
  int grow = 0;        // layers of dilation last (within `allowed`): local simplification needs the nodes
                       // around a marked cell movable, so the cells around it join the region
};

// What CoarsenToSize uses by default: for HEX8 (dual passes) MarkOptions{}; for QUAD4 (local
// simplification ranked by the targets, no pair to fit) no opening and one layer of growth.
MarkOptions DefaultMarkOptions(CellType type);

// Shares of cells whose size / target is within [0.5, 2] and within [0.7, 1.4] (MMG's band for edges).
SizeShares MeasureSizeShares(const std::vector<double>& sizes, const std::vector<double>& targets);

inline constexpr double kMinSizeGain = 0.002;

// The cells to coarsen one level: target[c] >= ratio * size[c] and allowed[c] (empty: every cell), then a
// closing (within `allowed`) and an opening, on the graph of cells sharing a node. The mesh boundary counts
// as neither marked nor unmarked, so a marked part touching it keeps touching it.
std::vector<uint8_t> MarkForCoarsening(const Mesh& mesh, const std::vector<double>& target,
                                       const std::vector<double>& size, const std::vector<uint8_t>& allowed,
                                       const MarkOptions& options = {});

// Removes from `mask` every cell sharing a node with a cell outside it, `layers` times.
void ErodeCells(const Mesh& mesh, int layers, std::vector<uint8_t>* mask);

// Coarsens `mesh` towards the sizes of `field`, level by level (at most options.levels; options.region is
// ignored): each level marks the cells of the current mesh whose target is at least mark.ratio their size
// (MarkForCoarsening; `mark` null: DefaultMarkOptions), restricted, after the first level, to the cells
// made from the previous level's region less its outer layer (HEX8: so regions nest and transitions do not
// stack) or (QUAD4) to the cells made from the first level's region less their outer layer, and coarsens
// them one level with Coarsen (QUAD4 with options.quad_method kAuto: local simplification with the targets
// as its ranking, CoarsenOptions::local_target_sizes); it stops when nothing is marked, a level changes
// nothing, a level's fit gain is below kMinSizeGain, or a level lowers the fit (that level is dropped).
// Each level's gain goes to diagnostics.notes ("level k: size fit ...") and to *gains when not null. The result keeps every
// guarantee of Coarsen with the first level's region as the region (cells sharing no node with it are
// bit-identical), its provenance maps compose the levels', and diagnostics.size_fit reports achieved /
// target size per output cell. options.sets go through every level (each level's set guard keeps them
// non-empty) to result.sets, with their counts, the blocks' and the guard's back-outs in the diagnostics
// as Coarsen reports them. Errors: those of Coarsen, and INVALID_ARGUMENT from CheckSizeField and
// ValidateSets.
absl::StatusOr<CoarsenResult> CoarsenToSize(const Mesh& mesh, const SizeField& field, const CoarsenOptions& options,
                                            const MarkOptions* mark = nullptr,
                                            std::vector<SizeLevelGain>* gains = nullptr);

}  // namespace meshadapt::core

#endif  // MESHADAPT_CORE_SIZE_COARSEN_H_
