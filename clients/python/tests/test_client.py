# SPDX-License-Identifier: Apache-2.0
"""meshadapt_client against a real meshadapt-server on 127.0.0.1:0.

Run by ctest (python_client_tests) with MESHADAPT_SERVER_BIN, MESHADAPT_CLI and MESHADAPT_PYTHON_STUBS set:
  /usr/bin/python3 -m unittest discover -s clients/python/tests -v
"""

import hashlib
import json
import os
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
        self.assertEqual(stages[0], "queued")
        self.assertEqual(stages[-1], "sending")
        self.assertIn("coarsening", stages)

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


if __name__ == "__main__":
    unittest.main()
