# SPDX-License-Identifier: Apache-2.0
"""Python client of meshadapt.v1: numpy arrays in, the coarsened mesh and its diagnostics out.

The wire rules (chunk sizes, array order, offsets, the checksum) are those of proto/wire/mesh_wire.cc, so a
request from here is cut into the same messages as one from the C++ client.
"""

import dataclasses
import hashlib
import os
import struct
from typing import Callable, Dict, List, Optional, Sequence

import grpc
import numpy as np

from ._stubs import pb2, pb2_grpc

DEFAULT_CHUNK_BYTES = 1 << 20
MIN_CHUNK_BYTES = 1024
# Tag, length and offset fields of a chunk inside its CoarsenRequest at their largest (mesh_wire.cc).
_CHUNK_FRAMING = 128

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
    CoarsenSummary as a dict; sha256: hex digest of canonical_bytes(), checked against the server's.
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

    def __init__(self, cells: np.ndarray, coords: np.ndarray, blocks: np.ndarray, max_chunk_bytes: int):
        self.arrays = [coords.ravel(), cells.ravel(), blocks.ravel()]
        self.payload = max(max_chunk_bytes, MIN_CHUNK_BYTES) - _CHUNK_FRAMING
        # Running totals of the varint sizes: a slice's size is a difference of two entries.
        conn_sizes = _varint_sizes(self.arrays[1])
        # Protobuf encodes a negative int32 as a 10-byte varint.
        block_sizes = np.where(self.arrays[2] < 0, 10, _varint_sizes(np.maximum(self.arrays[2], 0)))
        self.cumsum = [None, np.concatenate([[0], np.cumsum(conn_sizes)]), np.concatenate([[0], np.cumsum(block_sizes)])]
        self.done = [0, 0, 0]
        self.sequence = 0

    def finished(self) -> bool:
        return all(d == a.size for d, a in zip(self.done, self.arrays))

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
        if carried == 0:
            raise ValueError(f"chunk {seq} carries no values")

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


class Client:
    """A channel to one meshadapt-server. `target`: HOST:PORT; `tls_ca` (PEM path) turns on TLS, with
    `tls_cert` / `tls_key` for mutual TLS; `timeout`: seconds per call (None: no deadline)."""

    def __init__(
        self,
        target: str,
        *,
        timeout: Optional[float] = None,
        chunk_bytes: int = DEFAULT_CHUNK_BYTES,
        tls_ca: Optional[str] = None,
        tls_cert: Optional[str] = None,
        tls_key: Optional[str] = None,
    ):
        self.timeout = timeout
        self.chunk_bytes = max(int(chunk_bytes), MIN_CHUNK_BYTES)
        # The server sends chunks of at most what we ask for, plus its own small messages.
        options = [("grpc.max_receive_message_length", self.chunk_bytes + (1 << 20)), ("grpc.max_send_message_length", -1)]
        if tls_ca:
            read = lambda path: open(path, "rb").read() if path else None  # noqa: E731
            credentials = grpc.ssl_channel_credentials(read(tls_ca), read(tls_key), read(tls_cert))
            self._channel = grpc.secure_channel(target, credentials, options=options)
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
    ) -> CoarsenResult:
        """Coarsens the mesh inside the region (exactly one of box, sphere, cell_ids, blocks; see
        `meshadapt coarsen`). cells: (ncells, 4) QUAD4 or (ncells, 8) HEX8 node ids in Gmsh/VTK order;
        coords: (nnodes, 3), or (nnodes, 2) for a quad mesh; block_ids: one per cell (default all 0).
        feature_angle_deg (default the server's, 45) and hausd (default 0: 0.1 x the local boundary edge
        length) are `--feature-angle` and `--hausd` (README "Curved boundaries").
        Raises MeshAdaptError with the server's status code, ValueError for bad arguments."""
        cell_type, cells, coords, block_array = _mesh_arrays(cells, coords, block_ids)
        header = pb2.CoarsenHeader(request_id=request_id)
        header.mesh.cell_type = cell_type
        header.mesh.node_count = coords.shape[0]
        header.mesh.cell_count = cells.shape[0]
        if not (dry_run and all(r is None for r in (box, sphere, cell_ids, blocks))):
            header.region.CopyFrom(_region(box, sphere, cell_ids, blocks))
        header.options.levels = int(levels)
        header.options.dry_run = dry_run
        header.options.max_chunk_bytes = self.chunk_bytes
        if feature_angle_deg is not None:
            header.options.feature_angle_deg = float(feature_angle_deg)
        header.options.hausd = float(hausd)

        def requests():
            yield pb2.CoarsenRequest(header=header)
            chunker = _Chunker(cells, coords, block_array, self.chunk_bytes)
            while not chunker.finished():
                yield pb2.CoarsenRequest(chunk=chunker.next())

        assembler = None
        diagnostics = summary = None
        try:
            for response in self._stub.Coarsen(requests(), timeout=self.timeout):
                kind = response.WhichOneof("event")
                if kind == "progress" and on_progress is not None:
                    on_progress(_STAGES.get(response.progress.stage, "unspecified"), response.progress.fraction)
                elif kind == "diagnostics":
                    diagnostics = response.diagnostics
                elif kind == "output_mesh":
                    assembler = _Assembler(response.output_mesh, coords.shape[0])
                elif kind == "output_chunk":
                    if assembler is None:
                        raise ValueError("output chunk before the output mesh header")
                    assembler.add(response.output_chunk)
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
        try:
            out_cells, out_coords, out_blocks, old2new, new2old = assembler.take()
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
        )


def default_server() -> str:
    return os.environ.get("MESHADAPT_SERVER", "127.0.0.1:50051")


def coarsen(cells, coords, *, server: Optional[str] = None, timeout: Optional[float] = None, **kwargs) -> CoarsenResult:
    """One call on a fresh channel: Client(server).coarsen(cells, coords, **kwargs). `server` defaults to
    $MESHADAPT_SERVER, else 127.0.0.1:50051."""
    with Client(server or default_server(), timeout=timeout) as client:
        return client.coarsen(cells, coords, **kwargs)


def server_info(server: Optional[str] = None, timeout: Optional[float] = None) -> Dict:
    with Client(server or default_server(), timeout=timeout) as client:
        return client.server_info()
