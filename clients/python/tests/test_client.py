# SPDX-License-Identifier: Apache-2.0
"""meshadapt_client against a real meshadapt-server on 127.0.0.1:0.

Run by ctest (python_client_tests) with MESHADAPT_SERVER_BIN, MESHADAPT_CLI and MESHADAPT_PYTHON_STUBS set:
  /usr/bin/python3 -m unittest discover -s clients/python/tests -v
"""

import hashlib
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import unittest
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[3]
sys.path.insert(0, str(ROOT / "clients" / "python"))

import grpc  # noqa: E402
import meshio  # noqa: E402

import meshadapt_client as ma  # noqa: E402
from meshadapt_client import client as ma_client  # noqa: E402

SERVER_BIN = os.environ.get("MESHADAPT_SERVER_BIN", str(ROOT / "build" / "bin" / "meshadapt-server"))
CLI = os.environ.get("MESHADAPT_CLI", str(ROOT / "build" / "bin" / "meshadapt"))
PLATE = ROOT / "deploy" / "examples" / "plate_with_hole.msh"
# The quick start's region: the right half of the plate, two levels.
BOX = (2.6, 0.1, 3.9, 1.9)
LEVELS = 2
# examples/adapt_to_solution.py with its defaults on the plate: the shares within a factor of 2 measured
# (percent of the output cells / edges), asserted less 5 points.
CELLS_WITHIN_2X = 89.8
EDGES_WITHIN_2X = 86.4


def grid(nx, ny):
    """An nx x ny grid of unit quads, counter-clockwise; coords (n, 2)."""
    xs, ys = np.meshgrid(np.arange(nx + 1, dtype=np.float64), np.arange(ny + 1, dtype=np.float64))
    coords = np.stack([xs.ravel(), ys.ravel()], axis=1)
    i, j = np.meshgrid(np.arange(nx), np.arange(ny))
    v0 = (j * (nx + 1) + i).ravel()
    cells = np.stack([v0, v0 + 1, v0 + nx + 2, v0 + nx + 1], axis=1)
    return cells, coords


def quads_of(mesh):
    """Connectivity and block ids of a meshio mesh's quads, in file order."""
    tags = mesh.cell_data.get("block_id") or mesh.cell_data["gmsh:physical"]
    quads = [(b.data, t) for b, t in zip(mesh.cells, tags) if b.type == "quad"]
    return np.concatenate([q for q, _ in quads]), np.concatenate([t for _, t in quads])


class ServerTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory(prefix="meshadapt_py_")
        port_file = Path(cls.tmp.name) / "port"
        cls.log = open(Path(cls.tmp.name) / "server.log", "wb")
        cls.server = subprocess.Popen(
            [SERVER_BIN, "--listen", "127.0.0.1:0", "--port-file", str(port_file), "--workers", "2"],
            stdout=cls.log,
            stderr=subprocess.STDOUT,
        )
        deadline = time.monotonic() + 15
        port = 0
        while time.monotonic() < deadline and port == 0:
            if cls.server.poll() is not None:
                raise RuntimeError(f"meshadapt-server exited with {cls.server.returncode}")
            text = port_file.read_text().strip() if port_file.exists() else ""
            port = int(text) if text.isdigit() else 0
            time.sleep(0.05)
        if port == 0:
            cls.server.kill()
            raise RuntimeError("meshadapt-server did not write its port")
        cls.address = f"127.0.0.1:{port}"

    @classmethod
    def tearDownClass(cls):
        cls.server.send_signal(signal.SIGTERM)
        code = cls.server.wait(timeout=30)
        cls.log.close()
        cls.tmp.cleanup()
        assert code == 0, f"meshadapt-server exited with {code} after SIGTERM"

    def path(self, name):
        return str(Path(self.tmp.name) / name)


class CppParityTest(ServerTest):
    """The bundled example coarsened here and by the C++ client gives the same mesh, byte for byte."""

    def test_plate_matches_cpp_client(self):
        cpp_out, report = self.path("cpp.vtu"), self.path("cpp.json")
        box = ",".join(str(v) for v in BOX)
        subprocess.run(
            [CLI, "coarsen", str(PLATE), cpp_out, "--box", box, "--levels", str(LEVELS), "--server", self.address,
             "--report", report],
            check=True,
            capture_output=True,
        )
        mesh, result = ma.coarsen_mesh(str(PLATE), box=BOX, levels=LEVELS, server=self.address)

        # The C++ client's output, read back with meshio (raw appended binary .vtu: values stored exactly).
        cpp = meshio.read(cpp_out)
        cpp_cells, cpp_blocks = quads_of(cpp)
        self.assertEqual(cpp.points.dtype, np.float64)
        self.assertEqual(result.coords.tobytes(), np.ascontiguousarray(cpp.points, dtype="<f8").tobytes())
        self.assertEqual(result.cells.astype("<u4").tobytes(), cpp_cells.astype("<u4").tobytes())
        self.assertEqual(result.block_ids.astype("<i4").tobytes(), cpp_blocks.astype("<i4").tobytes())
        # The whole canonical mesh (the checksum's bytes) and so its SHA-256.
        cpp_bytes = ma.canonical_bytes(ma.QUAD4, cpp_cells, cpp.points, cpp_blocks)
        self.assertEqual(result.canonical_bytes(), cpp_bytes)
        self.assertEqual(result.sha256, hashlib.sha256(cpp_bytes).hexdigest())
        # The meshio bridge carries the boundary lines through old_nodes_to_new_nodes: each kept line is the
        # image of an input line, on two distinct output nodes, with that line's tag.
        source = meshio.read(str(PLATE))
        before = {tuple(map(int, line)): int(tag) for b, t in zip(source.cells, source.cell_data["gmsh:physical"])
                  if b.type == "line" for line, tag in zip(b.data, t)}
        images = {tuple(int(result.old_nodes_to_new_nodes[v]) for v in line): tag for line, tag in before.items()}
        after = [(tuple(map(int, line)), int(tag)) for b, t in zip(mesh.cells, mesh.cell_data["block_id"])
                 if b.type == "line" for line, tag in zip(b.data, t)]
        self.assertGreater(len(after), 0)
        for line, tag in after:
            self.assertEqual(images.get(line), tag)
            self.assertNotEqual(line[0], line[1])

        d = json.loads(Path(report).read_text())
        self.assertEqual(result.diagnostics["input_cells"], d["input"]["cells"])
        self.assertEqual(result.diagnostics["output_cells"], d["output"]["cells"])
        self.assertEqual(result.diagnostics["output_nodes"], d["output"]["nodes"])
        self.assertEqual(result.diagnostics["region_cells_before"], d["region"]["cells_before"])
        self.assertEqual(result.diagnostics["region_cells_after"], d["region"]["cells_after"])
        self.assertEqual(result.diagnostics["chords_extracted"], d["chords"]["extracted"])
        self.assertEqual(result.diagnostics["levels_run"], d["levels_run"])
        self.assertLess(result.cells.shape[0], 3532)
        self.assertEqual(result.cells.shape[0], result.summary["output_cells"])
        self.assertEqual(result.summary["output_sha256"], result.sha256)

    def test_small_chunks_same_result(self):
        cells, coords, blocks, _ = ma.from_meshio(meshio.read(str(PLATE)))
        with ma.Client(self.address, chunk_bytes=ma.MIN_CHUNK_BYTES) as small, ma.Client(self.address) as default:
            a = small.coarsen(cells, coords, block_ids=blocks, box=BOX, levels=LEVELS)
            b = default.coarsen(cells, coords, block_ids=blocks, box=BOX, levels=LEVELS)
        self.assertEqual(a.canonical_bytes(), b.canonical_bytes())
        # 3684 nodes and 3532 quads in <= 1 KiB messages: over a hundred of them each way.
        self.assertGreater(a.summary["bytes_received"], 100 * 700)
        self.assertGreater(a.summary["bytes_received"], b.summary["bytes_received"])  # more framing


class FunctionApiTest(ServerTest):
    def test_grid_box(self):
        cells, coords = grid(24, 24)
        events = []
        result = ma.coarsen(
            cells, coords, box=(6, 6, 18, 18), levels=1, server=self.address,
            on_progress=lambda stage, fraction: events.append((stage, fraction)),
        )
        self.assertLess(result.cells.shape[0], 24 * 24)
        self.assertEqual(result.cells.shape[1], 4)
        self.assertEqual(result.coords.shape, (result.diagnostics["output_nodes"], 3))
        self.assertEqual(result.diagnostics["inverted_cells_after"], 0)
        self.assertTrue(result.diagnostics["conforming_after"])
        self.assertGreater(result.diagnostics["min_scaled_jacobian_after"], 0)
        self.assertEqual(result.old_nodes_to_new_nodes.shape, (coords.shape[0],))
        self.assertEqual(result.new_cells_to_old_cells.shape, (result.cells.shape[0],))
        # A cell far from the box is kept as it was.
        self.assertIn(0, result.new_cells_to_old_cells)
        stages = [s for s, _ in events]
        self.assertEqual(stages[0], "uploading")  # ours, then the server's from queued on
        self.assertEqual(stages[stages.index("queued") - 1], "uploading")
        self.assertEqual(stages[-1], "sending")
        self.assertIn("coarsening", stages)

    def test_fields_are_transferred(self):
        # A linear point field stays exact at every output node, a two-component cell density keeps its
        # integral over the mesh, material ids follow the blocks, a constant stays constant.
        cells, coords = grid(24, 24)
        blocks = (coords[cells].mean(axis=1)[:, 0] >= 12).astype(np.int32) + 1
        linear = 1.0 + 2.0 * coords[:, 0] - 0.5 * coords[:, 1]
        centroid = coords[cells].mean(axis=1)
        density = np.stack([np.sin(0.3 * centroid[:, 0]) + 2.0, np.full(len(cells), 4.0)], axis=1)
        result = ma.coarsen(
            cells, coords, box=(4, 4, 20, 20), levels=2, block_ids=blocks, server=self.address,
            point_data={"T": linear, "one": np.ones(len(coords))},
            cell_data={"rho": density, "material": blocks}, categorical=["material"],
        )
        self.assertLess(result.cells.shape[0], 24 * 24)
        out_xy = result.coords[:, :2]
        np.testing.assert_allclose(result.point_data["T"], 1.0 + 2.0 * out_xy[:, 0] - 0.5 * out_xy[:, 1],
                                   rtol=0, atol=1e-9 * 50)
        self.assertTrue(np.all(result.point_data["one"] == 1.0))
        self.assertEqual(result.cell_data["rho"].shape, (result.cells.shape[0], 2))
        self.assertTrue(np.all(result.cell_data["rho"][:, 1] == 4.0))

        def area(cs, xy):
            p = xy[cs]
            x, y = p[..., 0], p[..., 1]
            return 0.5 * np.abs(np.sum(x * np.roll(y, -1, axis=1) - np.roll(x, -1, axis=1) * y, axis=1))

        before = np.sum(density[:, 0] * area(cells, coords))
        after = np.sum(result.cell_data["rho"][:, 0] * area(result.cells, out_xy))
        self.assertAlmostEqual(after / before, 1.0, delta=1e-12)
        np.testing.assert_array_equal(result.cell_data["material"], result.block_ids)
        report = result.field_transfers["rho"]
        self.assertAlmostEqual(report["integral_after"] / report["integral_before"], 1.0, delta=1e-12)
        # Through meshio: point_data and cell_data go and come back, integer cell data by majority.
        mesh = meshio.Mesh(np.hstack([coords, np.zeros((len(coords), 1))]), [("quad", cells)],
                           point_data={"T": linear}, cell_data={"rho": [density[:, 0]], "mat": [blocks]})
        out, res = ma.coarsen_mesh(mesh, box=(4, 4, 20, 20), levels=2, server=self.address)
        self.assertEqual(out.point_data["T"].shape, (len(out.points),))
        np.testing.assert_allclose(out.point_data["T"], 1.0 + 2.0 * out.points[:, 0] - 0.5 * out.points[:, 1],
                                   rtol=0, atol=1e-9 * 50)
        self.assertEqual(out.cell_data["mat"][0].dtype, blocks.dtype)
        self.assertEqual(len(out.cell_data["rho"][0]), len(res.cells))
        with self.assertRaisesRegex(ValueError, "field 'T': shape"):
            ma.coarsen(cells, coords, box=(4, 4, 20, 20), server=self.address, point_data={"T": linear[:-1]})

    def test_curved_boundary_options(self):
        # A polar grid (8 x 64, radii 1 and 2): a box through the wall coarsens, the output boundary stays
        # within hausd of the input's, and a feature angle out of range is refused naming the field.
        nr, nt = 8, 64
        i, j = np.meshgrid(np.arange(nr + 1), np.arange(nt), indexing="ij")
        r, t = 1 + i.ravel() / nr, 2 * np.pi * j.ravel() / nt
        coords = np.stack([r * np.cos(t), r * np.sin(t)], axis=1)
        node = lambda a, b: a * nt + b % nt
        cells = np.array([[node(a, b), node(a + 1, b), node(a + 1, b + 1), node(a, b + 1)]
                          for a in range(nr) for b in range(nt)])
        result = ma.coarsen(cells, coords, box=(0.3, -0.8, 2.2, 0.8), feature_angle_deg=30, hausd=0.05,
                            server=self.address)
        self.assertLess(result.cells.shape[0], cells.shape[0])
        boundary = result.diagnostics["boundary"]
        self.assertGreater(boundary["smooth_parts"], 0)
        self.assertLessEqual(boundary["max_deviation"], 0.05)
        with self.assertRaises(ma.MeshAdaptError) as bad:
            ma.coarsen(cells, coords, box=(0.3, -0.8, 2.2, 0.8), feature_angle_deg=200, server=self.address)
        self.assertEqual(bad.exception.code, grpc.StatusCode.INVALID_ARGUMENT)
        self.assertIn("feature_angle_deg", bad.exception.message)

    def test_dry_run_returns_the_mesh(self):
        cells, coords = grid(4, 3)
        result = ma.coarsen(cells, coords, dry_run=True, server=self.address)
        self.assertTrue(result.summary["unchanged"])
        self.assertTrue(result.summary["dry_run"])
        self.assertTrue(np.array_equal(result.cells, cells))
        self.assertTrue(np.array_equal(result.coords[:, :2], coords))

    def test_hex_dry_run(self):
        n = 3
        idx = lambda i, j, k: (k * (n + 1) + j) * (n + 1) + i  # noqa: E731
        coords = np.array([(i, j, k) for k in range(n + 1) for j in range(n + 1) for i in range(n + 1)], dtype=float)
        cells = np.array([[idx(i, j, k), idx(i + 1, j, k), idx(i + 1, j + 1, k), idx(i, j + 1, k),
                           idx(i, j, k + 1), idx(i + 1, j, k + 1), idx(i + 1, j + 1, k + 1), idx(i, j + 1, k + 1)]
                          for k in range(n) for j in range(n) for i in range(n)])
        result = ma.coarsen(cells, coords, block_ids=np.arange(27) % 2, dry_run=True, server=self.address)
        self.assertEqual(result.cell_type, ma.HEX8)
        self.assertEqual(result.canonical_bytes(), ma.canonical_bytes(ma.HEX8, cells, coords, np.arange(27) % 2))

    def test_server_info(self):
        info = ma.server_info(self.address)
        self.assertEqual(info["api"], "meshadapt.v1")
        self.assertEqual(info["supported_cell_types"], ["CELL_TYPE_QUAD4", "CELL_TYPE_HEX8"])
        self.assertEqual(info["workers"], 2)
        self.assertEqual(info["max_levels"], 64)

    def test_server_errors_keep_their_code(self):
        cells, coords = grid(4, 4)
        with self.assertRaises(ma.MeshAdaptError) as empty:
            ma.coarsen(cells, coords, box=(100, 100, 101, 101), server=self.address)
        self.assertEqual(empty.exception.code, grpc.StatusCode.INVALID_ARGUMENT)
        bad = cells.copy()
        bad[3, 2] = 999
        with self.assertRaises(ma.MeshAdaptError) as out_of_range:
            ma.coarsen(bad, coords, box=(0, 0, 4, 4), server=self.address)
        self.assertEqual(out_of_range.exception.code, grpc.StatusCode.INVALID_ARGUMENT)
        self.assertIn("999", out_of_range.exception.message)
        with self.assertRaises(ValueError):
            ma.coarsen(cells, coords, server=self.address)  # no region

    def test_unreachable_server(self):
        cells, coords = grid(2, 2)
        with self.assertRaises(ma.MeshAdaptError) as e:
            ma.coarsen(cells, coords, box=(0, 0, 2, 2), server="127.0.0.1:1", timeout=5)
        self.assertEqual(e.exception.code, grpc.StatusCode.UNAVAILABLE)

    def test_example_script(self):
        out = self.path("example.vtu")
        run = subprocess.run(
            [sys.executable, str(ROOT / "clients" / "python" / "examples" / "coarsen_plate.py"), "--server",
             self.address, "--out", out],
            check=True,
            capture_output=True,
            text=True,
        )
        self.assertIn("cells 3532 ->", run.stdout)
        self.assertEqual(meshio.read(out).points.shape[1], 3)


def left_and_bottom(nx, ny):
    """Sets of grid(nx, ny): side set 7 "bottom" (facet 0 of the bottom row), node set 3 "left" (x = 0)."""
    return {
        "side_sets": [{"id": 7, "name": "bottom", "cells": np.arange(nx), "local_facets": np.zeros(nx, np.uint32)}],
        "node_sets": [{"id": 3, "name": "left", "nodes": np.arange(ny + 1) * (nx + 1)}],
        "block_names": {0: "plate"},
    }


class SizeFieldAndSetsTest(ServerTest):
    """Size fields and boundary sets through the service, checked against the C++ client and the mesh."""

    def test_size_ball_matches_cpp_client(self):
        cpp_out = self.path("ball.vtu")
        ball = (3.2, 1.0, 0.6, 0.12, 0.5, 0.4)  # CX, CY, R, VIN, VOUT, THICKNESS
        subprocess.run(
            [CLI, "coarsen", str(PLATE), cpp_out, "--size-ball", ",".join(map(str, ball)), "--levels", "3",
             "--server", self.address],
            check=True,
            capture_output=True,
        )
        cells, coords, blocks, _ = ma.from_meshio(meshio.read(str(PLATE)))
        field = {"ball": {"center": ball[:2], "radius": ball[2], "v_in": ball[3], "v_out": ball[4],
                          "thickness": ball[5]}}
        r = ma.coarsen(cells, coords, block_ids=blocks, size_field=field, levels=3, server=self.address)
        cpp = meshio.read(cpp_out)
        cpp_cells, cpp_blocks = quads_of(cpp)
        self.assertLess(r.cells.shape[0], cells.shape[0])
        self.assertEqual(r.canonical_bytes(), ma.canonical_bytes(ma.QUAD4, cpp_cells, cpp.points, cpp_blocks))
        self.assertIn("size_fit", r.diagnostics)

    def test_node_and_cell_sizes(self):
        cells, coords = grid(16, 16)
        # Targets of 4 unit cells on the right half only: the left half stays as it is.
        target = np.where(coords[:, 0] > 8, 4.0, 1.0)
        r = ma.coarsen(cells, coords, node_sizes=target, levels=2, server=self.address)
        self.assertLess(r.cells.shape[0], 256)
        kept = r.new_cells_to_old_cells[r.coords[r.cells].mean(axis=1)[:, 0] < 6]
        self.assertTrue(np.all(coords[cells[kept]].mean(axis=1)[:, 0] < 6))  # left cells are input cells
        same = ma.coarsen(cells, coords, cell_sizes=np.where(coords[cells].mean(axis=1)[:, 0] > 8, 4.0, 1.0),
                          levels=2, server=self.address)
        self.assertLess(same.cells.shape[0], 256)
        with self.assertRaisesRegex(ValueError, "node_sizes: 3 values for 289 nodes"):
            ma.coarsen(cells, coords, node_sizes=[1, 2, 3], server=self.address)
        with self.assertRaisesRegex(ValueError, "replaces the region"):
            ma.coarsen(cells, coords, node_sizes=target, box=(0, 0, 4, 4), server=self.address)
        bad = target.copy()
        bad[5] = -1
        with self.assertRaises(ma.MeshAdaptError) as e:
            ma.coarsen(cells, coords, node_sizes=bad, server=self.address)
        self.assertEqual(e.exception.code, grpc.StatusCode.INVALID_ARGUMENT)
        self.assertIn("target_sizes[5]", e.exception.message)

    def test_hgrad_and_the_size_fit_report(self):
        cells, coords = grid(16, 16)
        # A jump x16 at x = 8: graded to 2, 4, 8 over the next three columns (16 cells each).
        target = np.where(coords[cells].mean(axis=1)[:, 0] > 8, 16.0, 1.0)
        r = ma.coarsen(cells, coords, cell_sizes=target, levels=3, server=self.address)
        fit = r.diagnostics["size_fit"]
        self.assertEqual(fit["gradation"]["hgrad"], 2)
        self.assertEqual(fit["gradation"]["cells_lowered"], 48)
        self.assertEqual(fit["gradation"]["max_ratio"], 16)
        self.assertEqual((fit["gradation"]["max_ratio_small_cell"], fit["gradation"]["max_ratio_large_cell"]), (7, 8))
        for key in ("cell_fit", "edge_fit", "asked_cell_fit", "asked_edge_fit"):
            self.assertEqual(len(fit[key]["histogram"]), 7, key)
            self.assertEqual(sum(fit[key]["histogram"]), fit[key]["count"], key)
        self.assertEqual(fit["cell_fit"]["count"], r.cells.shape[0])
        self.assertTrue(any("x16 between cells 7 and 8; limited to 2" in n for n in r.diagnostics["notes"]))
        off = ma.coarsen(cells, coords, cell_sizes=target, levels=3, hgrad=0, server=self.address)
        self.assertEqual(off.diagnostics["size_fit"]["gradation"]["hgrad"], 0)
        self.assertEqual(off.diagnostics["size_fit"]["gradation"]["cells_lowered"], 0)
        with self.assertRaisesRegex(ValueError, "hgrad= goes with a size field"):
            ma.coarsen(cells, coords, box=(0, 0, 4, 4), hgrad=2, server=self.address)
        with self.assertRaises(ma.MeshAdaptError) as e:
            ma.coarsen(cells, coords, cell_sizes=target, hgrad=1, server=self.address)
        self.assertEqual(e.exception.code, grpc.StatusCode.INVALID_ARGUMENT)
        self.assertIn("header.size_field.hgrad", e.exception.message)

    def test_adapt_to_solution_example(self):
        out = self.path("adapted.vtu")
        run = subprocess.run(
            [sys.executable, str(ROOT / "clients" / "python" / "examples" / "adapt_to_solution.py"), "--server",
             self.address, "--out", out],
            check=True,
            capture_output=True,
            text=True,
        )
        self.assertIn("cells 3532 ->", run.stdout)
        self.assertIn("size fit: achieved / target size", run.stdout)
        rows = {line.split("  ")[1].strip(): line for line in run.stdout.splitlines() if line.startswith("  ")
                and line.split("  ")[1].strip() in ("cells", "edges")}
        within_2x = {name: float(line.split()[-1].rstrip("%")) for name, line in rows.items()}
        self.assertGreaterEqual(within_2x["cells"], CELLS_WITHIN_2X - 5, run.stdout)
        self.assertGreaterEqual(within_2x["edges"], EDGES_WITHIN_2X - 5, run.stdout)
        adapted = meshio.read(out)
        self.assertLess(len(adapted.cells[0].data), 3532)
        self.assertIn("u", adapted.point_data)

    def test_sets_travel_and_stay_on_the_boundary(self):
        cells, coords = grid(12, 12)
        r = ma.coarsen(cells, coords, box=(0, 0, 8, 8), levels=1, sets=left_and_bottom(12, 12),
                       server=self.address)
        self.assertLess(r.cells.shape[0], 144)
        self.assertEqual(r.sets["block_names"], {0: "plate"})
        (side,) = r.sets["side_sets"]
        self.assertEqual((side["id"], side["name"]), (7, "bottom"))
        self.assertGreater(len(side["cells"]), 0)
        self.assertLess(len(side["cells"]), 12)  # the coarsened part has fewer, longer facets
        for c, f in zip(side["cells"], side["local_facets"]):
            a, b = r.cells[c][f], r.cells[c][(f + 1) % 4]
            self.assertEqual((r.coords[a][1], r.coords[b][1]), (0.0, 0.0))
        (nodes,) = r.sets["node_sets"]
        self.assertEqual((nodes["id"], nodes["name"]), (3, "left"))
        self.assertGreater(len(nodes["nodes"]), 0)
        self.assertTrue(np.all(r.coords[nodes["nodes"]][:, 0] == 0))
        # The same facets coarsened to a threshold on the side set: fine next to it, coarse away from it.
        t = ma.coarsen(cells, coords, sets=left_and_bottom(12, 12), levels=2, server=self.address,
                       size_field={"threshold": {"dist_min": 1, "dist_max": 6, "size_min": 1, "size_max": 4,
                                                 "side_set_id": 7}})
        self.assertLess(t.cells.shape[0], 144)
        self.assertEqual(len(t.sets["side_sets"]), 1)
        bad_sets = {"side_sets": [{"id": 1, "cells": [0], "local_facets": [9]}]}
        with self.assertRaises(ma.MeshAdaptError) as e:
            ma.coarsen(cells, coords, box=(0, 0, 8, 8), sets=bad_sets, server=self.address)
        self.assertEqual(e.exception.code, grpc.StatusCode.INVALID_ARGUMENT)

    def test_meshio_point_sets_round_trip(self):
        cells, coords = grid(12, 12)
        left = np.flatnonzero(coords[:, 0] == 0)
        mesh = meshio.Mesh(np.hstack([coords, np.zeros((len(coords), 1))]), [("quad", cells)],
                           point_sets={"left": left})
        out, result = ma.coarsen_mesh(mesh, box=(0, 0, 8, 8), server=self.address)
        self.assertEqual(result.sets["node_sets"][0]["name"], "left")
        self.assertGreater(len(out.point_sets["left"]), 0)
        self.assertTrue(np.all(out.points[out.point_sets["left"]][:, 0] == 0))


class ProgressTest(ServerTest):
    """Progress by work done: each stage's fractions never decrease; uploading and sending reach 1 as the
    last chunk goes out / comes in; coarsening reaches 1 only in its last event, once the core is done."""

    def test_progress_is_monotone_and_ends_at_the_end(self):
        cells, coords = grid(120, 120)
        events = []
        with ma.Client(self.address, chunk_bytes=16 << 10) as client:
            r = client.coarsen(cells, coords, box=(10, 10, 110, 110), levels=3,
                               on_progress=lambda stage, f: events.append((stage, f)))
        self.assertLess(r.cells.shape[0], 14400)
        stages = [s for s, _ in events]
        order = ["uploading", "queued", "validating", "coarsening", "sending"]
        self.assertEqual(sorted(set(stages), key=order.index), [s for s in order if s in stages])
        self.assertEqual([s for i, s in enumerate(stages) if i == 0 or stages[i - 1] != s],
                         [s for s in order if s in stages])  # each stage one run, in pipeline order
        for stage in ("uploading", "coarsening", "sending"):
            values = [f for s, f in events if s == stage]
            self.assertEqual(values, sorted(values), stage)
            self.assertEqual(values[-1], 1.0, stage)
            self.assertTrue(all(f < 1.0 for f in values[:-1]), f"{stage} reached 1 before its end: {values}")
        # 120x120 in 16 KiB chunks: dozens each way, so the bars move.
        self.assertGreater(len([f for s, f in events if s == "uploading" and 0 < f < 1]), 10)
        self.assertGreater(len([f for s, f in events if s == "sending" and 0 < f < 1]), 5)
        coarsening = [f for s, f in events if s == "coarsening"]
        self.assertGreater(len([f for f in coarsening if 0 < f < 1]), 0, coarsening)


def make_certificates(directory):
    """CA, server certificate (localhost, 127.0.0.1) and client certificate, EC P-256, one day."""
    key = "-newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes"
    script = (
        f"openssl req -x509 {key} -keyout ca.key -out ca.pem -days 1 -subj /CN=meshadapt-test-ca"
        f" && openssl req {key} -keyout server.key -out server.csr -subj /CN=localhost"
        " && printf 'subjectAltName=DNS:localhost,IP:127.0.0.1\\n' > san.ext"
        " && openssl x509 -req -in server.csr -CA ca.pem -CAkey ca.key -CAcreateserial -out server.pem -days 1"
        f" -extfile san.ext && openssl req {key} -keyout client.key -out client.csr -subj /CN=client"
        " && openssl x509 -req -in client.csr -CA ca.pem -CAkey ca.key -CAcreateserial -out client.pem -days 1"
    )
    subprocess.run(script, shell=True, cwd=directory, check=True, capture_output=True)


@unittest.skipIf(subprocess.run("openssl version", shell=True, capture_output=True).returncode != 0, "no openssl")
class TlsTest(unittest.TestCase):
    """Mutual TLS against a server that requires client certificates; bad TLS files refused by name."""

    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory(prefix="meshadapt_py_tls_")
        d = Path(cls.tmp.name)
        make_certificates(d)
        cls.ca, cls.cert, cls.key = str(d / "ca.pem"), str(d / "client.pem"), str(d / "client.key")
        port_file = d / "port"
        cls.log = open(d / "server.log", "wb")
        cls.server = subprocess.Popen(
            [SERVER_BIN, "--listen", "127.0.0.1:0", "--port-file", str(port_file), "--workers", "1",
             "--tls-cert", str(d / "server.pem"), "--tls-key", str(d / "server.key"), "--tls-client-ca", cls.ca],
            stdout=cls.log, stderr=subprocess.STDOUT)
        deadline = time.monotonic() + 15
        while time.monotonic() < deadline and not (port_file.exists() and port_file.read_text().strip().isdigit()):
            time.sleep(0.05)
        cls.address = f"localhost:{port_file.read_text().strip()}"

    @classmethod
    def tearDownClass(cls):
        cls.server.send_signal(signal.SIGTERM)
        cls.server.wait(timeout=30)
        cls.log.close()
        cls.tmp.cleanup()

    def test_mutual_tls(self):
        cells, coords = grid(8, 8)
        r = ma.coarsen(cells, coords, box=(2, 2, 6, 6), server=self.address, tls_ca=self.ca, tls_cert=self.cert,
                       tls_key=self.key, timeout=20)
        self.assertLess(r.cells.shape[0], 64)
        self.assertIn("version", ma.server_info(self.address, tls_ca=self.ca, tls_cert=self.cert, tls_key=self.key))
        # The server requires a client certificate; plaintext is refused too.
        for kwargs in ({"tls_ca": self.ca}, {}):
            with self.assertRaises(ma.MeshAdaptError) as e:
                ma.server_info(self.address, timeout=5, **kwargs)
            self.assertEqual(e.exception.code, grpc.StatusCode.UNAVAILABLE)

    def test_bad_tls_files_are_refused_by_name(self):
        d = Path(self.tmp.name)
        (d / "empty.pem").write_bytes(b"")
        (d / "junk.pem").write_bytes(b"not a certificate\n")
        cases = [
            ({"tls_ca": str(d / "empty.pem")}, f"TLS CA: {d / 'empty.pem'} is empty"),
            ({"tls_ca": str(d)}, f"TLS CA: {d} is a directory"),
            ({"tls_ca": str(d / "junk.pem")}, f"TLS CA: {d / 'junk.pem'} holds no PEM block"),
            ({"tls_ca": str(d / "missing.pem")}, f"TLS CA: cannot read {d / 'missing.pem'}"),
            ({"tls_ca": self.ca, "tls_cert": self.cert}, "TLS client key: no file given"),
            ({"tls_cert": self.cert, "tls_key": self.key}, "needs the server's CA"),
        ]
        for kwargs, message in cases:
            with self.assertRaises(ValueError) as e:
                ma.Client(self.address, **kwargs)
            self.assertIn(message, str(e.exception))


class InstallTest(unittest.TestCase):
    """`pip install --no-deps --no-build-isolation` with the system Python, offline, into a --target: the
    installed package brings its own stubs (setup.py runs protoc) and imports without the build tree."""

    def test_pip_install_and_import(self):
        with tempfile.TemporaryDirectory(prefix="meshadapt_py_pip_") as tmp:
            source = Path(tmp) / "src"
            shutil.copytree(ROOT / "clients" / "python", source,
                            ignore=shutil.ignore_patterns("build", "*.egg-info", "__pycache__", "tests", "_gen"))
            env = {k: v for k, v in os.environ.items() if k not in ("MESHADAPT_PYTHON_STUBS", "PYTHONPATH")}
            env["MESHADAPT_PROTO_DIR"] = str(ROOT / "proto")
            env["PIP_NO_INDEX"] = "1"  # nothing from PyPI
            subprocess.run(
                [sys.executable, "-m", "pip", "install", "--no-deps", "--no-build-isolation", "--no-index",
                 "--disable-pip-version-check", "--target", str(Path(tmp) / "site"), str(source)],
                check=True, capture_output=True, env=env)
            env["PYTHONPATH"] = str(Path(tmp) / "site")
            code = ("import meshadapt_client as ma, meshadapt_client._stubs as s; import numpy as np;"
                    "print(ma.__file__); print(s.pb2.__file__); print(ma.__version__)")
            out = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True,
                                 env=env, cwd=tmp).stdout.split()
            self.assertEqual(out[0], str(Path(tmp) / "site" / "meshadapt_client" / "__init__.py"))
            self.assertTrue(out[1].startswith(str(Path(tmp) / "site" / "meshadapt_client" / "_gen")), out[1])
            self.assertEqual(out[2], "0.1.0")


class ChunkerTest(unittest.TestCase):
    """The request chunks follow mesh_wire.cc's MeshChunker: each message within the limit, filled greedily,
    arrays in order with the right offsets."""

    def chunks(self, cells, coords, blocks, limit):
        chunker = ma_client._Chunker(cells, coords, blocks, limit)
        out = []
        while not chunker.finished():
            out.append(chunker.next())
        return out

    def check(self, cells, coords, blocks, limit):
        chunks = self.chunks(cells.astype(np.uint32), coords, blocks.astype(np.int32), limit)
        got = {"coordinates": [], "connectivity": [], "block_ids": []}
        for seq, chunk in enumerate(chunks):
            self.assertEqual(chunk.sequence, seq)
            self.assertLessEqual(ma_client.pb2.CoarsenRequest(chunk=chunk).ByteSize(), max(limit, 1024))
            for name in got:
                values = getattr(chunk, name)
                if values:
                    self.assertEqual(getattr(chunk, name + "_offset"), len(got[name]))
                got[name].extend(values)
        self.assertEqual(got["coordinates"], coords.ravel().tolist())
        self.assertEqual(got["connectivity"], cells.ravel().tolist())
        self.assertEqual(got["block_ids"], blocks.ravel().tolist())
        return chunks

    def test_limits_and_order(self):
        cells, coords = grid(30, 20)
        coords = np.hstack([coords, np.zeros((coords.shape[0], 1))])
        blocks = np.where(np.arange(cells.shape[0]) % 3 == 0, -7, 2000)  # negative ids take 10 bytes
        for limit in (1, 1024, 1500, 4096, 1 << 20):
            self.check(cells, coords, blocks, limit)
        # Coordinates fill whole chunks: (1024 - 128) / 8 values each.
        chunks = self.check(cells, coords, blocks, 1024)
        self.assertEqual(len(chunks[0].coordinates), 112)
        self.assertEqual(len(chunks[0].connectivity), 0)
        # One chunk for a mesh that fits.
        self.assertEqual(len(self.check(cells, coords, blocks, 1 << 20)), 1)

    def test_target_sizes_follow_the_block_ids(self):
        cells, coords = grid(30, 20)
        coords = np.hstack([coords, np.zeros((coords.shape[0], 1))])
        blocks = np.zeros(cells.shape[0], dtype=np.int32)
        sizes = 1 + np.arange(coords.shape[0]) / 7
        for limit in (1024, 4096, 1 << 20):
            chunker = ma_client._Chunker(cells.astype(np.uint32), coords, blocks, limit, sizes)
            carried, fractions = [], []
            while not chunker.finished():
                chunk = chunker.next()
                self.assertLessEqual(ma_client.pb2.CoarsenRequest(chunk=chunk).ByteSize(), max(limit, 1024))
                if chunk.target_sizes:
                    self.assertEqual(chunk.target_sizes_offset, len(carried))
                carried.extend(chunk.target_sizes)
                fractions.append(chunker.fraction())
            self.assertEqual(carried, sizes.tolist())
            self.assertEqual(fractions, sorted(fractions))
            self.assertEqual(fractions[-1], 1.0)


if __name__ == "__main__":
    unittest.main()
