// SPDX-License-Identifier: Apache-2.0
// Region-only coarsening: cut out the part of a mesh a Coarsen run may change (the region and
// kPieceLayers layers of cells around it), coarsen that piece alone (in process or on a server: only the
// piece travels), and stitch the result back. The stitched mesh, maps and sets are byte-identical to
// Coarsen on the whole mesh: the piece's run makes the same cuts and commits as the whole mesh's (every
// cut of a run lies within one layer of its region), and the stitch restores the whole run's numbering.
#ifndef MESHADAPT_CORE_REGION_PIECE_H_
#define MESHADAPT_CORE_REGION_PIECE_H_

#include <memory>
#include <string>

#include "absl/status/statusor.h"
#include "core/coarsen.h"
#include "core/mesh.h"
#include "core/submesh.h"

namespace meshadapt::core {

// Layers of cells kept around the region: a run's cuts take one (the cells sharing a node with the region);
// the second keeps every node of those cuts out of the piece's rim, and the third keeps the rim's faces,
// which a piece's boundary model sees as boundary, a layer away from every boundary facet a pass judges.
constexpr int kPieceLayers = 3;

struct RegionPiece {
  Submesh cut;              // the piece, with its maps to the whole mesh; vert_is_cut: the frozen nodes
  CoarsenOptions options;   // for Coarsen(cut.mesh, options): region and sets in piece ids, options.piece set
  double input_mean_quality = 0;  // the whole mesh's, for the stitched diagnostics
  std::string seam_note;           // Coarsen's note on the whole mesh's seam, if it has one
};

// Cuts the piece for Coarsen(mesh, options). validation: the caller's Validate report of `mesh` run with
// keep_quality (may be null: quality and coincident nodes are computed here). Errors: those Coarsen gives
// for a bad region, sets or mesh; UNIMPLEMENTED for a size field (its regions are not known up front).
absl::StatusOr<RegionPiece> CutRegionPiece(const Mesh& mesh, const CoarsenOptions& options,
                                           const ValidationReport* validation = nullptr);

// Whether sending the piece pays against sending the whole mesh: the piece holds at most a quarter of the
// mesh's cells (the cut and the stitch are a few linear sweeps on the client; the wire and the server's
// validation follow the cells sent).
bool RegionPiecePays(const RegionPiece& piece, const Mesh& mesh);

// The whole mesh's result from Coarsen(piece.cut.mesh, piece.options), as Coarsen(mesh, options) gives it.
// FAILED_PRECONDITION if the piece's run changed a cell at its rim (the whole mesh's run could differ
// there: use the whole mesh).
absl::StatusOr<CoarsenResult> StitchRegionPiece(const Mesh& mesh, const CoarsenOptions& options,
                                                const RegionPiece& piece, CoarsenResult piece_result);

// CutRegionPiece, Coarsen on the piece, StitchRegionPiece: Coarsen(mesh, options) at the cost of the piece.
absl::StatusOr<CoarsenResult> CoarsenRegionOnly(const Mesh& mesh, const CoarsenOptions& options,
                                                const ValidationReport* validation = nullptr);

}  // namespace meshadapt::core

#endif  // MESHADAPT_CORE_REGION_PIECE_H_
