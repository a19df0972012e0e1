# SPDX-License-Identifier: Apache-2.0
"""Region-only requests: the numpy twin of core/region_piece.{h,cc}.

cut() takes the region's cells and PIECE_LAYERS layers of cells around them out of the mesh, with the
piece's rim (nodes that cells outside it use) marked frozen; the server coarsens only the piece; stitch()
puts its result back in the numbering core::Coarsen gives the whole mesh, so the output is the whole-mesh
request's bit for bit.
"""

import dataclasses
from typing import Dict, Optional

import numpy as np

# core::kPieceLayers: one layer for the passes' cuts, one to keep their nodes off the rim, one to keep the
# rim's faces (boundary to the piece's model) a layer away from every boundary facet a pass judges.
PIECE_LAYERS = 3

# Hex8::kCorner2Verts / Quad4::kCorner2Verts (core/reference_cell.h).
_HEX_CORNERS = ((1, 3, 4), (2, 0, 5), (3, 1, 6), (0, 2, 7), (7, 5, 0), (4, 6, 1), (5, 7, 2), (6, 4, 3))
_QUAD_CORNERS = ((1, 3), (2, 0), (3, 1), (0, 2))


def _normalised(det, lengths):
    out = np.zeros_like(det)
    positive = lengths > 0
    out[positive] = det[positive] / lengths[positive]
    return out


def _det(a, b, c):
    return (a[:, 0] * (b[:, 1] * c[:, 2] - b[:, 2] * c[:, 1]) - a[:, 1] * (b[:, 0] * c[:, 2] - b[:, 2] * c[:, 0])
            + a[:, 2] * (b[:, 0] * c[:, 1] - b[:, 1] * c[:, 0]))


def _norm(v):
    return np.sqrt(v[:, 0] * v[:, 0] + v[:, 1] * v[:, 1] + v[:, 2] * v[:, 2])


def scaled_jacobians(cells: np.ndarray, coords: np.ndarray) -> np.ndarray:
    """core::ScaledJacobians, operation for operation (the same doubles)."""
    p = coords[cells.astype(np.int64)]  # (ncells, k, 3)
    if cells.shape[1] == 8:
        q = None
        for lc, (n0, n1, n2) in enumerate(_HEX_CORNERS):
            a, b, d = p[:, n0] - p[:, lc], p[:, n1] - p[:, lc], p[:, n2] - p[:, lc]
            corner = _normalised(_det(a, b, d), _norm(a) * _norm(b) * _norm(d))
            q = corner if q is None else np.minimum(q, corner)

        def axis(a0, a1, b0, b1, c0, c1, d0, d1):
            v = p[:, a1] - p[:, a0]
            for u in (p[:, b1] - p[:, b0], p[:, c1] - p[:, c0], p[:, d1] - p[:, d0]):
                v = v + u
            return v

        xi, eta, zeta = axis(0, 1, 3, 2, 4, 5, 7, 6), axis(0, 3, 1, 2, 4, 7, 5, 6), axis(0, 4, 1, 5, 2, 6, 3, 7)
        q = np.minimum(q, _normalised(_det(xi, eta, zeta), _norm(xi) * _norm(eta) * _norm(zeta)))
    else:
        q = None
        for lc, (n0, n1) in enumerate(_QUAD_CORNERS):
            a, b = p[:, n0] - p[:, lc], p[:, n1] - p[:, lc]
            corner = _normalised(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0],
                                 np.sqrt((a[:, 0] * a[:, 0] + a[:, 1] * a[:, 1]) * (b[:, 0] * b[:, 0] + b[:, 1] * b[:, 1])))
            q = corner if q is None else np.minimum(q, corner)
    return np.clip(q, -1.0, 1.0)


def _selection(cells, coords, blocks, box, sphere, cell_ids, block_list) -> np.ndarray:
    """Cells the server may select, a little more: the piece only has to hold the region and its layers."""
    ncells = cells.shape[0]
    if cell_ids is not None:
        mask = np.zeros(ncells, dtype=bool)
        ids = np.asarray(list(cell_ids), dtype=np.int64)
        mask[ids[(ids >= 0) & (ids < ncells)]] = True
        return mask
    if block_list is not None:
        return np.isin(blocks, np.asarray(list(block_list), dtype=np.int32))
    centroid = coords[cells.astype(np.int64)].mean(axis=1)
    lo, hi = coords.min(axis=0), coords.max(axis=0)
    eps = 1e-9 * float(np.linalg.norm(hi - lo)) + 1e-300
    quad = cells.shape[1] == 4
    if box is not None:
        box = [float(v) for v in box]
        d = len(box) // 2
        blo = np.array(box[:d] + [-np.inf] * (3 - d)) - eps
        bhi = np.array(box[d:] + [np.inf] * (3 - d)) + eps
        if quad:
            blo[2], bhi[2] = -np.inf, np.inf
        return np.all((centroid >= blo) & (centroid <= bhi), axis=1)
    sphere = [float(v) for v in sphere]
    centre = np.array(sphere[:-1] + [0.0] * (4 - len(sphere)))
    delta = centroid - centre
    if quad:
        delta[:, 2] = 0
    return np.sqrt((delta * delta).sum(axis=1)) <= sphere[-1] + eps


def _seam_cells(cells, coords) -> np.ndarray:
    """core::CellsNearSeam for nodes at exactly the same point (the core also pairs nodes within 1e-10 of
    the bounding-box diagonal; such near-duplicates are not looked for here)."""
    _, inverse, counts = np.unique(coords, axis=0, return_inverse=True, return_counts=True)
    coincident = counts[inverse.ravel()] > 1
    if not coincident.any():
        return np.zeros(cells.shape[0], dtype=bool)
    c = cells.astype(np.int64)
    at_seam = coincident[c].any(axis=1)
    seam_vert = np.zeros(coords.shape[0], dtype=bool)
    seam_vert[c[at_seam].ravel()] = True
    return seam_vert[c].any(axis=1)


@dataclasses.dataclass
class Piece:
    cells: np.ndarray        # (n, k) piece connectivity in piece node ids
    coords: np.ndarray       # (m, 3)
    block_ids: np.ndarray    # (n,)
    sub2full_cell: np.ndarray
    sub2full_vert: np.ndarray
    frozen_nodes: np.ndarray  # piece node ids of the rim
    frozen_cells: np.ndarray  # piece cell ids at a seam
    input_min_quality: float
    cell_ids: Optional[np.ndarray]  # the region's cells in piece ids (cell_ids= regions)
    sets: Optional[Dict]


def cut(cells, coords, blocks, *, box=None, sphere=None, cell_ids=None, block_list=None, sets=None) -> Piece:
    c = cells.astype(np.int64)
    nverts = coords.shape[0]
    selected = _selection(cells, coords, blocks, box, sphere, cell_ids, block_list)
    grown = selected.copy()
    for _ in range(PIECE_LAYERS):
        node = np.zeros(nverts, dtype=bool)
        node[c[grown].ravel()] = True
        grown = node[c].any(axis=1)
    sub2full_cell = np.flatnonzero(grown)
    used = np.zeros(nverts, dtype=bool)
    used[c[grown].ravel()] = True
    outside = np.zeros(nverts, dtype=bool)
    outside[c[~grown].ravel()] = True
    sub2full_vert = np.flatnonzero(used)
    full2sub = np.full(nverts, -1, dtype=np.int64)
    full2sub[sub2full_vert] = np.arange(sub2full_vert.size)
    full2sub_cell = np.full(cells.shape[0], -1, dtype=np.int64)
    full2sub_cell[sub2full_cell] = np.arange(sub2full_cell.size)
    piece_sets = None
    if sets is not None:
        piece_sets = {"block_names": dict(sets.get("block_names", {})), "side_sets": [], "node_sets": []}
        for s in sets.get("side_sets", ()):
            sc = full2sub_cell[np.asarray(s["cells"], dtype=np.int64).ravel()]
            keep = sc >= 0
            piece_sets["side_sets"].append({"id": s["id"], "name": s.get("name", ""), "cells": sc[keep],
                                            "local_facets": np.asarray(s["local_facets"]).ravel()[keep]})
        for s in sets.get("node_sets", ()):
            sv = full2sub[np.asarray(s["nodes"], dtype=np.int64).ravel()]
            piece_sets["node_sets"].append({"id": s["id"], "name": s.get("name", ""), "nodes": sv[sv >= 0]})
    quality = scaled_jacobians(cells, coords)
    return Piece(
        cells=full2sub[c[grown]].astype(np.uint32),
        coords=coords[sub2full_vert],
        block_ids=blocks[grown],
        sub2full_cell=sub2full_cell,
        sub2full_vert=sub2full_vert,
        frozen_nodes=np.flatnonzero(outside[sub2full_vert]),
        frozen_cells=np.flatnonzero(_seam_cells(cells, coords)[grown]),
        input_min_quality=float(quality.min()) if quality.size else 1.0,
        cell_ids=None if cell_ids is None else full2sub_cell[np.asarray(list(cell_ids), dtype=np.int64)],
        sets=piece_sets,
    )


def pays(piece: Piece, ncells: int) -> bool:
    """core::RegionPiecePays: the piece holds at most a quarter of the mesh's cells."""
    return 0 < piece.sub2full_cell.size and 4 * piece.sub2full_cell.size <= ncells


class RimChanged(Exception):
    """The piece's run changed its rim: the whole mesh has to be sent (FAILED_PRECONDITION in C++)."""


def stitch(cells, coords, blocks, sets, piece: Piece, result, kept_cells: int, kept_nodes: int):
    """core::StitchRegionPiece: (cells, coords, block_ids, old_nodes_to_new_nodes, new_cells_to_old_cells,
    sets, kept_cells) of the whole mesh from the piece's result."""
    c = cells.astype(np.int64)
    rc = result.cells.astype(np.int64)
    old2new = result.old_nodes_to_new_nodes.astype(np.int64)
    new2old = result.new_cells_to_old_cells.astype(np.int64)
    K, J = int(kept_nodes), int(kept_cells)
    nverts, ncells = coords.shape[0], cells.shape[0]
    # Each kept result node is the piece node it continues: the first one mapping to it at the same place.
    cand = np.flatnonzero((old2new >= 0) & (old2new < K))
    cand = cand[np.all(result.coords[old2new[cand]] == piece.coords[cand], axis=1)]
    first_o, first_at = np.unique(old2new[cand], return_index=True)
    if first_o.size != K:
        raise RimChanged("a kept node of the piece's result continues no piece node")
    kept2sub = cand[first_at]
    if K > 1 and np.any(np.diff(kept2sub) <= 0):
        raise RimChanged("the kept nodes are out of order")
    o = old2new[piece.frozen_nodes]
    if np.any((o < 0) | (o >= K)) or np.any(kept2sub[np.clip(o, 0, max(K - 1, 0))] != piece.frozen_nodes):
        raise RimChanged("the piece's run replaced a rim node")
    s = new2old[:J]
    if J > 1 and np.any(np.diff(s) <= 0):
        raise RimChanged("the kept cells are out of order")
    in_piece = np.zeros(ncells, dtype=bool)
    in_piece[piece.sub2full_cell] = True
    full2kept = np.full(ncells, -1, dtype=np.int64)
    full2kept[piece.sub2full_cell[s]] = np.arange(J)
    rim = np.zeros(piece.coords.shape[0], dtype=bool)
    rim[piece.frozen_nodes] = True
    at_rim = rim[piece.cells.astype(np.int64)].any(axis=1)
    if np.any(full2kept[piece.sub2full_cell[at_rim]] < 0):
        raise RimChanged("the piece's run replaced a cell at its rim")
    keep = np.zeros(nverts, dtype=bool)
    keep[c[~in_piece].ravel()] = True
    keep[piece.sub2full_vert[kept2sub]] = True
    full2out = np.full(nverts, -1, dtype=np.int64)
    n_old = int(keep.sum())
    full2out[keep] = np.arange(n_old)
    result2out = np.empty(result.coords.shape[0], dtype=np.int64)
    result2out[:K] = full2out[piece.sub2full_vert[kept2sub]]
    result2out[K:] = n_old + np.arange(result.coords.shape[0] - K)
    out_coords = np.concatenate([coords[keep], result.coords[K:]])
    # Cells: the untouched ones in whole-mesh order, then the replaced ones in the run's order.
    kept_full = full2kept >= 0
    conn = np.zeros_like(c)
    conn[~in_piece] = full2out[c[~in_piece]]
    conn[kept_full] = result2out[rc[full2kept[kept_full]]]
    blk = blocks.copy()
    blk[kept_full] = result.block_ids[full2kept[kept_full]]
    first = np.flatnonzero(~in_piece | kept_full)
    out_cells = np.concatenate([conn[first], result2out[rc[J:]]]).astype(np.uint32)
    out_blocks = np.concatenate([blk[first], result.block_ids[J:]]).astype(np.int32)
    out_new2old = np.concatenate([first, piece.sub2full_cell[new2old[J:]]]).astype(np.int32)
    full_cell2out = np.full(ncells, -1, dtype=np.int64)
    full_cell2out[first] = np.arange(first.size)
    result_cell2out = np.empty(rc.shape[0], dtype=np.int64)
    result_cell2out[full2kept[kept_full]] = full_cell2out[kept_full]
    result_cell2out[J:] = first.size + np.arange(rc.shape[0] - J)
    full2sub = np.full(nverts, -1, dtype=np.int64)
    full2sub[piece.sub2full_vert] = np.arange(piece.sub2full_vert.size)
    out_old2new = full2out.copy()
    inside = full2sub >= 0
    o = old2new[full2sub[inside]]
    out_old2new[inside] = np.where(o < 0, -1, result2out[np.clip(o, 0, None)])
    out_sets = None
    if sets is not None:
        out_sets = {"block_names": dict(sets.get("block_names", {})), "side_sets": [], "node_sets": []}
        for i, s in enumerate(sets.get("side_sets", ())):
            fc = np.asarray(s["cells"], dtype=np.int64).ravel()
            ff = np.asarray(s["local_facets"], dtype=np.int64).ravel()
            outside_piece = ~in_piece[fc]
            done = result.sets["side_sets"][i]
            cc = np.concatenate([full_cell2out[fc[outside_piece]], result_cell2out[done["cells"].astype(np.int64)]])
            lf = np.concatenate([ff[outside_piece], done["local_facets"].astype(np.int64)])
            pairs = np.unique(np.stack([cc, lf], axis=1), axis=0) if cc.size else np.zeros((0, 2), dtype=np.int64)
            out_sets["side_sets"].append({"id": s["id"], "name": s.get("name", ""),
                                          "cells": pairs[:, 0].astype(np.uint32),
                                          "local_facets": pairs[:, 1].astype(np.uint32)})
        for i, s in enumerate(sets.get("node_sets", ())):
            fv = np.asarray(s["nodes"], dtype=np.int64).ravel()
            fv = fv[(full2sub[fv] < 0) & (full2out[fv] >= 0)]
            done = result.sets["node_sets"][i]["nodes"].astype(np.int64)
            nodes = np.unique(np.concatenate([full2out[fv], result2out[done]]))
            out_sets["node_sets"].append({"id": s["id"], "name": s.get("name", ""), "nodes": nodes.astype(np.uint32)})
    kept_out = ncells - piece.sub2full_cell.size + J
    return out_cells, out_coords, out_blocks, out_old2new.astype(np.int32), out_new2old, out_sets, kept_out
