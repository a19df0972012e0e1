// SPDX-License-Identifier: Apache-2.0
#include "core/quad_dual.h"

#include <algorithm>

#include "absl/container/flat_hash_map.h"

namespace meshadapt::core {
namespace {

// Walks from `cell`, leaving through local edge `exit`, appending steps until the boundary, a repeat of
// the start (closed) or a cell already on the chord.
void Walk(const std::vector<Id>& facet2opp, Id start_cell, int start_exit, std::vector<ChordStep>* steps,
          absl::flat_hash_map<Id, uint8_t>* seen, bool* closed, bool* self_intersecting) {
  Id cell = start_cell;
  int exit = start_exit;
  while (true) {
    const Id g = facet2opp[4 * static_cast<int64_t>(cell) + exit];
    if (g == kNone) return;
    const Id next = g / 4;
    const int8_t entry = static_cast<int8_t>(g % 4);
    if (next == (*steps)[0].cell && (entry % 2) == ((*steps)[0].entry % 2)) {
      *closed = true;
      return;
    }
    // A chord is deterministic, so meeting a (cell, parity) again means a loop; meeting a cell with the
    // other parity is a self-intersection, and the chord goes on through it.
    uint8_t& mask = (*seen)[next];
    const uint8_t bit = static_cast<uint8_t>(1 << (entry % 2));
    if (mask & bit) return;
    if (mask) *self_intersecting = true;
    mask |= bit;
    steps->push_back({next, entry});
    cell = next;
    exit = entry ^ 2;
  }
}

}  // namespace

Chord TraceChord(const Mesh& mesh, const std::vector<Id>& facet2opp, Id cell, int edge) {
  (void)mesh;
  Chord chord;
  chord.steps.push_back({cell, static_cast<int8_t>(edge)});
  absl::flat_hash_map<Id, uint8_t> seen = {{cell, static_cast<uint8_t>(1 << (edge % 2))}};  // cell -> parities
  Walk(facet2opp, cell, edge ^ 2, &chord.steps, &seen, &chord.closed, &chord.self_intersecting);
  if (!chord.closed) {
    std::vector<ChordStep> back = {{cell, static_cast<int8_t>(edge ^ 2)}};
    bool closed_back = false;
    Walk(facet2opp, cell, edge, &back, &seen, &closed_back, &chord.self_intersecting);
    // Prepend the backward walk, reversed, with entries flipped to the forward direction.
    std::vector<ChordStep> steps;
    steps.reserve(back.size() + chord.steps.size() - 1);
    for (size_t i = back.size(); i-- > 1;) steps.push_back({back[i].cell, static_cast<int8_t>(back[i].entry ^ 2)});
    steps.insert(steps.end(), chord.steps.begin(), chord.steps.end());
    chord.steps = std::move(steps);
  }
  chord.self_touching = !ChordSidesDisjoint(mesh, chord.steps);
  return chord;
}

bool ChordSidesDisjoint(const Mesh& mesh, const std::vector<ChordStep>& steps) {
  std::vector<Id> one, two;
  one.reserve(2 * steps.size());
  two.reserve(2 * steps.size());
  for (const ChordStep& s : steps) {
    const Id* c = mesh.cell(s.cell);
    const int e = s.entry;
    one.push_back(c[(e + 1) % 4]);
    one.push_back(c[(e + 2) % 4]);
    two.push_back(c[(e + 3) % 4]);
    two.push_back(c[e]);
  }
  std::sort(one.begin(), one.end());
  std::sort(two.begin(), two.end());
  std::vector<Id> both;
  std::set_intersection(one.begin(), one.end(), two.begin(), two.end(), std::back_inserter(both));
  return both.empty();
}

}  // namespace meshadapt::core
