// SPDX-License-Identifier: Apache-2.0
// Sort-based adjacency: facet matching, unique edges, vertex-to-cells. Built by free functions from a Mesh
// and passed around explicitly, so nothing goes stale.
#ifndef MESHADAPT_CORE_ADJACENCY_H_
#define MESHADAPT_CORE_ADJACENCY_H_

#include <vector>

#include "absl/status/statusor.h"
#include "core/csr.h"
#include "core/ids.h"
#include "core/mesh.h"

namespace meshadapt::core {

// Matches the facets (edges of quads, faces of hexes) of `mesh`. Facet f = c * FacetsPerCell + lf is local
// facet lf of cell c (reference_cell.h).
//   returns facet2opp: FacetsPerCell * ncells entries, the matching facet of the neighbour, or kNone on the
//   boundary.
// Precondition: vertex ids in range (Validate checks it first).
// Errors (INVALID_ARGUMENT, naming the facet's nodes and the cells): a facet shared by more than two cells
// (non-manifold), or two neighbours that list their shared facet in the same cyclic order (inconsistent
// orientation).
// Facets are bucketed by their smallest vertex with a counting sort and matched inside each bucket, several
// times faster than a std::sort of all facet keys (tests/bench). Two quad faces match when they have the
// same four vertices in the same cyclic arrangement (either direction).
absl::StatusOr<std::vector<Id>> BuildFacetAdjacency(const Mesh& mesh);

// The unique edges of a mesh.
//   edge2verts:     2 * nedges() vertex ids, each pair (lo, hi) with lo < hi; edges sorted by (lo, hi)
//   cell_edge2edge: EdgesPerCell * ncells edge ids; local edge le of cell c is c * EdgesPerCell + le
struct EdgeTable {
  std::vector<Id> edge2verts;
  std::vector<Id> cell_edge2edge;
  Id nedges() const { return static_cast<Id>(edge2verts.size() / 2); }
};
// Precondition: vertex ids in range.
EdgeTable BuildEdgeTable(const Mesh& mesh);

// vert2cells: row v lists the cells using vertex v, in increasing order. Precondition: ids in range.
Csr BuildVertexToCells(const Mesh& mesh);

// The vertex ids of facet f, in the cell's local order (reference_cell.h), written to out[0..VertsPerFacet).
void FacetVerts(const Mesh& mesh, Id f, Id* out);

}  // namespace meshadapt::core

#endif  // MESHADAPT_CORE_ADJACENCY_H_
