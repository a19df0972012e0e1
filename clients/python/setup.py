# SPDX-License-Identifier: Apache-2.0
"""Build step of meshadapt_client (metadata in pyproject.toml): protoc with grpc_python_plugin writes the
meshadapt.v1 stubs from ../../proto into the built package's _gen/, where meshadapt_client/_stubs.py looks
first. Without protoc (or the .proto) the package still installs and finds stubs as _stubs.py describes."""

import os
import shutil
import subprocess
from pathlib import Path

from setuptools import setup
from setuptools.command.build_py import build_py

HERE = Path(__file__).resolve().parent
PROTO_ROOT = Path(os.environ.get("MESHADAPT_PROTO_DIR", HERE.parents[1] / "proto"))
PROTO = PROTO_ROOT / "meshadapt" / "v1" / "meshadapt.proto"


class BuildWithStubs(build_py):
    def run(self):
        super().run()
        protoc, plugin = shutil.which("protoc"), shutil.which("grpc_python_plugin")
        if not (protoc and plugin and PROTO.is_file()):
            self.announce("meshadapt_client: protoc, grpc_python_plugin or the .proto missing: no bundled stubs", 3)
            return
        out = Path(self.build_lib) / "meshadapt_client" / "_gen"
        out.mkdir(parents=True, exist_ok=True)
        subprocess.run(
            [protoc, f"--proto_path={PROTO_ROOT}", f"--python_out={out}", f"--grpc_python_out={out}",
             f"--plugin=protoc-gen-grpc_python={plugin}", str(PROTO)],
            check=True,
        )


setup(cmdclass={"build_py": BuildWithStubs})
