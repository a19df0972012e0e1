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
};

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
// (MarkForCoarsening), restricted, after the first level, to the cells made from the previous level's
// region less its outer layer (so regions nest and transitions do not stack), and coarsens them one level
// with Coarsen; it stops when nothing is marked or a level changes nothing. The result keeps every
// guarantee of Coarsen with the first level's region as the region (cells sharing no node with it are
// bit-identical), its provenance maps compose the levels', and diagnostics.size_fit reports achieved /
// target size per output cell. options.sets go through every level (each level's set guard keeps them
// non-empty) to result.sets, with their counts, the blocks' and the guard's back-outs in the diagnostics
// as Coarsen reports them. Errors: those of Coarsen, and INVALID_ARGUMENT from CheckSizeField and
// ValidateSets.
absl::StatusOr<CoarsenResult> CoarsenToSize(const Mesh& mesh, const SizeField& field, const CoarsenOptions& options,
                                            const MarkOptions& mark = {});

}  // namespace meshadapt::core

#endif  // MESHADAPT_CORE_SIZE_COARSEN_H_
