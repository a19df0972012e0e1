# SPDX-License-Identifier: Apache-2.0
"""meshadapt_client: Python client of the meshadapt.v1 gRPC service.

    import meshadapt_client as ma
    result = ma.coarsen(cells, coords, box=(2.6, 0.1, 3.9, 1.9), levels=2, server="127.0.0.1:50051")
    result.cells, result.coords, result.block_ids, result.diagnostics

    mesh, result = ma.coarsen_mesh("deploy/examples/plate_with_hole.msh", box=..., server=...)  # meshio
"""

from .client import (
    DEFAULT_CHUNK_BYTES,
    HEX8,
    MIN_CHUNK_BYTES,
    QUAD4,
    Client,
    CoarsenResult,
    MeshAdaptError,
    adapt,
    canonical_bytes,
    coarsen,
    refine,
    server_info,
)
from .meshio_bridge import coarsen_mesh, from_meshio, point_sets_to_sets, to_meshio

__all__ = [
    "DEFAULT_CHUNK_BYTES",
    "HEX8",
    "MIN_CHUNK_BYTES",
    "QUAD4",
    "Client",
    "CoarsenResult",
    "MeshAdaptError",
    "adapt",
    "canonical_bytes",
    "coarsen",
    "coarsen_mesh",
    "from_meshio",
    "point_sets_to_sets",
    "refine",
    "server_info",
    "to_meshio",
]
__version__ = "0.1.0"
