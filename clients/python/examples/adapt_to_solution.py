#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
"""Adapts the bundled plate to a solution: a per-node target size from a gradient estimate, sent through a
meshadapt-server (node_sizes=, CoarsenHeader.size_field.node_values), then the size-fit report.

  PYTHONPATH=clients/python /usr/bin/python3 clients/python/examples/adapt_to_solution.py --server 127.0.0.1:50051

The solution is sampled on the nodes: by default the hoop-stress concentration around the plate's hole
(Kirsch: sigma / sigma_inf = 1 + (a/r)^2 / 2 + 3 (a/r)^4 / 2 ... with cos 2 theta terms), which varies fast
near the hole and slowly far from it. The estimate, per node:

  grad u     least-squares gradient of u over each cell's nodes, averaged over the node's cells
  h          the mean size (sqrt(area)) of the node's cells
  h_target = h * clamp(tol / (|grad u| h), 1 / 2, max_ratio)

so that |grad u| h_target, the change of u across a target-size cell, is about tol. The server coarsens
where h_target is at least about sqrt(2) h (it only coarsens: a target below h leaves the cell as it is),
with the gradation (--hgrad) keeping neighbouring targets within a factor 2.
"""

import argparse
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[3]
sys.path.insert(0, str(ROOT / "clients" / "python"))

import meshio  # noqa: E402

import meshadapt_client as ma  # noqa: E402

BINS = ("<0.25", "0.25-0.5", "0.5-0.7", "0.7-1.4", "1.4-2", "2-4", ">4")


def kirsch(coords, centre=(2.0, 1.0), a=0.5):
    """Hoop stress / far-field stress around a hole of radius a in a plate pulled along x."""
    dx, dy = coords[:, 0] - centre[0], coords[:, 1] - centre[1]
    r = np.maximum(np.hypot(dx, dy), a)
    theta = np.arctan2(dy, dx)
    q = (a / r) ** 2
    return 0.5 * (1 + q) - 0.5 * (1 + 3 * q * q) * np.cos(2 * theta)


def node_sizes_from_solution(cells, coords, u, tol, max_ratio):
    """Per-node target sizes from a gradient estimate of the nodal field u (see the module's text)."""
    xy = coords[cells][:, :, :2]  # (ncells, 4, 2)
    uc = u[cells]
    # Least squares u ~ u0 + g . (x - xc) over each cell's 4 nodes.
    d = xy - xy.mean(axis=1, keepdims=True)
    du = uc - uc.mean(axis=1, keepdims=True)
    a = np.einsum("cki,ckj->cij", d, d)
    b = np.einsum("cki,ck->ci", d, du)
    grad = np.linalg.solve(a, b[:, :, None])[:, :, 0]  # (ncells, 2)
    x, y = xy[:, :, 0], xy[:, :, 1]
    area = 0.5 * np.abs(np.sum(x * np.roll(y, -1, axis=1) - np.roll(x, -1, axis=1) * y, axis=1))
    size = np.sqrt(area)
    # Averaged onto the nodes over their cells.
    n = coords.shape[0]
    count = np.bincount(cells.ravel(), minlength=n).astype(np.float64)
    node_grad = np.stack([np.bincount(cells.ravel(), np.repeat(grad[:, k], 4), minlength=n) for k in (0, 1)], axis=1)
    node_grad /= count[:, None]
    h = np.bincount(cells.ravel(), np.repeat(size, 4), minlength=n) / count
    g = np.maximum(np.hypot(node_grad[:, 0], node_grad[:, 1]), 1e-12)
    return h * np.clip(tol / (g * h), 0.5, max_ratio)


def print_size_fit(fit):
    """The size-fit report as `meshadapt coarsen` prints it."""
    print(f"size fit: achieved / target size; asked: from the {fit.get('asked_input_cells', 0)} input cells whose "
          "target is >= 1.41 x their size")
    print(f"  {'':12}" + "".join(f" {b:>8}" for b in BINS) + f" {'0.7-1.4':>9} {'within 2x':>9}")
    for name, key in (("cells", "cell_fit"), ("edges", "edge_fit"), ("asked cells", "asked_cell_fit"),
                      ("asked edges", "asked_edge_fit")):
        c = fit.get(key, {})
        hist = list(c.get("histogram", [])) + [0] * (len(BINS) - len(c.get("histogram", [])))
        print(f"  {name:12}" + "".join(f" {int(v):8d}" for v in hist)
              + f" {100 * c.get('within_07_14', 0):8.1f}% {100 * c.get('within_factor_2', 0):8.1f}%")
    g = fit.get("gradation", {})
    print(f"  gradation: hgrad {g.get('hgrad', 0):g}, {int(g.get('cells_lowered', 0))} cells' targets lowered, "
          f"largest neighbour ratio of the field x{g.get('max_ratio', 1):.3g}")


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--server", default=ma.client.default_server(), help="HOST:PORT (default %(default)s)")
    parser.add_argument("--in", dest="path", default=str(ROOT / "deploy" / "examples" / "plate_with_hole.msh"))
    parser.add_argument("--out", default="", help="write the adapted mesh (with u and target_size) here")
    parser.add_argument("--tol", type=float, default=0.05, help="change of u allowed across a cell (default %(default)s)")
    parser.add_argument("--max-ratio", type=float, default=4.0, help="largest target / current size (default %(default)s)")
    parser.add_argument("--hgrad", type=float, default=None, help="gradation (default the server's, 2; 0: off)")
    parser.add_argument("--levels", type=int, default=8)
    args = parser.parse_args()

    mesh = meshio.read(args.path)
    cells, coords, blocks, _ = ma.from_meshio(mesh)
    u = kirsch(coords)
    target = node_sizes_from_solution(cells, coords, u, args.tol, args.max_ratio)
    try:
        result = ma.coarsen(cells, coords, block_ids=blocks, node_sizes=target, hgrad=args.hgrad, levels=args.levels,
                            point_data={"u": u, "target_size": target}, server=args.server, timeout=120)
    except ma.MeshAdaptError as e:
        print(f"adapt_to_solution: {e}", file=sys.stderr)
        return 1
    d = result.diagnostics
    for note in d.get("notes", []):
        print(f"note: {note}")
    print(f"{args.path}: cells {d['input_cells']} -> {d['output_cells']} in {d.get('levels_run', 0)} levels, "
          f"target {target.min():.3g} .. {target.max():.3g}, min scaled Jacobian {d['min_scaled_jacobian_after']:.4f}")
    print_size_fit(d["size_fit"])
    if args.out:
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        meshio.Mesh(result.coords, [("quad", result.cells)], point_data=result.point_data).write(args.out)
        print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
