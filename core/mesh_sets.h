// SPDX-License-Identifier: Apache-2.0
// Named sets on a mesh, as Exodus II has them: side sets (boundary facets, each a cell and its local facet),
// node sets, and block names. Gmsh carries the same data as physical groups of lower-dimensional cells;
// the conversions are here so every format and the coarsening agree on one form.
#ifndef MESHADAPT_CORE_MESH_SETS_H_
#define MESHADAPT_CORE_MESH_SETS_H_

#include <array>
#include <cstdint>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "core/ids.h"
#include "core/mesh.h"

namespace meshadapt::core {

// A named set of boundary facets. Facet k is local facet local_facets[k] (reference_cell.h numbering) of
// cell cells[k]; a facet appears at most once.
struct SideSet {
  int32_t id = 0;
  std::string name;
  std::vector<Id> cells;
  std::vector<int8_t> local_facets;
  Id size() const { return static_cast<Id>(cells.size()); }
  bool operator==(const SideSet&) const = default;
};

// A named set of nodes, each listed once.
struct NodeSet {
  int32_t id = 0;
  std::string name;
  std::vector<Id> nodes;
  Id size() const { return static_cast<Id>(nodes.size()); }
  bool operator==(const NodeSet&) const = default;
};

struct MeshSets {
  std::vector<SideSet> side_sets;
  std::vector<NodeSet> node_sets;
  std::map<int32_t, std::string> block_names;  // block id -> name (blocks without a name are absent)
  bool empty() const { return side_sets.empty() && node_sets.empty() && block_names.empty(); }
  bool operator==(const MeshSets&) const = default;
};

// INVALID_ARGUMENT naming the set and the entry: a cell or node out of range, a local facet out of range,
// a facet that is not on the mesh boundary, an entry listed twice, arrays of different lengths.
// A facet's nodes sorted, padded with kNone: equal for every orientation of the same facet.
using FacetKey = std::array<Id, 4>;
FacetKey SortedKey(const Id* v, int n);

absl::Status ValidateSets(const Mesh& mesh, const MeshSets& sets);

// Gmsh physical names: (dimension, physical tag) -> name.
using PhysicalNames = std::map<std::pair<int, int32_t>, std::string>;

// Sets from a file's lower-dimensional cells. Per physical tag: its cells of dimension Dim(mesh) - 1 that
// are boundary facets make a side set (in cell order); its points make a node set (their nodes, first
// appearance order). Block names come from the names of dimension Dim(mesh). Cells with tag 0 (no physical
// group), facet cells off the boundary (an interface line) and lines of a hex mesh are no set: they go to
// `rest` unchanged (so a group along the boundary and an interface keeps both parts, under one tag).
MeshSets SetsFromLowerCells(const Mesh& mesh, const LowerDimCells& lower, const PhysicalNames& names,
                            LowerDimCells* rest);

// The inverse: each side-set facet as a lower cell (its nodes in the cell's outward order) tagged with the
// set id, each node-set node as a point; the names for Gmsh's $PhysicalNames.
LowerDimCells LowerCellsFromSets(const Mesh& mesh, const MeshSets& sets, PhysicalNames* names);

// Cells per block id.
std::map<int32_t, int64_t> CountBlocks(const Mesh& mesh);

// Sorts each set (side sets by cell then facet, node sets by node) and drops repeats.
void NormalizeSets(MeshSets* sets);

}  // namespace meshadapt::core

#endif  // MESHADAPT_CORE_MESH_SETS_H_
