# SPDX-License-Identifier: Apache-2.0
"""Python client of meshadapt.v1: numpy arrays in, the coarsened mesh and its diagnostics out.

The wire rules (chunk sizes, array order, offsets, the checksum) are those of proto/wire/mesh_wire.cc, so a
request from here is cut into the same messages as one from the C++ client.
"""

import dataclasses
import hashlib
import os
import struct
from typing import Callable, Dict, List, Optional, Sequence, Tuple

import grpc
import numpy as np

from . import region_piece
from ._stubs import pb2, pb2_grpc

DEFAULT_CHUNK_BYTES = 1 << 20
MIN_CHUNK_BYTES = 1024
# Tag, length and offset fields of a chunk inside its CoarsenRequest at their largest (mesh_wire.cc).
_CHUNK_FRAMING = 128
# A FieldSlice's tag, length, field index, offset and packed-array header, at most (mesh_wire.cc).
_SLICE_FRAMING = 32

QUAD4 = pb2.CELL_TYPE_QUAD4
HEX8 = pb2.CELL_TYPE_HEX8
_VERTS_PER_CELL = {QUAD4: 4, HEX8: 8}
_STAGES = {
    pb2.STAGE_QUEUED: "queued",
    pb2.STAGE_VALIDATING: "validating",
    pb2.STAGE_COARSENING: "coarsening",
    pb2.STAGE_SENDING: "sending",
}


class MeshAdaptError(Exception):
    """A failed call: `code` is the grpc.StatusCode (the server's, or DATA_LOSS for a bad reply)."""

    def __init__(self, code: grpc.StatusCode, message: str):
        super().__init__(f"{code.name}: {message}")
        self.code = code
        self.message = message


@dataclasses.dataclass
class CoarsenResult:
    """What a successful Coarsen call returns.

    cells: (ncells, 4 or 8) uint32 node ids; coords: (nnodes, 3) float64; block_ids: (ncells,) int32;
    old_nodes_to_new_nodes: (input nnodes,) int32, -1 for a removed node; new_cells_to_old_cells: (ncells,)
    int32; diagnostics: the core's CoarsenDiagnostics as a dict (proto field names); summary: the
    CoarsenSummary as a dict; sha256: hex digest of canonical_bytes(), checked against the server's;
    sets: the side sets, node sets and block names on the output mesh, in the form coarsen(sets=) takes
    ({"side_sets": [{"id", "name", "cells", "local_facets"}], "node_sets": [{"id", "name", "nodes"}],
    "block_names": {id: name}}, arrays as uint32 numpy arrays).
    """

    cell_type: int
    cells: np.ndarray
    coords: np.ndarray
    block_ids: np.ndarray
    old_nodes_to_new_nodes: np.ndarray
    new_cells_to_old_cells: np.ndarray
    diagnostics: Dict
    warnings: List[str]
    summary: Dict
    sha256: str
    sets: Dict = dataclasses.field(default_factory=dict)
    # coarsen(point_data=, cell_data=) carried onto the output: name -> (n,) or (n, k) float64 arrays, and
    # per field what the transfer did (integral_before / _after over the changed cells, max_change_unmoved).
    point_data: Dict[str, np.ndarray] = dataclasses.field(default_factory=dict)
    cell_data: Dict[str, np.ndarray] = dataclasses.field(default_factory=dict)
    field_transfers: Dict[str, Dict] = dataclasses.field(default_factory=dict)
    # The first kept_cells output cells are input cells no pass replaced, in input order (a piece's reply:
    # MeshHeader.kept_cells; kept_nodes likewise). piece_cells: cells sent by a region-only call, else 0.
    kept_cells: int = 0
    kept_nodes: int = 0
    piece_cells: int = 0

    def canonical_bytes(self) -> bytes:
        return canonical_bytes(self.cell_type, self.cells, self.coords, self.block_ids)


def canonical_bytes(cell_type: int, cells, coords, block_ids) -> bytes:
    """The mesh's canonical little-endian bytes, the layout meshadapt.proto's checksum covers:
    u8 cell type, u64 node count, u64 cell count, f64 coordinates (x y z per node), u32 connectivity,
    i32 block ids."""
    coords = np.asarray(coords, dtype="<f8").reshape(-1, 3)
    cells = np.asarray(cells, dtype="<u4")
    blocks = np.asarray(block_ids, dtype="<i4")
    return (
        struct.pack("<BQQ", int(cell_type), coords.shape[0], blocks.shape[0])
        + coords.tobytes()
        + cells.tobytes()
        + blocks.tobytes()
    )


def _varint_sizes(values: np.ndarray) -> np.ndarray:
    """Bytes of each value as a protobuf varint (values as uint64)."""
    v = values.astype(np.uint64)
    sizes = np.ones(v.shape, dtype=np.int64)
    for k in range(1, 10):
        sizes += v >= np.uint64(1 << (7 * k))
    return sizes


class _Chunker:
    """mesh_wire.cc's MeshChunker: coordinates, connectivity, block ids, in order, several arrays per chunk
    where one ends, each chunk's CoarsenRequest at most max_chunk_bytes."""

    def __init__(self, cells: np.ndarray, coords: np.ndarray, blocks: np.ndarray, max_chunk_bytes: int, sizes=None,
                 fields=()):
        self.arrays = [coords.ravel(), cells.ravel(), blocks.ravel()]
        # Field values (MeshHeader.fields order) come last, one FieldSlice per field per chunk.
        self.fields = [np.asarray(f, dtype=np.float64).ravel() for f in fields]
        self.fields_done = [0] * len(self.fields)
        # Target sizes (a node_values / cell_values size field) follow the block ids, 8 bytes each.
        self.sizes = np.zeros(0) if sizes is None else np.asarray(sizes, dtype=np.float64).ravel()
        self.sizes_done = 0
        self.payload = max(max_chunk_bytes, MIN_CHUNK_BYTES) - _CHUNK_FRAMING
        # Running totals of the varint sizes: a slice's size is a difference of two entries.
        conn_sizes = _varint_sizes(self.arrays[1])
        # Protobuf encodes a negative int32 as a 10-byte varint.
        block_sizes = np.where(self.arrays[2] < 0, 10, _varint_sizes(np.maximum(self.arrays[2], 0)))
        self.cumsum = [None, np.concatenate([[0], np.cumsum(conn_sizes)]), np.concatenate([[0], np.cumsum(block_sizes)])]
        self.done = [0, 0, 0]
        self.sequence = 0

    def finished(self) -> bool:
        return (all(d == a.size for d, a in zip(self.done, self.arrays)) and self.sizes_done == self.sizes.size
                and all(d == f.size for d, f in zip(self.fields_done, self.fields)))

    def fraction(self) -> float:
        """Share of the values cut into chunks so far."""
        total = sum(a.size for a in self.arrays) + self.sizes.size + sum(f.size for f in self.fields)
        done = sum(self.done) + self.sizes_done + sum(self.fields_done)
        return 1.0 if total == 0 else done / total

    def _take(self, a: int, budget: int):
        cs = self.cumsum[a]
        begin = self.done[a]
        end = int(np.searchsorted(cs, cs[begin] + budget, side="right")) - 1
        end = min(max(end, begin), self.arrays[a].size)
        return end, budget - int(cs[end] - cs[begin])

    def next(self):
        chunk = pb2.MeshChunk(sequence=self.sequence)
        self.sequence += 1
        budget = self.payload
        coords = self.arrays[0]
        if self.done[0] < coords.size:
            n = min(coords.size - self.done[0], budget // 8)
            chunk.coordinates_offset = self.done[0]
            chunk.coordinates.extend(coords[self.done[0] : self.done[0] + n].tolist())
            self.done[0] += n
            budget -= 8 * n
            if self.done[0] < coords.size:
                return chunk
        for a, field in ((1, "connectivity"), (2, "block_ids")):
            values = self.arrays[a]
            if self.done[a] < values.size:
                end, budget = self._take(a, budget)
                if end > self.done[a]:
                    setattr(chunk, field + "_offset", self.done[a])
                    getattr(chunk, field).extend(values[self.done[a] : end].tolist())
                    self.done[a] = end
                if self.done[a] < values.size:
                    return chunk
        if self.sizes_done < self.sizes.size:
            n = min(self.sizes.size - self.sizes_done, budget // 8)
            chunk.target_sizes_offset = self.sizes_done
            chunk.target_sizes.extend(self.sizes[self.sizes_done : self.sizes_done + n].tolist())
            self.sizes_done += n
            budget -= 8 * n
            if self.sizes_done < self.sizes.size:
                return chunk
        for f, values in enumerate(self.fields):
            done = self.fields_done[f]
            if done >= values.size:
                continue
            if budget < _SLICE_FRAMING + 8:
                return chunk
            budget -= _SLICE_FRAMING
            n = min(values.size - done, budget // 8)
            chunk.field_values.add(field=f, offset=done, values=values[done : done + n].tolist())
            self.fields_done[f] += n
            budget -= 8 * n
            if self.fields_done[f] < values.size:
                return chunk
        return chunk


class _Assembler:
    """mesh_wire.cc's MeshAssembler for the reply: sequence numbers without gaps, each array's offset equal
    to what has arrived, no array longer than the header announces."""

    NAMES = ("coordinates", "connectivity", "block_ids", "old_nodes_to_new_nodes", "new_cells_to_old_cells")

    def __init__(self, header, input_nodes: int):
        if header.cell_type not in _VERTS_PER_CELL:
            raise ValueError(f"output_mesh has cell type {header.cell_type}")
        self.cell_type = header.cell_type
        self.nodes, self.cells = header.node_count, header.cell_count
        self.provenance = header.provenance
        self.input_nodes = input_nodes
        k = _VERTS_PER_CELL[header.cell_type]
        p = 1 if header.provenance else 0
        self.total = [3 * self.nodes, k * self.cells, self.cells, p * input_nodes, p * self.cells]
        self.parts: List[List] = [[] for _ in range(5)]
        self.size = [0] * 5
        self.next_sequence = 0
        # Fields: (name, association, components), their announced totals, the slices received.
        self.fields = [(f.name, f.association, max(1, f.components)) for f in header.fields]
        self.field_total = [c * (self.nodes if a == pb2.FIELD_ASSOCIATION_POINT else self.cells)
                            for _, a, c in self.fields]
        self.field_parts: List[List] = [[] for _ in self.fields]
        self.field_size = [0] * len(self.fields)

    def add(self, chunk) -> None:
        if chunk.sequence != self.next_sequence:
            raise ValueError(f"chunk {chunk.sequence} arrived where chunk {self.next_sequence} was expected")
        seq = self.next_sequence
        self.next_sequence += 1
        carried = 0
        for a, name in enumerate(self.NAMES):
            values = getattr(chunk, name)
            carried += len(values)
            if not values:
                continue
            if a >= 3 and not self.provenance:
                raise ValueError(f"chunk {seq} carries {name} but the header announced none")
            offset = getattr(chunk, name + "_offset")
            if offset != self.size[a]:
                raise ValueError(f"chunk {seq} has {name} at offset {offset} but {self.size[a]} values have arrived")
            if len(values) > self.total[a] - self.size[a]:
                raise ValueError(f"chunk {seq} brings {name} past the {self.total[a]} values the header announces")
            self.parts[a].append(values)
            self.size[a] += len(values)
        for s in chunk.field_values:
            if s.field >= len(self.fields):
                raise ValueError(f"chunk {seq} carries values of field {s.field}; the header announces {len(self.fields)}")
            name = self.fields[s.field][0]
            if s.offset != self.field_size[s.field]:
                raise ValueError(f"chunk {seq} has field '{name}' at offset {s.offset} but "
                                 f"{self.field_size[s.field]} values have arrived")
            if len(s.values) > self.field_total[s.field] - self.field_size[s.field]:
                raise ValueError(f"chunk {seq} brings field '{name}' past the {self.field_total[s.field]} values "
                                 "the header announces")
            self.field_parts[s.field].append(s.values)
            self.field_size[s.field] += len(s.values)
            carried += len(s.values)
        if carried == 0:
            raise ValueError(f"chunk {seq} carries no values")

    def fraction(self) -> float:
        """Share of the announced values that have arrived."""
        total = sum(self.total) + sum(self.field_total)
        return 1.0 if total == 0 else (sum(self.size) + sum(self.field_size)) / total

    def take_fields(self):
        """(point_data, cell_data): name -> (n,) or (n, components) float64 arrays."""
        point_data, cell_data = {}, {}
        for f, (name, association, components) in enumerate(self.fields):
            if self.field_size[f] != self.field_total[f]:
                raise ValueError(f"truncated: {self.field_size[f]} of {self.field_total[f]} values of field '{name}'")
            values = np.concatenate([np.asarray(p, dtype=np.float64) for p in self.field_parts[f]]) \
                if self.field_parts[f] else np.zeros(0)
            if components > 1:
                values = values.reshape(-1, components)
            (point_data if association == pb2.FIELD_ASSOCIATION_POINT else cell_data)[name] = values
        return point_data, cell_data

    def take(self):
        for a, name in enumerate(self.NAMES):
            if self.size[a] != self.total[a]:
                raise ValueError(f"truncated: {self.size[a]} of {self.total[a]} {name} values arrived")
        dtypes = (np.float64, np.uint32, np.int32, np.int32, np.int32)
        arrays = [
            np.concatenate([np.asarray(part, dtype=dtypes[a]) for part in self.parts[a]])
            if self.parts[a]
            else np.zeros(0, dtype=dtypes[a])
            for a in range(5)
        ]
        if not self.provenance:  # the mesh came back as it went: both maps are the identity
            arrays[3] = np.arange(self.input_nodes, dtype=np.int32)
            arrays[4] = np.arange(self.cells, dtype=np.int32)
        k = _VERTS_PER_CELL[self.cell_type]
        return arrays[1].reshape(-1, k), arrays[0].reshape(-1, 3), arrays[2], arrays[3], arrays[4]


def _message_to_dict(message) -> Dict:
    """A proto message as plain Python values, keyed by the proto field names (maps as dicts)."""
    out = {}
    for field in message.DESCRIPTOR.fields:
        value = getattr(message, field.name)
        if field.message_type is not None and field.message_type.GetOptions().map_entry:
            out[field.name] = dict(value)
        elif field.label == field.LABEL_REPEATED:
            out[field.name] = [
                _message_to_dict(v) if field.message_type is not None else v for v in value
            ]
        elif field.message_type is not None:
            out[field.name] = _message_to_dict(value)
        else:
            out[field.name] = value
    return out


def _region(box, sphere, cell_ids, blocks):
    given = [r is not None for r in (box, sphere, cell_ids, blocks)]
    if sum(given) != 1:
        raise ValueError("give exactly one region: box=, sphere=, cell_ids= or blocks=")
    region = pb2.Region()
    if box is not None:
        box = [float(v) for v in box]
        if len(box) not in (4, 6):
            raise ValueError("box= takes (x0, y0, x1, y1) or (x0, y0, z0, x1, y1, z1)")
        d = len(box) // 2
        lo = box[:d] + [0.0] * (3 - d)
        hi = box[d:] + [0.0] * (3 - d)
        region.box.min.x, region.box.min.y, region.box.min.z = lo
        region.box.max.x, region.box.max.y, region.box.max.z = hi
    elif sphere is not None:
        sphere = [float(v) for v in sphere]
        if len(sphere) not in (3, 4):
            raise ValueError("sphere= takes (cx, cy, r) or (cx, cy, cz, r)")
        centre = sphere[:-1] + [0.0] * (4 - len(sphere))
        region.sphere.center.x, region.sphere.center.y, region.sphere.center.z = centre
        region.sphere.radius = sphere[-1]
    elif cell_ids is not None:
        # Consecutive ids as ranges, in the list's order, as the C++ client sends them.
        ids = [int(i) for i in cell_ids]
        i = 0
        while i < len(ids):
            j = i + 1
            while j < len(ids) and ids[j] == ids[j - 1] + 1:
                j += 1
            region.cells.ranges.add(first=ids[i], last=ids[j - 1])
            i = j
    else:
        region.blocks.block_ids.extend(int(b) for b in blocks)
    return region


def _mesh_arrays(cells, coords, block_ids):
    cells = np.ascontiguousarray(cells)
    if cells.ndim != 2 or cells.shape[1] not in (4, 8):
        raise ValueError("cells must be an (ncells, 4) QUAD4 or (ncells, 8) HEX8 array of node ids")
    if cells.size and (cells.min() < 0 or cells.max() > 0xFFFFFFFF):
        raise ValueError("cells: node ids must be in [0, 2^32)")
    coords = np.asarray(coords, dtype=np.float64)
    if coords.ndim != 2 or coords.shape[1] not in (2, 3):
        raise ValueError("coords must be an (nnodes, 2) or (nnodes, 3) array")
    if coords.shape[1] == 2:
        coords = np.hstack([coords, np.zeros((coords.shape[0], 1))])
    blocks = np.zeros(cells.shape[0], dtype=np.int32) if block_ids is None else np.asarray(block_ids, dtype=np.int32)
    if blocks.shape != (cells.shape[0],):
        raise ValueError("block_ids must hold one id per cell")
    cell_type = QUAD4 if cells.shape[1] == 4 else HEX8
    return cell_type, cells.astype(np.uint32), np.ascontiguousarray(coords), blocks


def _vector(target, values, what: str) -> None:
    values = [float(v) for v in values]
    if len(values) not in (2, 3):
        raise ValueError(f"{what} takes (x, y) or (x, y, z)")
    values += [0.0] * (3 - len(values))
    target.x, target.y, target.z = values


def _corners(box, min_target, max_target, what: str) -> None:
    box = [float(v) for v in box]
    if len(box) not in (4, 6):
        raise ValueError(f"{what} takes (x0, y0, x1, y1) or (x0, y0, z0, x1, y1, z1)")
    d = len(box) // 2
    _vector(min_target, box[:d], what)
    _vector(max_target, box[d:], what)


_FIELD_KEYS = {
    "box": {"box", "v_in", "v_out", "thickness"},
    "ball": {"center", "radius", "v_in", "v_out", "thickness"},
    "threshold": {"dist_min", "dist_max", "size_min", "size_max", "sigmoid", "points", "box", "side_set_id"},
}


def _size_field(field: Dict):
    """A pb2.SizeField from {"box": {...}} | {"ball": {...}} | {"threshold": {...}} (Gmsh's fields, the
    parameters of meshadapt coarsen --size-box / --size-ball / --size-threshold; docs/coarsening.md,
    "Size fields")."""
    if not isinstance(field, dict) or len(field) != 1 or next(iter(field)) not in _FIELD_KEYS:
        raise ValueError('size_field= takes one of {"box": {...}}, {"ball": {...}}, {"threshold": {...}}')
    kind, params = next(iter(field.items()))
    unknown = set(params) - _FIELD_KEYS[kind]
    if unknown:
        raise ValueError(f"size_field {kind}: unknown parameter(s) {sorted(unknown)}")
    out = pb2.SizeField()
    try:
        if kind == "box":
            _corners(params["box"], out.box.min, out.box.max, "size_field box: box")
            out.box.v_in, out.box.v_out = float(params["v_in"]), float(params["v_out"])
            out.box.thickness = float(params.get("thickness", 0.0))
        elif kind == "ball":
            _vector(out.ball.center, params["center"], "size_field ball: center")
            out.ball.radius = float(params["radius"])
            out.ball.v_in, out.ball.v_out = float(params["v_in"]), float(params["v_out"])
            out.ball.thickness = float(params.get("thickness", 0.0))
        else:
            t = out.threshold
            t.dist_min, t.dist_max = float(params["dist_min"]), float(params["dist_max"])
            t.size_min, t.size_max = float(params["size_min"]), float(params["size_max"])
            t.sigmoid = bool(params.get("sigmoid", False))
            sources = [k for k in ("points", "box", "side_set_id") if k in params]
            if len(sources) != 1:
                raise ValueError("size_field threshold: give exactly one of points=, box=, side_set_id=")
            if "points" in params:
                for point in params["points"]:
                    _vector(t.points.points.add(), point, "size_field threshold: points")
            elif "box" in params:
                _corners(params["box"], t.box.min, t.box.max, "size_field threshold: box")
            else:
                t.side_set_id = int(params["side_set_id"])
    except KeyError as e:
        raise ValueError(f"size_field {kind}: missing parameter {e.args[0]!r}") from None
    return out


def _fields_to_header(point_data, cell_data, categorical, nnodes: int, ncells: int, header) -> List[np.ndarray]:
    """point_data / cell_data into header.fields; returns their values in that order for the chunker."""
    values = []
    categorical = set(categorical)
    named = set()
    for data, association, count, what in ((point_data, pb2.FIELD_ASSOCIATION_POINT, nnodes, "node"),
                                           (cell_data, pb2.FIELD_ASSOCIATION_CELL, ncells, "cell")):
        for name, array in (data or {}).items():
            array = np.asarray(array, dtype=np.float64)
            if array.ndim == 1:
                array = array.reshape(-1, 1)
            if array.ndim != 2 or array.shape[0] != count or not 1 <= array.shape[1] <= 9:
                raise ValueError(f"field '{name}': shape {np.shape(array)}; want ({count},) or ({count}, k), k <= 9, "
                                 f"one row per {what}")
            if name in named:
                raise ValueError(f"field '{name}' is given twice")
            named.add(name)
            kind = pb2.FIELD_KIND_UNSPECIFIED
            if name in categorical:
                if association != pb2.FIELD_ASSOCIATION_CELL:
                    raise ValueError(f"field '{name}': categorical is for cell_data")
                kind = pb2.FIELD_KIND_CATEGORICAL
            header.fields.add(name=str(name), association=association, components=array.shape[1], kind=kind)
            values.append(array.ravel())
    unknown = categorical - named
    if unknown:
        raise ValueError(f"categorical names no field: {sorted(unknown)}")
    return values


def _sets_to_proto(sets: Dict, out) -> None:
    """coarsen(sets=) into a pb2.MeshSets; the server checks ids, cells, facets and nodes."""
    unknown = set(sets) - {"side_sets", "node_sets", "block_names"}
    if unknown:
        raise ValueError(f"sets: unknown key(s) {sorted(unknown)} (side_sets, node_sets, block_names)")
    for s in sets.get("side_sets", ()):
        cells, facets = np.asarray(s["cells"]).ravel(), np.asarray(s["local_facets"]).ravel()
        if cells.shape != facets.shape:
            raise ValueError(f"side set {s['id']}: cells and local_facets must have the same length")
        out.side_sets.add(id=int(s["id"]), name=str(s.get("name", "")), cells=cells.tolist(),
                          local_facets=facets.tolist())
    for s in sets.get("node_sets", ()):
        out.node_sets.add(id=int(s["id"]), name=str(s.get("name", "")), nodes=np.asarray(s["nodes"]).ravel().tolist())
    for block, name in sets.get("block_names", {}).items():
        out.block_names[int(block)] = str(name)


def _sets_from_proto(sets) -> Dict:
    return {
        "side_sets": [
            {"id": s.id, "name": s.name, "cells": np.asarray(s.cells, dtype=np.uint32),
             "local_facets": np.asarray(s.local_facets, dtype=np.uint32)}
            for s in sets.side_sets
        ],
        "node_sets": [
            {"id": s.id, "name": s.name, "nodes": np.asarray(s.nodes, dtype=np.uint32)} for s in sets.node_sets
        ],
        "block_names": dict(sets.block_names),
    }


def _read_pem(what: str, path: str) -> bytes:
    """A TLS file's PEM text, as the C++ client reads it: gRPC takes an empty root set for "the public
    roots", so an empty, unreadable or non-PEM --tls-ca would silently trust every public CA."""
    if not path:
        raise ValueError(f"{what}: no file given")
    if os.path.isdir(path):
        raise ValueError(f"{what}: {path} is a directory, not a PEM file")
    try:
        with open(path, "rb") as f:
            content = f.read()
    except OSError:
        raise ValueError(f"{what}: cannot read {path}") from None
    if b"-----BEGIN " not in content:
        raise ValueError(f"{what}: {path} " + ("is empty" if not content else "holds no PEM block (-----BEGIN ...)"))
    return content


class Client:
    """A channel to one meshadapt-server. `target`: HOST:PORT; `tls_ca` (PEM path of the server's CA) turns
    on TLS, with `tls_cert` / `tls_key` (PEM paths) for mutual TLS and `tls_server_name` to check another
    name than the target's host; `timeout`: seconds per call (None: no deadline). An empty, unreadable or
    non-PEM TLS file, or a certificate without its key, is a ValueError naming the file."""

    def __init__(
        self,
        target: str,
        *,
        timeout: Optional[float] = None,
        chunk_bytes: int = DEFAULT_CHUNK_BYTES,
        tls_ca: Optional[str] = None,
        tls_cert: Optional[str] = None,
        tls_key: Optional[str] = None,
        tls_server_name: Optional[str] = None,
    ):
        self.timeout = timeout
        self.chunk_bytes = max(int(chunk_bytes), MIN_CHUNK_BYTES)
        # The server sends chunks of at most what we ask for, plus its own small messages.
        options = [("grpc.max_receive_message_length", self.chunk_bytes + (1 << 20)), ("grpc.max_send_message_length", -1)]
        if tls_ca is not None:
            ca = _read_pem("TLS CA", tls_ca)
            key = cert = None
            if tls_cert or tls_key:
                cert = _read_pem("TLS client certificate", tls_cert)
                key = _read_pem("TLS client key", tls_key)
            credentials = grpc.ssl_channel_credentials(ca, key, cert)
            if tls_server_name:
                options.append(("grpc.ssl_target_name_override", tls_server_name))
            self._channel = grpc.secure_channel(target, credentials, options=options)
        elif tls_cert or tls_key:
            raise ValueError("a TLS client certificate needs the server's CA as well (tls_ca=)")
        else:
            self._channel = grpc.insecure_channel(target, options=options)
        self._stub = pb2_grpc.MeshAdaptServiceStub(self._channel)

    def close(self) -> None:
        self._channel.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def server_info(self) -> Dict:
        try:
            response = self._stub.GetServerInfo(pb2.GetServerInfoRequest(), timeout=self.timeout)
        except grpc.RpcError as e:
            raise MeshAdaptError(e.code(), e.details()) from None
        info = _message_to_dict(response)
        info["supported_cell_types"] = [pb2.CellType.Name(t) for t in response.supported_cell_types]
        return info

    def coarsen(
        self,
        cells,
        coords,
        *,
        box: Optional[Sequence[float]] = None,
        sphere: Optional[Sequence[float]] = None,
        cell_ids: Optional[Sequence[int]] = None,
        blocks: Optional[Sequence[int]] = None,
        levels: int = 1,
        block_ids=None,
        dry_run: bool = False,
        request_id: str = "",
        on_progress: Optional[Callable[[str, float], None]] = None,
        feature_angle_deg: Optional[float] = None,
        hausd: float = 0.0,
        size_field: Optional[Dict] = None,
        node_sizes=None,
        cell_sizes=None,
        hgrad: Optional[float] = None,
        sets: Optional[Dict] = None,
        point_data: Optional[Dict] = None,
        cell_data: Optional[Dict] = None,
        categorical: Sequence[str] = (),
        region_only: str = "never",
        _piece=None,
        _operation: Optional[Tuple[int, Dict]] = None,
    ) -> CoarsenResult:
        """Coarsens the mesh inside the region (exactly one of box, sphere, cell_ids, blocks; see
        `meshadapt coarsen`). cells: (ncells, 4) QUAD4 or (ncells, 8) HEX8 node ids in Gmsh/VTK order;
        coords: (nnodes, 3), or (nnodes, 2) for a quad mesh; block_ids: one per cell (default all 0).
        feature_angle_deg (default the server's, 45) and hausd (default 0: 0.1 x the local boundary edge
        length) are `--feature-angle` and `--hausd` (docs/coarsening.md "Curved boundaries").
        Size fields, in place of the region (`levels` is then the most levels, 0: 8): size_field=
        {"box": {"box": (x0, y0, x1, y1), "v_in", "v_out", "thickness"}} | {"ball": {"center", "radius",
        "v_in", "v_out", "thickness"}} | {"threshold": {"dist_min", "dist_max", "size_min", "size_max",
        "sigmoid", and one of "points": [(x, y, z), ...], "box": (...), "side_set_id": id}}, or node_sizes=
        (one target per node) or cell_sizes= (one per cell). hgrad: the size field's gradation (`--hgrad`:
        targets grow by at most this factor > 1 between neighbouring cells; None: the server's 2; 0: off).
        diagnostics["size_fit"] then holds the size-fit report (cell_fit, edge_fit, asked_cell_fit,
        asked_edge_fit: 7-bin histograms with within_07_14 and within_factor_2; gradation).
        sets: the mesh's side sets, node sets and block names ({"side_sets": [{"id", "name", "cells",
        "local_facets"}], "node_sets": [{"id", "name", "nodes"}], "block_names": {id: name}}), carried
        through and returned as result.sets.
        point_data / cell_data: solution fields, name -> (nnodes,) / (ncells,) or (n, k) arrays (k <= 9),
        carried onto the output (docs/coarsening.md "Field transfer"): point fields interpolated (linear fields exact),
        cell fields conservative, or by majority for the names in `categorical` (material ids); returned
        as result.point_data / result.cell_data with result.field_transfers.
        on_progress(stage, fraction): "uploading" as the request's chunks go out (from gRPC's sending
        thread), then the server's "queued", "validating", "coarsening", and "sending" as the output arrives.
        region_only: "never" (default) sends the whole mesh; "always" sends only the region and the cells
        around it (region_piece.PIECE_LAYERS layers) with the rim fixed and stitches the server's result back
        (the output is the whole-mesh call's bit for bit; not with a size field, fields or dry_run); "auto"
        does so when those cells are at most a quarter of the mesh and nothing rules it out.
        Raises MeshAdaptError with the server's status code, ValueError for bad arguments."""
        if region_only not in ("never", "auto", "always"):
            raise ValueError(f"region_only= is 'never', 'auto' or 'always', not {region_only!r}")
        if region_only != "never" and _operation is not None:
            raise ValueError("region_only= goes with coarsening only")
        cell_type, cells, coords, block_array = _mesh_arrays(cells, coords, block_ids)
        if region_only != "never":
            ruled_out = (dry_run or size_field is not None or node_sizes is not None or cell_sizes is not None
                         or bool(point_data) or bool(cell_data))
            if ruled_out and region_only == "always":
                raise ValueError("region_only='always': not with a size field, fields or dry_run")
            if [r is not None for r in (box, sphere, cell_ids, blocks)].count(True) != 1:
                _region(box, sphere, cell_ids, blocks)  # raises the usual ValueError
            piece = None if ruled_out else region_piece.cut(cells, coords, block_array, box=box, sphere=sphere,
                                                             cell_ids=cell_ids, block_list=blocks, sets=sets)
            if piece is not None and (region_only == "always" or region_piece.pays(piece, cells.shape[0])):
                return self._coarsen_piece(cells, coords, block_array, sets, piece, dict(
                    box=box, sphere=sphere, blocks=blocks, levels=levels, request_id=request_id,
                    on_progress=on_progress, feature_angle_deg=feature_angle_deg, hausd=hausd))
        header = pb2.CoarsenHeader(request_id=request_id)
        header.mesh.cell_type = cell_type
        header.mesh.node_count = coords.shape[0]
        header.mesh.cell_count = cells.shape[0]
        if sets is not None:
            _sets_to_proto(sets, header.mesh.sets)
        field_values = _fields_to_header(point_data, cell_data, categorical, coords.shape[0], cells.shape[0],
                                         header.mesh)
        sizes = None
        fields = [f for f in (size_field, node_sizes, cell_sizes) if f is not None]
        regions = [r for r in (box, sphere, cell_ids, blocks) if r is not None]
        if len(fields) > 1:
            raise ValueError("give at most one of size_field=, node_sizes=, cell_sizes=")
        if fields and regions:
            raise ValueError("a size field replaces the region: give one or the other")
        if size_field is not None:
            header.size_field.CopyFrom(_size_field(size_field))
        elif node_sizes is not None or cell_sizes is not None:
            per_node = node_sizes is not None
            sizes = np.asarray(node_sizes if per_node else cell_sizes, dtype=np.float64).ravel()
            want = coords.shape[0] if per_node else cells.shape[0]
            if sizes.size != want:
                raise ValueError(f"{'node' if per_node else 'cell'}_sizes: {sizes.size} values for {want} "
                                 f"{'nodes' if per_node else 'cells'}")
            (header.size_field.node_values if per_node else header.size_field.cell_values).SetInParent()
        elif not (dry_run and not regions):
            header.region.CopyFrom(_region(box, sphere, cell_ids, blocks))
        if hgrad is not None:
            if not fields:
                raise ValueError("hgrad= goes with a size field (size_field=, node_sizes= or cell_sizes=)")
            header.size_field.hgrad = float(hgrad)
        if _operation is None or _operation[0] != pb2.OPERATION_REFINE:
            header.options.levels = int(levels)
        if _operation is not None:
            header.operation = _operation[0]
            header.refine.CopyFrom(pb2.RefineSettings(**_operation[1]))
        header.options.dry_run = dry_run
        header.options.max_chunk_bytes = self.chunk_bytes
        if feature_angle_deg is not None:
            header.options.feature_angle_deg = float(feature_angle_deg)
        header.options.hausd = float(hausd)
        if _piece is not None:
            header.piece.frozen_nodes.extend(_piece.frozen_nodes.tolist())
            header.piece.frozen_cells.extend(_piece.frozen_cells.tolist())
            header.piece.input_min_scaled_jacobian = _piece.input_min_quality

        def requests():
            yield pb2.CoarsenRequest(header=header)
            chunker = _Chunker(cells, coords, block_array, self.chunk_bytes, sizes, field_values)
            while not chunker.finished():
                message = pb2.CoarsenRequest(chunk=chunker.next())
                # Drawn as the chunk is handed to gRPC (which asks for the next one once it has taken it),
                # so 100% comes before the server can have the whole mesh and answer "queued".
                if on_progress is not None:
                    on_progress("uploading", chunker.fraction())
                yield message

        assembler = None
        kept = (0, 0)
        diagnostics = summary = None
        out_sets: Dict = {}
        try:
            for response in self._stub.Coarsen(requests(), timeout=self.timeout):
                kind = response.WhichOneof("event")
                if kind == "progress" and on_progress is not None:
                    on_progress(_STAGES.get(response.progress.stage, "unspecified"), response.progress.fraction)
                elif kind == "diagnostics":
                    diagnostics = response.diagnostics
                elif kind == "output_mesh":
                    assembler = _Assembler(response.output_mesh, coords.shape[0])
                    kept = (response.output_mesh.kept_cells, response.output_mesh.kept_nodes)
                    out_sets = _sets_from_proto(response.output_mesh.sets)
                elif kind == "output_chunk":
                    if assembler is None:
                        raise ValueError("output chunk before the output mesh header")
                    assembler.add(response.output_chunk)
                    if on_progress is not None:
                        on_progress("sending", assembler.fraction())
                elif kind == "summary":
                    summary = response.summary
        except grpc.RpcError as e:
            raise MeshAdaptError(e.code(), e.details()) from None
        except ValueError as e:
            raise MeshAdaptError(grpc.StatusCode.DATA_LOSS, f"bad reply from the server: {e}") from None
        if assembler is None or diagnostics is None or summary is None:
            raise MeshAdaptError(
                grpc.StatusCode.DATA_LOSS, "the server's reply lacks the output mesh, the diagnostics or the summary"
            )
        if _operation is not None:
            # A server older than the operation field ignores it and coarsens: no refine / adapt diagnostics.
            name = "refine" if _operation[0] == pb2.OPERATION_REFINE else "adapt"
            if not diagnostics.coarsen.HasField(name):
                raise MeshAdaptError(grpc.StatusCode.UNIMPLEMENTED,
                                     f"the server does not know operation {name} (a meshadapt-server older than it)")
        try:
            out_cells, out_coords, out_blocks, old2new, new2old = assembler.take()
            out_point_data, out_cell_data = assembler.take_fields()
        except ValueError as e:
            raise MeshAdaptError(grpc.StatusCode.DATA_LOSS, f"bad reply from the server: {e}") from None
        digest = hashlib.sha256(canonical_bytes(assembler.cell_type, out_cells, out_coords, out_blocks)).digest()
        if digest != summary.output_sha256:
            raise MeshAdaptError(grpc.StatusCode.DATA_LOSS, "the output mesh does not match the server's SHA-256")
        summary_dict = _message_to_dict(summary)
        summary_dict["output_sha256"] = summary.output_sha256.hex()
        return CoarsenResult(
            cell_type=assembler.cell_type,
            cells=out_cells,
            coords=out_coords,
            block_ids=out_blocks,
            old_nodes_to_new_nodes=old2new,
            new_cells_to_old_cells=new2old,
            diagnostics=_message_to_dict(diagnostics.coarsen),
            warnings=list(diagnostics.warnings),
            summary=summary_dict,
            sha256=digest.hex(),
            sets=out_sets,
            point_data=out_point_data,
            cell_data=out_cell_data,
            field_transfers={r.name: _message_to_dict(r) for r in diagnostics.coarsen.field_transfers},
            kept_cells=out_cells.shape[0] if summary.unchanged else int(kept[0]),
            kept_nodes=out_coords.shape[0] if summary.unchanged else int(kept[1]),
        )

    def _coarsen_piece(self, cells, coords, blocks, sets, piece, kwargs) -> CoarsenResult:
        """The piece's call and the stitch (coarsen(region_only=))."""
        cell_ids = None if piece.cell_ids is None else piece.cell_ids.tolist()
        part = self.coarsen(piece.cells, piece.coords, block_ids=piece.block_ids, cell_ids=cell_ids,
                            sets=piece.sets, _piece=piece, **kwargs)
        try:
            out_cells, out_coords, out_blocks, old2new, new2old, out_sets, kept_cells = region_piece.stitch(
                cells, coords, blocks, sets, piece, part, part.kept_cells, part.kept_nodes)
        except region_piece.RimChanged as e:
            raise MeshAdaptError(grpc.StatusCode.FAILED_PRECONDITION, f"{e}: coarsen the whole mesh instead") from None
        diagnostics = dict(part.diagnostics)
        diagnostics.update(input_cells=cells.shape[0], input_nodes=coords.shape[0], output_cells=out_cells.shape[0],
                           output_nodes=out_coords.shape[0])
        cell_type = QUAD4 if cells.shape[1] == 4 else HEX8
        digest = hashlib.sha256(canonical_bytes(cell_type, out_cells, out_coords, out_blocks)).hexdigest()
        return dataclasses.replace(
            part, cells=out_cells, coords=out_coords, block_ids=out_blocks, old_nodes_to_new_nodes=old2new,
            new_cells_to_old_cells=new2old, diagnostics=diagnostics, sha256=digest,
            sets=out_sets if out_sets is not None else {}, kept_cells=kept_cells,
            kept_nodes=out_coords.shape[0] - (part.coords.shape[0] - part.kept_nodes),
            piece_cells=piece.sub2full_cell.size)


    def refine(self, cells, coords, *, levels: int = 0, size_ratio: Optional[float] = None,
               smoothing: Optional[bool] = None, **kwargs) -> CoarsenResult:
        """Refines the mesh conformingly (`meshadapt refine`, header.operation REFINE) inside the region
        (box=, sphere=, cell_ids=, blocks=) or where cells are larger than size_ratio (default sqrt 2) x the
        target of size_field= / node_sizes= / cell_sizes=. levels: 1 to 8 (0: 1 for a region, 3 with a size
        field); smoothing: of the template nodes (default True). Every other keyword as coarsen() (block_ids,
        sets, point_data / cell_data, feature_angle_deg, hausd, dry_run, on_progress, request_id). Input
        nodes keep their ids; result.diagnostics["refine"] holds cells_refined, cells_templated and
        level_region_cells."""
        settings = {"levels": int(levels)}
        if size_ratio is not None:
            settings["size_ratio"] = float(size_ratio)
        if smoothing is not None:
            settings["smoothing"] = bool(smoothing)
        return self.coarsen(cells, coords, _operation=(pb2.OPERATION_REFINE, settings), **kwargs)

    def adapt(self, cells, coords, *, rounds: int = 0, coarsen_levels: int = 0, refine_levels: int = 0,
              **kwargs) -> CoarsenResult:
        """Adapts the mesh to one size field in both directions (`meshadapt adapt`, header.operation ADAPT):
        size_field= / node_sizes= / cell_sizes= required, no region. rounds (0: 3, at most 16) of coarsening
        (coarsen_levels, 0: 8) then refinement (refine_levels, 0: 3) while the size fit improves. Other
        keywords as coarsen(). result.diagnostics["adapt"] holds fit_before, fit_after and the rounds;
        result.diagnostics["size_fit"] is the fit after."""
        settings = {"levels": int(refine_levels), "rounds": int(rounds)}
        return self.coarsen(cells, coords, levels=int(coarsen_levels), _operation=(pb2.OPERATION_ADAPT, settings),
                            **kwargs)


def default_server() -> str:
    return os.environ.get("MESHADAPT_SERVER", "127.0.0.1:50051")


def coarsen(cells, coords, *, server: Optional[str] = None, timeout: Optional[float] = None, tls_ca=None,
            tls_cert=None, tls_key=None, tls_server_name=None, **kwargs) -> CoarsenResult:
    """One call on a fresh channel: Client(server, tls...).coarsen(cells, coords, **kwargs). `server` defaults
    to $MESHADAPT_SERVER, else 127.0.0.1:50051."""
    with Client(server or default_server(), timeout=timeout, tls_ca=tls_ca, tls_cert=tls_cert, tls_key=tls_key,
                tls_server_name=tls_server_name) as client:
        return client.coarsen(cells, coords, **kwargs)


def refine(cells, coords, *, server: Optional[str] = None, timeout: Optional[float] = None, **kwargs) -> CoarsenResult:
    """One call on a fresh channel: Client(server).refine(cells, coords, **kwargs) (TLS keywords as coarsen())."""
    tls = {k: kwargs.pop(k) for k in ("tls_ca", "tls_cert", "tls_key", "tls_server_name") if k in kwargs}
    with Client(server or default_server(), timeout=timeout, **tls) as client:
        return client.refine(cells, coords, **kwargs)


def adapt(cells, coords, *, server: Optional[str] = None, timeout: Optional[float] = None, **kwargs) -> CoarsenResult:
    """One call on a fresh channel: Client(server).adapt(cells, coords, **kwargs) (TLS keywords as coarsen())."""
    tls = {k: kwargs.pop(k) for k in ("tls_ca", "tls_cert", "tls_key", "tls_server_name") if k in kwargs}
    with Client(server or default_server(), timeout=timeout, **tls) as client:
        return client.adapt(cells, coords, **kwargs)


def server_info(server: Optional[str] = None, timeout: Optional[float] = None, **tls) -> Dict:
    """GetServerInfo on a fresh channel; `tls` as Client's tls_ca=, tls_cert=, tls_key=, tls_server_name=."""
    with Client(server or default_server(), timeout=timeout, **tls) as client:
        return client.server_info()
