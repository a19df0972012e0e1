// SPDX-License-Identifier: Apache-2.0
#include "core/region_piece.h"

#include <algorithm>
#include <array>
#include <utility>

#include "absl/strings/str_format.h"
#include "core/boundary_model.h"
#include "core/coincident.h"
#include "core/parallel.h"
#include "core/quality.h"
#include "core/region.h"
#include "core/set_transfer.h"
#include "core/status_macros.h"
#include "core/validate.h"

namespace meshadapt::core {

absl::StatusOr<RegionPiece> CutRegionPiece(const Mesh& mesh, const CoarsenOptions& options,
                                           const ValidationReport* validation) {
  if (options.size_field) return absl::UnimplementedError("a size-field run has no region to cut out");
  if (options.levels < 1) {
    return absl::InvalidArgumentError(absl::StrFormat("levels must be at least 1, got %d", options.levels));
  }
  const int threads = ResolveThreads(options.threads);
  if (!options.input_validated) {
    ValidationReport check;
    check.threads = threads;
    RETURN_IF_ERROR(CheckValid(mesh, &check));
  }
  if (!validation && options.input_validated) validation = options.validation.get();
  if (validation && validation->cell_quality.size() != static_cast<size_t>(mesh.ncells())) validation = nullptr;
  RETURN_IF_ERROR(ValidateSets(mesh, options.sets));
  ASSIGN_OR_RETURN(const std::vector<uint8_t> selected, SelectRegion(mesh, options.region, threads));
  std::vector<uint8_t> grown = selected;
  RegionPiece piece;
  {
    std::vector<double> own;
    if (!validation) own = ScaledJacobians(mesh, threads);
    const QualitySummary q = Summarize(validation ? validation->cell_quality : own);
    auto context = std::make_shared<PieceContext>();
    context->input_min_quality = q.min;
    piece.input_mean_quality = q.mean;
    piece.options = options;
    piece.options.piece = context;
  }
  // The region and kPieceLayers - 1 layers; ExtractNeighbourhood adds the last one and marks the rim.
  const int k = mesh.verts_per_cell();
  std::vector<uint8_t> node(mesh.nverts());
  for (int layer = 1; layer < kPieceLayers; ++layer) {
    std::fill(node.begin(), node.end(), 0);
    for (Id c = 0; c < mesh.ncells(); ++c) {
      if (!grown[c]) continue;
      for (int i = 0; i < k; ++i) node[mesh.cell(c)[i]] = 1;
    }
    ParallelFor(mesh.ncells(), threads, [&](int64_t c) {
      for (int i = 0; i < k && !grown[c]; ++i) grown[c] = node[mesh.cell(static_cast<Id>(c))[i]];
    });
  }
  std::vector<uint8_t>().swap(node);
  piece.cut = ExtractNeighbourhood(mesh, grown, threads);
  const Submesh& cut = piece.cut;
  auto context = std::const_pointer_cast<PieceContext>(piece.options.piece);
  context->frozen_nodes = cut.vert_is_cut;
  // A seam of coincident nodes may pair a piece node with one outside the piece: the whole mesh's search.
  context->frozen_cells.assign(cut.mesh.ncells(), 0);
  {
    std::optional<CoincidentNodes> own;
    if (!validation || (validation->coincident.pairs > 0 &&
                        validation->coincident.vert_is_coincident.size() != static_cast<size_t>(mesh.nverts()))) {
      own = FindCoincidentNodes(mesh, threads);
    }
    const CoincidentNodes& coincident = own ? *own : validation->coincident;
    if (coincident.pairs > 0) {
      const std::vector<uint8_t> near = CellsNearSeam(mesh, coincident);
      int64_t left_out = 0;
      for (Id c = 0; c < cut.mesh.ncells(); ++c) {
        context->frozen_cells[c] = near[cut.sub2full_cell[c]];
        left_out += near[cut.sub2full_cell[c]] && selected[cut.sub2full_cell[c]];
      }
      piece.seam_note = SeamNote(coincident, left_out);
    }
  }
  // The piece is checked as the whole mesh was; its quality and seam come from the context.
  piece.options.input_validated = true;
  piece.options.validation = nullptr;
  // A model names the whole mesh's nodes: the piece's run builds its own (the same near the region).
  piece.options.boundary_model = nullptr;
  std::vector<Id> full2sub_cell(mesh.ncells(), kNone), full2sub_vert(mesh.nverts(), kNone);
  for (Id c = 0; c < cut.mesh.ncells(); ++c) full2sub_cell[cut.sub2full_cell[c]] = c;
  for (Id v = 0; v < cut.mesh.nverts(); ++v) full2sub_vert[cut.sub2full_vert[v]] = v;
  if (options.region.kind == Region::Kind::kCells) {
    // Every listed cell is in the region, so in the piece.
    for (Id& c : piece.options.region.cells) c = full2sub_cell[c];
  }
  MeshSets& sets = piece.options.sets;
  for (SideSet& set : sets.side_sets) {
    Id n = 0;
    for (Id i = 0; i < set.size(); ++i) {
      const Id c = full2sub_cell[set.cells[i]];
      if (c == kNone) continue;
      set.cells[n] = c;
      set.local_facets[n++] = set.local_facets[i];
    }
    set.cells.resize(n);
    set.local_facets.resize(n);
  }
  for (NodeSet& set : sets.node_sets) {
    Id n = 0;
    for (Id v : set.nodes) {
      if (full2sub_vert[v] != kNone) set.nodes[n++] = full2sub_vert[v];
    }
    set.nodes.resize(n);
  }
  return piece;
}

bool RegionPiecePays(const RegionPiece& piece, const Mesh& mesh) {
  return piece.cut.mesh.ncells() > 0 && 4 * static_cast<int64_t>(piece.cut.mesh.ncells()) <= mesh.ncells();
}

absl::StatusOr<CoarsenResult> StitchRegionPiece(const Mesh& mesh, const CoarsenOptions& options,
                                                const RegionPiece& piece, CoarsenResult piece_result) {
  const Submesh& cut = piece.cut;
  const CoarsenResult& r = piece_result;
  const Mesh& res = r.mesh;
  const int k = mesh.verts_per_cell();
  const Id kept_cells = r.kept_cells, kept_nodes = r.kept_nodes;
  if (res.cell_type != mesh.cell_type || kept_cells > res.ncells() || kept_nodes > res.nverts() ||
      r.old_verts2new_verts.size() != static_cast<size_t>(cut.mesh.nverts()) ||
      r.new_cells2old_cells.size() != static_cast<size_t>(res.ncells())) {
    return absl::InvalidArgumentError("the piece's result does not match the piece");
  }
  const auto rim = absl::FailedPreconditionError(
      "the piece's run changed cells at its rim: coarsen the whole mesh instead");
  // Each kept result node is the piece node it continues: the one it maps from at the same place (a node
  // merged into it comes from elsewhere).
  std::vector<Id> kept2sub(kept_nodes, kNone);
  for (Id v = 0; v < cut.mesh.nverts(); ++v) {
    const Id o = r.old_verts2new_verts[v];
    if (o == kNone || o >= kept_nodes || kept2sub[o] != kNone) continue;
    if (std::equal(res.coords.begin() + 3 * static_cast<int64_t>(o), res.coords.begin() + 3 * static_cast<int64_t>(o) + 3,
                   cut.mesh.coords.begin() + 3 * static_cast<int64_t>(v))) {
      kept2sub[o] = v;
    }
  }
  for (Id o = 0; o < kept_nodes; ++o) {
    if (kept2sub[o] == kNone || (o > 0 && kept2sub[o] <= kept2sub[o - 1])) return rim;
  }
  for (Id v = 0; v < cut.mesh.nverts(); ++v) {
    const Id o = r.old_verts2new_verts[v];
    if (cut.vert_is_cut[v] && (o == kNone || o >= kept_nodes || kept2sub[o] != v)) return rim;
  }
  std::vector<uint8_t> cell_in_piece(mesh.ncells(), 0);
  for (Id c : cut.sub2full_cell) cell_in_piece[c] = 1;
  // Kept result cells by whole-mesh id; every piece cell at the rim must be one of them.
  std::vector<Id> full2kept(mesh.ncells(), kNone);
  for (Id c = 0; c < kept_cells; ++c) {
    const Id s = r.new_cells2old_cells[c];
    if (s < 0 || s >= cut.mesh.ncells() || (c > 0 && s <= r.new_cells2old_cells[c - 1])) return rim;
    full2kept[cut.sub2full_cell[s]] = c;
  }
  for (Id s = 0; s < cut.mesh.ncells(); ++s) {
    bool at_rim = false;
    for (int i = 0; i < k; ++i) at_rim |= cut.vert_is_cut[cut.mesh.cell(s)[i]] != 0;
    if (at_rim && full2kept[cut.sub2full_cell[s]] == kNone) return rim;
  }
  // Nodes: the whole mesh's kept ones (outside the piece or kept by its run) in order, then the run's new.
  std::vector<Id> full2out(mesh.nverts(), kNone);
  for (Id c = 0; c < mesh.ncells(); ++c) {
    if (cell_in_piece[c]) continue;
    for (int i = 0; i < k; ++i) full2out[mesh.cell(c)[i]] = 0;
  }
  for (Id o = 0; o < kept_nodes; ++o) full2out[cut.sub2full_vert[kept2sub[o]]] = 0;
  CoarsenResult out;
  Mesh& m = out.mesh;
  m.cell_type = mesh.cell_type;
  Id n = 0;
  for (Id v = 0; v < mesh.nverts(); ++v) {
    if (full2out[v] == kNone) continue;
    full2out[v] = n++;
    m.coords.insert(m.coords.end(), mesh.coords.begin() + 3 * static_cast<int64_t>(v),
                    mesh.coords.begin() + 3 * static_cast<int64_t>(v) + 3);
  }
  std::vector<Id> result2out(res.nverts());
  for (Id o = 0; o < res.nverts(); ++o) {
    if (o < kept_nodes) {
      result2out[o] = full2out[cut.sub2full_vert[kept2sub[o]]];
      continue;
    }
    result2out[o] = n++;
    m.coords.insert(m.coords.end(), res.coords.begin() + 3 * static_cast<int64_t>(o),
                    res.coords.begin() + 3 * static_cast<int64_t>(o) + 3);
  }
  // Cells: the untouched ones in whole-mesh order, then the run's replaced ones in its order.
  std::vector<Id> full_cell2out(mesh.ncells(), kNone), result_cell2out(res.ncells(), kNone);
  m.cell2verts.reserve(static_cast<size_t>(k) * (mesh.ncells() - cut.mesh.ncells() + res.ncells()));
  const auto emit = [&](const Mesh& from, Id c, const std::vector<Id>& node_map, Id old_cell) {
    for (int i = 0; i < k; ++i) m.cell2verts.push_back(node_map[from.cell(c)[i]]);
    m.cell_blocks.push_back(from.cell_blocks[c]);
    out.new_cells2old_cells.push_back(old_cell);
  };
  for (Id c = 0; c < mesh.ncells(); ++c) {
    if (!cell_in_piece[c]) {
      full_cell2out[c] = m.ncells();
      emit(mesh, c, full2out, c);
    } else if (full2kept[c] != kNone) {
      result_cell2out[full2kept[c]] = m.ncells();
      emit(res, full2kept[c], result2out, c);
    }
  }
  for (Id c = kept_cells; c < res.ncells(); ++c) {
    result_cell2out[c] = m.ncells();
    const Id s = r.new_cells2old_cells[c];
    emit(res, c, result2out, s == kNone ? kNone : cut.sub2full_cell[s]);
  }
  out.old_verts2new_verts.resize(mesh.nverts());
  {
    std::vector<Id> full2sub(mesh.nverts(), kNone);
    for (Id v = 0; v < cut.mesh.nverts(); ++v) full2sub[cut.sub2full_vert[v]] = v;
    for (Id v = 0; v < mesh.nverts(); ++v) {
      const Id s = full2sub[v];
      const Id o = s == kNone ? kNone : r.old_verts2new_verts[s];
      out.old_verts2new_verts[v] = s == kNone ? full2out[v] : (o == kNone ? kNone : result2out[o]);
    }
  }
  // Sets: the whole mesh's entries outside the piece, the run's on its cells and nodes.
  out.sets.block_names = options.sets.block_names;
  for (size_t i = 0; i < options.sets.side_sets.size(); ++i) {
    const SideSet& in = options.sets.side_sets[i];
    const SideSet& done = r.sets.side_sets[i];
    SideSet set;
    set.id = in.id;
    set.name = in.name;
    for (Id e = 0; e < in.size(); ++e) {
      if (cell_in_piece[in.cells[e]]) continue;
      set.cells.push_back(full_cell2out[in.cells[e]]);
      set.local_facets.push_back(in.local_facets[e]);
    }
    for (Id e = 0; e < done.size(); ++e) {
      set.cells.push_back(result_cell2out[done.cells[e]]);
      set.local_facets.push_back(done.local_facets[e]);
    }
    out.sets.side_sets.push_back(std::move(set));
  }
  for (size_t i = 0; i < options.sets.node_sets.size(); ++i) {
    const NodeSet& in = options.sets.node_sets[i];
    NodeSet set;
    set.id = in.id;
    set.name = in.name;
    for (Id v : in.nodes) {
      if (out.old_verts2new_verts[v] != kNone && full2out[v] != kNone && !std::binary_search(
              cut.sub2full_vert.begin(), cut.sub2full_vert.end(), v)) {
        set.nodes.push_back(full2out[v]);
      }
    }
    for (Id v : r.sets.node_sets[i].nodes) set.nodes.push_back(result2out[v]);
    out.sets.node_sets.push_back(std::move(set));
  }
  NormalizeSets(&out.sets);
  out.kept_cells = mesh.ncells() - cut.mesh.ncells() + kept_cells;
  out.kept_nodes = n - (res.nverts() - kept_nodes);
  // Diagnostics: the piece's, with the whole-mesh figures done as Coarsen does them (same sums, same order).
  CoarsenDiagnostics& diag = out.diagnostics;
  diag = std::move(piece_result.diagnostics);
  if (!piece.seam_note.empty()) diag.notes.insert(diag.notes.begin(), piece.seam_note);
  diag.input_cells = mesh.ncells();
  diag.input_nodes = mesh.nverts();
  diag.output_cells = m.ncells();
  diag.output_nodes = m.nverts();
  diag.min_scaled_jacobian_before = piece.options.piece->input_min_quality;
  diag.mean_scaled_jacobian_before = piece.input_mean_quality;
  {
    const int threads = ResolveThreads(options.threads);
    // The caller's Validate report (options.validation, as Coarsen takes it) has the input's quality.
    const bool have_quality = options.input_validated && options.validation &&
                              options.validation->cell_quality.size() == static_cast<size_t>(mesh.ncells());
    std::vector<double> own_quality;
    if (!have_quality) own_quality = ScaledJacobians(mesh, threads);
    const std::vector<double>& input_quality = have_quality ? options.validation->cell_quality : own_quality;
    std::vector<double> q(m.ncells());
    const Id untouched = out.kept_cells;
    for (Id c = 0; c < m.ncells(); ++c) {
      q[c] = c >= untouched ? ScaledJacobian(m, c) : input_quality[out.new_cells2old_cells[c]];
    }
    const QualitySummary after = Summarize(q);
    diag.min_scaled_jacobian_after = after.min;
    diag.mean_scaled_jacobian_after = after.mean;
    diag.inverted_cells_after = static_cast<Id>(std::count_if(q.begin(), q.end(), [](double x) { return x <= 0; }));
    if (options.boundary_model) {
      // The whole mesh's model (the caller has it): its corner and curve counts, as Coarsen reports them.
      // The deviation is the piece run's (measured on the region's facets, which both models hold alike).
      const CoarsenDiagnostics::Boundary piece_boundary = diag.boundary;
      std::vector<uint8_t> changed(m.ncells(), 0);
      std::fill(changed.begin() + untouched, changed.end(), 1);
      const Submesh around = ExtractNeighbourhood(m, changed, threads);
      const std::vector<uint8_t> none(around.mesh.ncells(), 0);
      ReportBoundary(*options.boundary_model, mesh, m, out.old_verts2new_verts, &diag, nullptr, &none, &around.mesh);
      diag.boundary.max_deviation = piece_boundary.max_deviation;
      diag.boundary.max_deviation_ratio = piece_boundary.max_deviation_ratio;
    } else {
      // Summed in cell order as Coarsen (and ReportBoundary's MeshMeasure) sums them.
      std::array<double, 2> measures = {0, 0};
      std::vector<double> input_measure(mesh.ncells());
      ParallelFor(mesh.ncells(), threads, [&](int64_t c) { input_measure[c] = CellMeasure(mesh, static_cast<Id>(c)); });
      for (Id c = 0; c < mesh.ncells(); ++c) measures[0] += input_measure[c];
      for (Id c = 0; c < m.ncells(); ++c) {
        measures[1] += c >= untouched ? CellMeasure(m, c) : input_measure[out.new_cells2old_cells[c]];
      }
      diag.boundary.measure_before = measures[0];
      diag.boundary.measure_after = measures[1];
    }
  }
  diag.blocks.clear();
  diag.side_sets.clear();
  diag.node_sets.clear();
  ReportSetCounts(mesh, options.sets, m, out.sets, &diag);
  return out;
}

absl::StatusOr<CoarsenResult> CoarsenRegionOnly(const Mesh& mesh, const CoarsenOptions& options,
                                                const ValidationReport* validation) {
  ASSIGN_OR_RETURN(const RegionPiece piece, CutRegionPiece(mesh, options, validation));
  ASSIGN_OR_RETURN(CoarsenResult result, Coarsen(piece.cut.mesh, piece.options));
  return StitchRegionPiece(mesh, options, piece, std::move(result));
}

}  // namespace meshadapt::core
