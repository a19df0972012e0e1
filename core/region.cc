// SPDX-License-Identifier: Apache-2.0
#include "core/region.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <queue>
#include <utility>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "absl/types/span.h"
#include "core/adjacency.h"
#include "core/csr.h"
#include "core/parallel.h"
#include "core/reference_cell.h"

namespace meshadapt::core {
namespace {

absl::Status CheckFinite(absl::string_view field, int axis, double value) {
  if (std::isfinite(value)) return absl::OkStatus();
  return absl::InvalidArgumentError(absl::StrCat("region.", field, "[", axis, "] = ", value, " is not finite"));
}

// The axes a box or sphere constrains: z is ignored for planar meshes.
int SpatialAxes(const Mesh& mesh) { return mesh.cell_type == CellType::kQuad4 ? 2 : 3; }

std::array<double, 3> Centroid(const Mesh& mesh, Id c) {
  std::array<double, 3> x{};
  const Id* cv = mesh.cell(c);
  for (int i = 0; i < mesh.verts_per_cell(); ++i) {
    for (int k = 0; k < 3; ++k) x[k] += mesh.coords[3 * static_cast<int64_t>(cv[i]) + k];
  }
  for (double& xk : x) xk /= mesh.verts_per_cell();
  return x;
}

absl::StatusOr<std::vector<uint8_t>> SelectBox(const Mesh& mesh, const Region& region, int threads) {
  const int axes = SpatialAxes(mesh);
  for (int k = 0; k < axes; ++k) {
    if (absl::Status s = CheckFinite("lo", k, region.lo[k]); !s.ok()) return s;
    if (absl::Status s = CheckFinite("hi", k, region.hi[k]); !s.ok()) return s;
    if (region.lo[k] > region.hi[k]) {
      return absl::InvalidArgumentError(
          absl::StrCat("region.lo[", k, "] = ", region.lo[k], " is greater than region.hi[", k, "] = ", region.hi[k]));
    }
  }
  std::vector<uint8_t> mask(mesh.ncells(), 0);
  ParallelFor(mesh.ncells(), threads, [&](int64_t c) {
    const std::array<double, 3> x = Centroid(mesh, static_cast<Id>(c));
    bool inside = true;
    for (int k = 0; k < axes; ++k) inside = inside && x[k] >= region.lo[k] && x[k] <= region.hi[k];
    mask[c] = inside;
  });
  return mask;
}

absl::StatusOr<std::vector<uint8_t>> SelectSphere(const Mesh& mesh, const Region& region, int threads) {
  const int axes = SpatialAxes(mesh);
  for (int k = 0; k < axes; ++k) {
    if (absl::Status s = CheckFinite("centre", k, region.centre[k]); !s.ok()) return s;
  }
  if (!std::isfinite(region.radius)) {
    return absl::InvalidArgumentError(absl::StrCat("region.radius = ", region.radius, " is not finite"));
  }
  if (region.radius <= 0) {
    return absl::InvalidArgumentError(absl::StrCat("region.radius = ", region.radius, " must be positive"));
  }
  const double r2 = region.radius * region.radius;
  std::vector<uint8_t> mask(mesh.ncells(), 0);
  ParallelFor(mesh.ncells(), threads, [&](int64_t c) {
    const std::array<double, 3> x = Centroid(mesh, static_cast<Id>(c));
    double d2 = 0;
    for (int k = 0; k < axes; ++k) d2 += (x[k] - region.centre[k]) * (x[k] - region.centre[k]);
    mask[c] = d2 <= r2;
  });
  return mask;
}

absl::StatusOr<std::vector<uint8_t>> SelectCells(const Mesh& mesh, const Region& region) {
  if (region.cells.empty()) return absl::InvalidArgumentError("region.cells is empty: list at least one cell");
  std::vector<uint8_t> mask(mesh.ncells(), 0);
  for (size_t i = 0; i < region.cells.size(); ++i) {
    const Id c = region.cells[i];
    if (c < 0 || c >= mesh.ncells()) {
      return absl::InvalidArgumentError(
          absl::StrCat("region.cells[", i, "] = ", c, " is out of range: the mesh has ", mesh.ncells(), " cells"));
    }
    mask[c] = 1;
  }
  return mask;
}

absl::StatusOr<std::vector<uint8_t>> SelectBlocks(const Mesh& mesh, const Region& region) {
  if (region.blocks.empty()) return absl::InvalidArgumentError("region.blocks is empty: list at least one block");
  std::vector<int32_t> blocks = region.blocks;
  std::sort(blocks.begin(), blocks.end());
  std::vector<uint8_t> mask(mesh.ncells(), 0);
  for (Id c = 0; c < mesh.ncells() && c < static_cast<Id>(mesh.cell_blocks.size()); ++c) {
    mask[c] = std::binary_search(blocks.begin(), blocks.end(), mesh.cell_blocks[c]);
  }
  return mask;
}

// The cells around one node, in counter-clockwise order; `cyclic` unless the node is on the mesh boundary.
// A pinched node (two fans of cells meeting only at it) has several.
struct Fan {
  std::vector<Id> cells;
  bool cyclic = false;
};

int LocalIndex(const Id* cell, Id v) {
  for (int i = 0; i < 4; ++i) {
    if (cell[i] == v) return i;
  }
  return -1;
}

// QUAD4: local facet lf runs from vertex lf to lf + 1. Around corner k the next cell counter-clockwise lies
// across facet k + 3 (which ends at the node; the neighbour starts its copy of it there), the previous one
// across facet k (the neighbour ends its copy there).
void FansAround(const Mesh& mesh, const std::vector<Id>& facet2opp, Id v, absl::Span<const Id> cells,
                std::vector<Fan>* fans) {
  fans->clear();
  std::vector<uint8_t> seen(cells.size(), 0);
  auto mark = [&](Id c) {
    const auto it = std::lower_bound(cells.begin(), cells.end(), c);
    if (it != cells.end() && *it == c) seen[it - cells.begin()] = 1;
  };
  const size_t limit = cells.size();
  for (size_t i = 0; i < cells.size(); ++i) {
    if (seen[i]) continue;
    // Walk clockwise to the fan's first cell (or all the way round).
    Id c = cells[i];
    int k = LocalIndex(mesh.cell(c), v);
    bool cyclic = false;
    for (size_t steps = 0; steps < limit; ++steps) {
      const Id f = facet2opp[4 * static_cast<int64_t>(c) + k];
      if (f == kNone) break;
      const Id prev = f / 4;
      if (prev == cells[i]) {
        cyclic = true;
        break;
      }
      c = prev;
      k = (f % 4 + 1) % 4;
    }
    if (cyclic) {
      c = cells[i];
      k = LocalIndex(mesh.cell(c), v);
    }
    Fan fan;
    fan.cyclic = cyclic;
    const Id first = c;
    for (size_t steps = 0; steps < limit; ++steps) {
      fan.cells.push_back(c);
      mark(c);
      const Id f = facet2opp[4 * static_cast<int64_t>(c) + (k + 3) % 4];
      if (f == kNone || f / 4 == first) break;
      c = f / 4;
      k = f % 4;
    }
    fans->push_back(std::move(fan));
  }
}

// A maximal stretch of consecutive cells of one fan, all selected or all not.
struct Stretch {
  std::vector<Id> cells;
  bool locked = false;  // (gaps) holds a cell that may not be added back
  Id min_cell = 0;
};

class Shaper {
 public:
  Shaper(const Mesh& mesh, const std::vector<Id>& facet2opp, int64_t budget, std::vector<uint8_t>* selected)
      : mesh_(mesh),
        facet2opp_(facet2opp),
        nfacets_(FacetsPerCell(mesh.cell_type)),
        budget_(budget),
        sel_(*selected),
        locked_(mesh.ncells(), 0),
        queued_cell_(mesh.ncells(), 0),
        queued_node_(mesh.nverts(), 0) {
    if (mesh.cell_type == CellType::kQuad4) vert2cells_ = BuildVertexToCells(mesh);
  }

  int64_t Run() {
    for (Id c = 0; c < mesh_.ncells(); ++c) {
      if (sel_[c]) {
        PushNeighbours(c);
        PushNodes(c);
      }
    }
    // Each cell is added at most once and removed at most once (then locked), so this ends; the cap is a
    // safety net only.
    int64_t steps = 0;
    const int64_t max_steps = 8 * (static_cast<int64_t>(mesh_.ncells()) + mesh_.nverts()) + 16;
    while (steps++ < max_steps) {
      if (!cells_.empty()) {
        const Id c = cells_.top();
        cells_.pop();
        queued_cell_[c] = 0;
        Close(c);
        continue;
      }
      if (nodes_.empty()) break;
      const Id v = nodes_.top();
      nodes_.pop();
      queued_node_[v] = 0;
      if (mesh_.cell_type == CellType::kQuad4) MakeManifold(v);
    }
    return added_ - removed_;
  }

 private:
  Id Neighbour(Id c, int lf) const {
    const Id f = facet2opp_[static_cast<int64_t>(c) * nfacets_ + lf];
    return f == kNone ? kNone : f / nfacets_;
  }

  void PushNeighbours(Id c) {
    for (int lf = 0; lf < nfacets_; ++lf) {
      const Id n = Neighbour(c, lf);
      if (n != kNone && !sel_[n] && !locked_[n] && !queued_cell_[n]) {
        queued_cell_[n] = 1;
        cells_.push(n);
      }
    }
  }

  void PushNodes(Id c) {
    if (mesh_.cell_type != CellType::kQuad4) return;
    const Id* cv = mesh_.cell(c);
    for (int i = 0; i < mesh_.verts_per_cell(); ++i) {
      if (!queued_node_[cv[i]]) {
        queued_node_[cv[i]] = 1;
        nodes_.push(cv[i]);
      }
    }
  }

  void Add(Id c) {
    sel_[c] = 1;
    --budget_;
    ++added_;
    PushNeighbours(c);
    PushNodes(c);
  }

  void Remove(Id c) {
    sel_[c] = 0;
    locked_[c] = 1;  // never added back: that is what bounds the iteration
    ++removed_;
    PushNodes(c);
  }

  // Closing: an outside cell against the selection on two or more facets would make a doublet.
  void Close(Id c) {
    if (sel_[c] || locked_[c] || budget_ <= 0) return;
    int shared = 0;
    for (int lf = 0; lf < nfacets_; ++lf) {
      const Id n = Neighbour(c, lf);
      shared += n != kNone && sel_[n];
    }
    if (shared >= 2) Add(c);
  }

  // A pinched node (fans meeting only at it) is judged per fan: the fans share no facet at the node.
  void MakeManifold(Id v) {
    // One selected cell, or all of them, is one fan per mesh fan: the common case, without the walk.
    const absl::Span<const Id> around = vert2cells_.row(v);
    const auto nsel = std::count_if(around.begin(), around.end(), [&](Id c) { return sel_[c] != 0; });
    if (nsel <= 1 || nsel == static_cast<int64_t>(around.size())) return;
    FansAround(mesh_, facet2opp_, v, around, &fans_);
    for (const Fan& fan : fans_) RepairFan(fan);
  }

  void RepairFan(const Fan& fan) {
    // Runs of selected cells and the gaps between them. A cyclic fan is read from an unselected cell so that
    // no run wraps around.
    std::vector<Id> order = fan.cells;
    if (fan.cyclic) {
      const auto it = std::find_if(order.begin(), order.end(), [&](Id c) { return !sel_[c]; });
      if (it == order.end()) return;
      std::rotate(order.begin(), it, order.end());
    }
    std::vector<Stretch> runs, gaps;
    for (size_t i = 0; i < order.size();) {
      const bool s = sel_[order[i]];
      Stretch r{{}, false, order[i]};
      for (; i < order.size() && static_cast<bool>(sel_[order[i]]) == s; ++i) {
        r.cells.push_back(order[i]);
        r.locked = r.locked || locked_[order[i]];
        r.min_cell = std::min(r.min_cell, order[i]);
      }
      (s ? runs : gaps).push_back(std::move(r));
    }
    if (runs.size() <= 1) return;
    // An open fan's leading and trailing gaps separate nothing; a cyclic fan's first and last gaps are one
    // gap through the wrap-around.
    if (!fan.cyclic) {
      if (!sel_[order.front()]) gaps.erase(gaps.begin());
      if (!sel_[order.back()]) gaps.pop_back();
    } else if (!sel_[order.back()]) {
      Stretch& first = gaps.front();
      const Stretch& last = gaps.back();
      first.cells.insert(first.cells.end(), last.cells.begin(), last.cells.end());
      first.locked = first.locked || last.locked;
      first.min_cell = std::min(first.min_cell, last.min_cell);
      gaps.pop_back();
    }

    // Fill all gaps but one of a cyclic fan (the largest stays open), every gap of an open one; the smaller
    // gaps first.
    const size_t need = runs.size() - 1;
    std::vector<const Stretch*> fillable;
    for (const Stretch& g : gaps) {
      if (!g.locked) fillable.push_back(&g);
    }
    std::sort(fillable.begin(), fillable.end(), [](const Stretch* a, const Stretch* b) {
      return a->cells.size() != b->cells.size() ? a->cells.size() < b->cells.size() : a->min_cell < b->min_cell;
    });
    if (fillable.size() >= need && (fan.cyclic || fillable.size() == gaps.size())) {
      int64_t cost = 0;
      for (size_t i = 0; i < need; ++i) cost += static_cast<int64_t>(fillable[i]->cells.size());
      if (cost <= budget_) {
        for (size_t i = 0; i < need; ++i) {
          for (Id c : fillable[i]->cells) Add(c);
        }
        return;
      }
    }
    // Past the cap, or a gap holds a dropped cell: keep the largest run, drop the others.
    size_t keep = 0;
    for (size_t i = 1; i < runs.size(); ++i) {
      if (runs[i].cells.size() > runs[keep].cells.size() ||
          (runs[i].cells.size() == runs[keep].cells.size() && runs[i].min_cell < runs[keep].min_cell)) {
        keep = i;
      }
    }
    for (size_t i = 0; i < runs.size(); ++i) {
      if (i == keep) continue;
      for (Id c : runs[i].cells) Remove(c);
    }
  }

  const Mesh& mesh_;
  const std::vector<Id>& facet2opp_;
  const int nfacets_;
  int64_t budget_;
  std::vector<uint8_t>& sel_;
  std::vector<uint8_t> locked_, queued_cell_, queued_node_;
  Csr vert2cells_;
  // Min-heaps: cells and nodes are processed in increasing id order, so the result is deterministic.
  std::priority_queue<Id, std::vector<Id>, std::greater<Id>> cells_, nodes_;
  std::vector<Fan> fans_;
  int64_t added_ = 0, removed_ = 0;
};

}  // namespace

absl::StatusOr<std::vector<uint8_t>> SelectRegion(const Mesh& mesh, const Region& region, int threads) {
  switch (region.kind) {
    case Region::Kind::kBox:
      return SelectBox(mesh, region, threads);
    case Region::Kind::kSphere:
      return SelectSphere(mesh, region, threads);
    case Region::Kind::kCells:
      return SelectCells(mesh, region);
    case Region::Kind::kBlocks:
      return SelectBlocks(mesh, region);
  }
  return absl::InvalidArgumentError(absl::StrCat("region.kind = ", static_cast<int>(region.kind), " is unknown"));
}

namespace {

// HEX8: around every node and every edge, the region cells must be connected through the faces that contain
// that node or edge; otherwise the region touches itself there and its pillow would be non-manifold (a face
// of four hexes). The smaller pieces leave the region (largest piece kept; ties: the lowest cell id), never
// the other way round, so this only shrinks. Returns the number of cells dropped.
int64_t DropNonManifoldHex(const Mesh& mesh, const std::vector<Id>& facet2opp, std::vector<uint8_t>* in) {
  std::vector<uint8_t>& sel = *in;
  const Csr vert2cells = BuildVertexToCells(mesh);
  int64_t dropped = 0;
  std::vector<Id> group, comp_of;
  // A check's answer depends only on which cells around its node or edge are selected, and cells only ever
  // leave: a node or edge checked at tick t (the selection around it then connected) needs no check again
  // until a cell of its node's fan drops after t. Same answer as checking everything each sweep, several
  // times cheaper (an edge is shared by four cells of a grid, and the last sweep finds nothing).
  int64_t tick = 0;
  std::vector<int64_t> drop_tick(mesh.ncells(), 0), node_tick(mesh.nverts(), 0);
  std::vector<int64_t> edge_tick(static_cast<size_t>(mesh.ncells()) * Hex8::kEdges, 0);
  auto unchanged_since = [&](Id v, int64_t t) {
    if (t == 0) return false;
    for (Id c : vert2cells.row(v)) {
      if (drop_tick[c] > t) return false;
    }
    return true;
  };
  // Keeps the largest face-connected piece of `group` (cells sharing a face that holds all of `verts`).
  auto split = [&](const Id* verts, int nverts) {
    if (group.size() < 2) return false;
    std::sort(group.begin(), group.end());
    comp_of.assign(group.size(), kNone);
    std::vector<int64_t> sizes;
    std::vector<Id> queue;
    for (size_t i = 0; i < group.size(); ++i) {
      if (comp_of[i] != kNone) continue;
      const Id comp = static_cast<Id>(sizes.size());
      sizes.push_back(0);
      queue.assign(1, static_cast<Id>(i));
      comp_of[i] = comp;
      while (!queue.empty()) {
        const Id k = queue.back();
        queue.pop_back();
        ++sizes[comp];
        const Id c = group[k];
        const Id* cv = mesh.cell(c);
        for (int f = 0; f < 6; ++f) {
          const auto& fv = Hex8::kFacet2Verts[f];
          int hits = 0;
          for (int8_t j : fv) {
            for (int t = 0; t < nverts; ++t) hits += cv[j] == verts[t];
          }
          if (hits < nverts) continue;
          const Id g = facet2opp[6 * static_cast<int64_t>(c) + f];
          if (g == kNone) continue;
          const auto it = std::lower_bound(group.begin(), group.end(), g / 6);
          if (it == group.end() || *it != g / 6) continue;
          const size_t at = static_cast<size_t>(it - group.begin());
          if (comp_of[at] == kNone) {
            comp_of[at] = comp;
            queue.push_back(static_cast<Id>(at));
          }
        }
      }
    }
    if (sizes.size() < 2) return false;
    const Id keep = static_cast<Id>(std::max_element(sizes.begin(), sizes.end()) - sizes.begin());
    for (size_t i = 0; i < group.size(); ++i) {
      if (comp_of[i] != keep) {
        sel[group[i]] = 0;
        drop_tick[group[i]] = tick;
        ++dropped;
      }
    }
    return true;
  };
  for (bool changed = true; changed;) {
    changed = false;
    for (Id v = 0; v < mesh.nverts(); ++v) {
      if (unchanged_since(v, node_tick[v])) continue;
      group.clear();
      for (Id c : vert2cells.row(v)) {
        if (sel[c]) group.push_back(c);
      }
      ++tick;
      changed |= split(&v, 1);
      node_tick[v] = tick;
    }
    for (Id c = 0; c < mesh.ncells(); ++c) {
      if (!sel[c]) continue;
      const Id* cv = mesh.cell(c);
      for (int le = 0; le < Hex8::kEdges; ++le) {
        const auto& e = Hex8::kEdge2Verts[le];
        const Id ev[2] = {cv[e[0]], cv[e[1]]};
        if (unchanged_since(ev[0], edge_tick[Hex8::kEdges * static_cast<size_t>(c) + le])) continue;
        group.clear();
        for (Id d : vert2cells.row(ev[0])) {
          if (!sel[d]) continue;
          const Id* dv = mesh.cell(d);
          if (std::find(dv, dv + 8, ev[1]) != dv + 8) group.push_back(d);
        }
        ++tick;
        changed |= split(ev, 2);
        // The answer holds for this edge in every cell still holding it.
        for (Id d : group) {
          if (!sel[d]) continue;
          const Id* dv = mesh.cell(d);
          for (int ld = 0; ld < Hex8::kEdges; ++ld) {
            const Id a = dv[Hex8::kEdge2Verts[ld][0]], b = dv[Hex8::kEdge2Verts[ld][1]];
            if ((a == ev[0] && b == ev[1]) || (a == ev[1] && b == ev[0])) {
              edge_tick[Hex8::kEdges * static_cast<size_t>(d) + ld] = tick;
            }
          }
        }
        if (!sel[c]) break;
      }
    }
  }
  return dropped;
}

}  // namespace

// HEX8: closing (faces for edges), then the manifold condition around nodes and edges by dropping cells.
int64_t ShapeRegion(const Mesh& mesh, const std::vector<Id>& facet2opp, double max_growth,
                    std::vector<uint8_t>* cell_in_region) {
  if (cell_in_region == nullptr || static_cast<Id>(cell_in_region->size()) != mesh.ncells() ||
      facet2opp.size() != static_cast<size_t>(mesh.ncells()) * FacetsPerCell(mesh.cell_type)) {
    return 0;
  }
  int64_t initial = 0;
  for (uint8_t s : *cell_in_region) initial += s != 0;
  if (initial == 0) return 0;
  for (uint8_t& s : *cell_in_region) s = s != 0;
  const double cap = max_growth > 0 ? std::floor(max_growth * initial) : 0;  // NaN: no growth
  Shaper shaper(mesh, facet2opp, static_cast<int64_t>(std::min(cap, 9e18)), cell_in_region);
  const int64_t added = shaper.Run();
  if (mesh.cell_type != CellType::kHex8) return added;
  return added - DropNonManifoldHex(mesh, facet2opp, cell_in_region);
}

}  // namespace meshadapt::core
