# SPDX-License-Identifier: Apache-2.0
"""Client.refine / Client.adapt (header.operation REFINE / ADAPT) against a real meshadapt-server: the same bytes
as `meshadapt refine` / `meshadapt adapt` running the core in-process."""

import json
import subprocess
import unittest
from pathlib import Path

import grpc
import meshio
import numpy as np

from test_client import CLI, ServerTest, grid, quads_of

import meshadapt_client as ma


class RefineAdaptTest(ServerTest):
    def in_process(self, command, cells, coords, *args):
        """`meshadapt <command>` on the grid written as .vtu (the core in-process): cells, points, report."""
        src, out, report = self.path(f"{command}_in.vtu"), self.path(f"{command}_out.vtu"), self.path(f"{command}.json")
        points = np.column_stack([coords, np.zeros(coords.shape[0])])
        blocks = {"block_id": [np.zeros(len(cells), np.int32)]}
        meshio.write(src, meshio.Mesh(points, [("quad", cells)], cell_data=blocks))
        subprocess.run([CLI, command, src, out, *args, "--report", report], check=True, capture_output=True)
        mesh = meshio.read(out)
        out_cells, _ = quads_of(mesh)
        return out_cells, mesh.points, json.loads(Path(report).read_text())

    def test_refine_box_matches_in_process(self):
        cells, coords = grid(24, 24)
        cli_cells, cli_points, report = self.in_process("refine", cells, coords, "--box", "8,8,16,16", "--levels", "2")
        result = ma.refine(cells, coords, box=(8, 8, 16, 16), levels=2, server=self.address)
        self.assertEqual(result.cells.astype("<u4").tobytes(), cli_cells.astype("<u4").tobytes())
        self.assertEqual(result.coords.tobytes(), np.ascontiguousarray(cli_points, dtype="<f8").tobytes())
        self.assertEqual(result.diagnostics["output_cells"], report["output"]["cells"])
        self.assertGreater(result.cells.shape[0], 24 * 24)
        refine = result.diagnostics["refine"]
        self.assertEqual(refine["level_region_cells"][0], 64)  # the 8 x 8 box's cells
        self.assertGreater(refine["cells_refined"], 64)
        self.assertGreater(refine["cells_templated"], 0)
        # Input nodes keep their ids and places.
        np.testing.assert_array_equal(result.old_nodes_to_new_nodes, np.arange(coords.shape[0]))
        np.testing.assert_array_equal(result.coords[: coords.shape[0], :2], coords)
        self.assertGreater(result.diagnostics["min_scaled_jacobian_after"], 0.3)

    def test_adapt_matches_in_process(self):
        cells, coords = grid(32, 32)
        field = {"box": {"box": (0, 0, 8, 32), "v_in": 0.4, "v_out": 2.5, "thickness": 0}}
        cli_cells, cli_points, report = self.in_process("adapt", cells, coords, "--size-box", "0,0,8,32,0.4,2.5,0",
                                                        "--rounds", "2")
        result = ma.adapt(cells, coords, size_field=field, rounds=2, server=self.address)
        self.assertEqual(result.cells.astype("<u4").tobytes(), cli_cells.astype("<u4").tobytes())
        self.assertEqual(result.coords.tobytes(), np.ascontiguousarray(cli_points, dtype="<f8").tobytes())
        adapt = result.diagnostics["adapt"]
        self.assertEqual(adapt["fit_after"]["histogram"], report["size_fit_after"]["histogram"])
        self.assertEqual(len(adapt["rounds"]), len(report["rounds"]))
        self.assertGreater(adapt["fit_after"]["within_factor_2"], adapt["fit_before"]["within_factor_2"])

    def test_errors_keep_their_code(self):
        cells, coords = grid(4, 4)
        with self.assertRaises(ma.MeshAdaptError) as levels:
            ma.refine(cells, coords, box=(1, 1, 3, 3), levels=9, server=self.address)
        self.assertEqual(levels.exception.code, grpc.StatusCode.INVALID_ARGUMENT)
        self.assertIn("header.refine.levels", levels.exception.message)
        with self.assertRaises(ma.MeshAdaptError) as no_field:
            ma.adapt(cells, coords, box=(1, 1, 3, 3), server=self.address)
        self.assertEqual(no_field.exception.code, grpc.StatusCode.INVALID_ARGUMENT)
        self.assertIn("size_field", no_field.exception.message)


if __name__ == "__main__":
    unittest.main()
