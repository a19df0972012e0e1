// SPDX-License-Identifier: Apache-2.0
// The dual of a quad mesh: chords, traced through opposite edges.
#ifndef MESHADAPT_CORE_QUAD_DUAL_H_
#define MESHADAPT_CORE_QUAD_DUAL_H_

#include <cstdint>
#include <vector>

#include "core/ids.h"
#include "core/mesh.h"

namespace meshadapt::core {

// One quad of a chord and the local edge the chord enters it through (it leaves through entry ^ 2).
struct ChordStep {
  Id cell;
  int8_t entry;
};

struct Chord {
  std::vector<ChordStep> steps;    // in walking order
  bool closed = false;             // came back to its first quad through its first entry edge
  bool self_intersecting = false;  // some quad is crossed through both of its edge pairs
  bool self_touching = false;      // a node lies on both sides of the chord
};

// Traces the whole chord through local edge `edge` of QUAD4 cell `cell`, both ways, using facet2opp
// (BuildFacetAdjacency). An open chord runs from one mesh-boundary edge to another.
Chord TraceChord(const Mesh& mesh, const std::vector<Id>& facet2opp, Id cell, int edge);

// The two sides of a chord (steps) as node sets: side one is c[e+1], c[e+2] of each step, side two c[e+3],
// c[e]. True when no node is on both sides (the chord can be collapsed without merging a node with itself).
bool ChordSidesDisjoint(const Mesh& mesh, const std::vector<ChordStep>& steps);

}  // namespace meshadapt::core

#endif  // MESHADAPT_CORE_QUAD_DUAL_H_
