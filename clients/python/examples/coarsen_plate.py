#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
"""Coarsens the bundled plate on a meshadapt-server and writes the result with meshio.

  PYTHONPATH=clients/python /usr/bin/python3 clients/python/examples/coarsen_plate.py --server 127.0.0.1:50051
"""

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[3]
sys.path.insert(0, str(ROOT / "clients" / "python"))

import meshadapt_client as ma  # noqa: E402


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--server", default=ma.client.default_server(), help="HOST:PORT (default %(default)s)")
    parser.add_argument("--in", dest="path", default=str(ROOT / "deploy" / "examples" / "plate_with_hole.msh"))
    parser.add_argument("--out", default=str(ROOT / "build" / "examples" / "plate_with_hole_coarse_py.vtu"))
    parser.add_argument("--box", default="2.6,0.1,3.9,1.9", help="X0,Y0,X1,Y1 (default %(default)s)")
    parser.add_argument("--levels", type=int, default=2)
    args = parser.parse_args()

    box = [float(v) for v in args.box.split(",")]
    try:
        mesh, result = ma.coarsen_mesh(args.path, box=box, levels=args.levels, server=args.server, timeout=60)
    except ma.MeshAdaptError as e:
        print(f"coarsen_plate: {e}", file=sys.stderr)
        return 1
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    mesh.write(args.out)
    d = result.diagnostics
    for note in d["notes"]:
        print(f"note: {note}")
    print(
        f"{args.path} -> {args.out}: cells {d['input_cells']} -> {d['output_cells']}, region cells "
        f"{d['region_cells_before']} -> {d['region_cells_after']}, min scaled Jacobian "
        f"{d['min_scaled_jacobian_after']:.4f}, sha256 {result.sha256[:16]}..."
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
