# SPDX-License-Identifier: Apache-2.0
"""Finds the meshadapt.v1 stubs that the build generates (protoc + grpc_python_plugin).

They are build outputs, never checked in, so they match the .proto of the tree they were built from. Looked
for, in order: already importable (PYTHONPATH), $MESHADAPT_PYTHON_STUBS, the package's own _gen/ (what
`pip install ./clients/python` generates, see setup.py), then <repo>/build/clients/python/gen (the quick
start's build directory).
"""

import os
import sys
from pathlib import Path


def _load():
    try:
        from meshadapt.v1 import meshadapt_pb2, meshadapt_pb2_grpc  # noqa: F401

        return meshadapt_pb2, meshadapt_pb2_grpc
    except ImportError:
        pass
    candidates = []
    if os.environ.get("MESHADAPT_PYTHON_STUBS"):
        candidates.append(Path(os.environ["MESHADAPT_PYTHON_STUBS"]))
    candidates.append(Path(__file__).resolve().parent / "_gen")
    here = Path(__file__).resolve()
    if len(here.parents) > 3:
        candidates.append(here.parents[3] / "build" / "clients" / "python" / "gen")
    for directory in candidates:
        if (directory / "meshadapt" / "v1" / "meshadapt_pb2.py").is_file():
            sys.path.insert(0, str(directory))
            from meshadapt.v1 import meshadapt_pb2, meshadapt_pb2_grpc

            return meshadapt_pb2, meshadapt_pb2_grpc
    raise ImportError(
        "meshadapt_client: the generated meshadapt.v1 stubs were not found (looked in "
        + ", ".join(str(c) for c in candidates)
        + "); build them with `cmake --build build --target python_client_stubs` or set MESHADAPT_PYTHON_STUBS"
    )


pb2, pb2_grpc = _load()
