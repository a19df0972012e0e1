# SPDX-License-Identifier: Apache-2.0
"""meshio <-> meshadapt: a meshio.Mesh (or any file meshio reads) in, a meshio.Mesh out.

The mesh is made of the cells of the highest dimension, as meshadapt's own readers do: all "quad" or all
"hexahedron" blocks, concatenated in file order. Block ids come from the first cell data array found among
gmsh:physical, MaterialIds, CellEntityIds, block_id (meshadapt's order). Lower-dimensional cells (boundary
lines, faces, points) are kept aside and follow their nodes through the coarsening
(old_nodes_to_new_nodes): a cell whose nodes merged or vanished is dropped, the others keep their tag.
meshio's point_sets are sent as node sets (ids 1, 2, ... in name order) and come back as point_sets of the
coarsened mesh: the server keeps each one non-empty (a merged node is in the sets of both).
point_data and cell_data (of the quad / hex blocks) travel as fields and come back transferred onto the
coarse mesh (docs/coarsening.md, "Field transfer"): point fields interpolated, float cell fields
conservative, integer cell fields (material ids) by majority; lower-dimensional blocks get zeros.
"""

import os
from typing import List, Optional, Tuple

import numpy as np

from .client import Client, CoarsenResult, default_server

_MESH_TYPES = {"quad": 2, "hexahedron": 3}
_LOWER_TYPES = {"vertex": 0, "line": 1, "triangle": 2, "quad": 2}
_OTHER_DIM = {"triangle": 2, "polygon": 2, "tetra": 3, "wedge": 3, "pyramid": 3}
_TAG_NAMES = ("gmsh:physical", "MaterialIds", "CellEntityIds", "block_id")


def _cell_dim(cell_type: str) -> int:
    if cell_type in _MESH_TYPES:
        return _MESH_TYPES[cell_type]
    if cell_type in _LOWER_TYPES:
        return _LOWER_TYPES[cell_type]
    if cell_type in _OTHER_DIM:
        return _OTHER_DIM[cell_type]
    raise ValueError(f"meshio cell type {cell_type!r} is not supported (linear cells only)")


def from_meshio(mesh) -> Tuple[np.ndarray, np.ndarray, np.ndarray, List[Tuple[str, np.ndarray, np.ndarray]]]:
    """(cells, coords, block_ids, lower) of a meshio.Mesh; lower is [(meshio type, cells, tags)]."""
    if not mesh.cells:
        raise ValueError("the mesh has no cells")
    dim = max(_cell_dim(block.type) for block in mesh.cells)
    tag_name = next((n for n in _TAG_NAMES if n in mesh.cell_data), None)
    cells, tags, lower = [], [], []
    for i, block in enumerate(mesh.cells):
        block_tags = (
            np.asarray(mesh.cell_data[tag_name][i], dtype=np.int32).reshape(-1)
            if tag_name
            else np.zeros(len(block.data), dtype=np.int32)
        )
        if _cell_dim(block.type) == dim:
            if block.type not in _MESH_TYPES:
                raise ValueError(f"the mesh's {dim}D cells must all be quads or hexahedra, not {block.type!r}")
            cells.append(np.asarray(block.data))
            tags.append(block_tags)
        else:
            lower.append((block.type, np.asarray(block.data), block_tags))
    if len({c.shape[1] for c in cells}) != 1:
        raise ValueError("the mesh mixes quads and hexahedra")
    coords = np.asarray(mesh.points, dtype=np.float64)
    if coords.shape[1] == 2:
        coords = np.hstack([coords, np.zeros((coords.shape[0], 1))])
    return np.concatenate(cells), coords, np.concatenate(tags), lower


def point_sets_to_sets(point_sets) -> dict:
    """meshio point_sets {name: node ids} as Client.coarsen's sets= (node sets with ids 1, 2, ... by name)."""
    return {
        "node_sets": [
            {"id": i + 1, "name": name, "nodes": np.unique(np.asarray(nodes, dtype=np.int64).ravel())}
            for i, (name, nodes) in enumerate(sorted(point_sets.items()))
        ]
    }


def fields_of(mesh) -> Tuple[dict, dict, List[str], dict]:
    """(point_data, cell_data, categorical, dtypes) of a meshio.Mesh as Client.coarsen takes them: numeric point
    arrays, and the cell arrays of its quad / hex blocks concatenated (the block-id array excluded); integer
    cell arrays are categorical."""
    n = len(mesh.points)
    point_data = {k: np.asarray(v) for k, v in mesh.point_data.items()
                  if np.asarray(v).dtype.kind in "fiu" and len(v) == n and np.asarray(v).ndim <= 2}
    dim = max(_cell_dim(block.type) for block in mesh.cells)
    tag_name = next((t for t in _TAG_NAMES if t in mesh.cell_data), None)
    cell_data, categorical, dtypes = {}, [], {}
    for name, arrays in mesh.cell_data.items():
        if name == tag_name:
            continue
        parts = [np.asarray(a) for a, block in zip(arrays, mesh.cells) if _cell_dim(block.type) == dim]
        if not parts or any(p.dtype.kind not in "fiu" or p.ndim > 2 for p in parts):
            continue
        cell_data[name] = np.concatenate(parts)
        dtypes[name] = parts[0].dtype
        if parts[0].dtype.kind in "iu":
            categorical.append(name)
    for name, v in point_data.items():
        dtypes[name] = v.dtype
    return point_data, cell_data, categorical, dtypes


def to_meshio(result: CoarsenResult, lower: Optional[List[Tuple[str, np.ndarray, np.ndarray]]] = None,
              dtypes: Optional[dict] = None):
    """The coarsened mesh as a meshio.Mesh with cell data block_id; `lower` (from from_meshio) renumbered
    through result.old_nodes_to_new_nodes; result.sets' node sets as point_sets (by name, else by id)."""
    import meshio

    cell_type = "quad" if result.cells.shape[1] == 4 else "hexahedron"
    blocks = [meshio.CellBlock(cell_type, result.cells.astype(np.int64))]
    block_ids = [result.block_ids]
    old2new = result.old_nodes_to_new_nodes
    for kind, data, tags in lower or []:
        renumbered = old2new[data]
        keep = (renumbered >= 0).all(axis=1)
        if renumbered.shape[1] > 1:  # a cell whose nodes merged has collapsed
            s = np.sort(renumbered, axis=1)
            keep &= (s[:, 1:] != s[:, :-1]).all(axis=1)
        if keep.any():
            blocks.append(meshio.CellBlock(kind, renumbered[keep].astype(np.int64)))
            block_ids.append(tags[keep])
    point_sets = {
        s["name"] or str(s["id"]): np.asarray(s["nodes"], dtype=np.int64) for s in result.sets.get("node_sets", [])
    }
    dtypes = dtypes or {}
    cell_data = {"block_id": block_ids}
    for name, values in result.cell_data.items():
        parts = [values.astype(dtypes.get(name, values.dtype))]
        for block in blocks[1:]:
            parts.append(np.zeros((len(block.data),) + values.shape[1:], dtype=parts[0].dtype))
        cell_data[name] = parts
    point_data = {name: v.astype(dtypes.get(name, v.dtype)) for name, v in result.point_data.items()}
    return meshio.Mesh(result.coords, blocks, point_data=point_data, cell_data=cell_data, point_sets=point_sets)


def coarsen_mesh(mesh, *, server: Optional[str] = None, timeout: Optional[float] = None, tls_ca=None,
                 tls_cert=None, tls_key=None, tls_server_name=None, transfer: bool = True, **kwargs):
    """Coarsens a meshio.Mesh, or a file path meshio can read; returns (meshio.Mesh, CoarsenResult).
    kwargs as Client.coarsen (box=, sphere=, cell_ids=, blocks=, levels=, size_field=, ...); the mesh's
    point_sets travel as node sets unless sets= is given; its point_data and cell_data are transferred unless
    transfer=False."""
    if isinstance(mesh, (str, os.PathLike)):
        import meshio

        mesh = meshio.read(mesh)
    cells, coords, block_ids, lower = from_meshio(mesh)
    if "sets" not in kwargs and getattr(mesh, "point_sets", None):
        kwargs["sets"] = point_sets_to_sets(mesh.point_sets)
    dtypes = {}
    if transfer and "point_data" not in kwargs and "cell_data" not in kwargs:
        point_data, cell_data, categorical, dtypes = fields_of(mesh)
        kwargs.update(point_data=point_data, cell_data=cell_data, categorical=categorical)
    with Client(server or default_server(), timeout=timeout, tls_ca=tls_ca, tls_cert=tls_cert, tls_key=tls_key,
                tls_server_name=tls_server_name) as client:
        result = client.coarsen(cells, coords, block_ids=block_ids, **kwargs)
    return to_meshio(result, lower, dtypes), result
