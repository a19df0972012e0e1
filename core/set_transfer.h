// SPDX-License-Identifier: Apache-2.0
// Carrying side sets and node sets through one coarsening pass (the driver's, coarsen.cc).
//
// Node sets: a node that survives stays in its sets; merged nodes are one node, in every set of its parts.
// Side sets: an output boundary facet that is the exact image of an input boundary facet (its nodes are the
// images of that facet's nodes) keeps that facet's sets. Any other output boundary facet (one the pass
// made: a merged facet, a pillow rung on the boundary) is in set S when at least half of its sample points
// (2D: at 1/4 and 3/4 along the edge; 3D: the bilinear points (1/4|3/4, 1/4|3/4)) lie on facets of S in the
// mesh given to Coarsen (not the previous pass's, so a set does not drift pass after pass). Passes keep the
// boundary (its nodes stay on the input boundary, corners kept), so every new boundary facet lies on input
// boundary facets, and a facet merged from facets of S is in S.
#ifndef MESHADAPT_CORE_SET_TRANSFER_H_
#define MESHADAPT_CORE_SET_TRANSFER_H_

#include <array>
#include <memory>
#include <cstdint>
#include <string>
#include <vector>

#include "core/coarsen.h"
#include "core/ids.h"
#include "core/mesh.h"
#include "core/mesh_sets.h"
#include "core/pass_common.h"
#include "core/submesh.h"

namespace meshadapt::core {

// The facets of the side sets of the mesh given to Coarsen, for point queries.
class SetGeometry {
 public:
  SetGeometry(const Mesh& mesh, const MeshSets& sets);
  // Indices (into sets.side_sets) of the sets with a facet containing q (within 1e-6 of its size), sorted.
  std::vector<int> SetsAt(const std::array<double, 3>& q) const;

 private:
  class Index;
  std::shared_ptr<const Index> index_;
};

struct PassSets {
  MeshSets sets;  // side sets in the stitched mesh's cell numbering; node sets filled by FinishPassSets
  std::vector<std::vector<Id>> node_full;    // per node set: surviving `work` nodes outside the submesh
  std::vector<std::vector<Id>> node_result;  // per node set: pass output nodes
  std::vector<std::string> emptied;          // "side set 3 (name)" for each set the pass would empty
  std::vector<Id> emptied_nodes;             // pass output nodes next to what an emptied set lost
};

// `sets` are on `work`; `sub` its submesh the pass ran on; `pass` the pass result (after smoothing).
PassSets CarrySetsThroughPass(const Mesh& work, const MeshSets& sets, const Submesh& sub, const PassResult& pass,
                              const SetGeometry& geometry);

// Boundary nodes where side-set membership changes (the ends of a set's boundary pieces). The driver keeps
// them where they are (smoothing does not slide them), so a set does not drift along the boundary.
std::vector<uint8_t> SetBoundaryNodes(const Mesh& mesh, const MeshSets& sets);

// The node sets in the stitched numbering (Stitch's node maps), sorted.
MeshSets FinishPassSets(PassSets carried, const std::vector<Id>& full2out, const std::vector<Id>& result2out);

// The per-block, per-side-set and per-node-set counts of a coarsening run: before on `in` and `in_sets`,
// after on `out` and `out_sets` (the same sets, carried), block names from in_sets.
void ReportSetCounts(const Mesh& in, const MeshSets& in_sets, const Mesh& out, const MeshSets& out_sets,
                     CoarsenDiagnostics* diag);

}  // namespace meshadapt::core

#endif  // MESHADAPT_CORE_SET_TRANSFER_H_
