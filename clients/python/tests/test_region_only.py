# SPDX-License-Identifier: Apache-2.0
"""coarsen(region_only=): only the region's piece travels, the client stitches, and the result is the
whole-mesh call's bit for bit (run by ctest with python_client_tests)."""

import unittest

import numpy as np

from test_client import ServerTest, grid

import meshadapt_client as ma


def hex_grid(nx, ny, nz):
    """nx x ny x nz unit hexes, right-handed (core::StructuredHexGrid's numbering)."""
    z, y, x = np.meshgrid(np.arange(nz + 1.0), np.arange(ny + 1.0), np.arange(nx + 1.0), indexing="ij")
    coords = np.stack([x.ravel(), y.ravel(), z.ravel()], axis=1)
    k, j, i = np.meshgrid(np.arange(nz), np.arange(ny), np.arange(nx), indexing="ij")
    v0 = (i + (nx + 1) * (j + (ny + 1) * k)).ravel()
    layer = (nx + 1) * (ny + 1)
    bottom = [v0, v0 + 1, v0 + nx + 2, v0 + nx + 1]
    cells = np.stack(bottom + [b + layer for b in bottom], axis=1)
    return cells, coords


def bottom_sets(cells, coords, up):
    """A side set on the bottom facets (local facet 0: nodes 0-1 of a quad, 0-3 of a hex), a node set on
    the x = 0, bottom edge."""
    at_bottom = np.flatnonzero(np.all(coords[cells[:, :cells.shape[1] // 2], up] == 0, axis=1))
    edge = np.flatnonzero((coords[:, 0] == 0) & (coords[:, up] == 0))
    return {"side_sets": [{"id": 1, "name": "bottom", "cells": at_bottom,
                           "local_facets": np.zeros(at_bottom.size, dtype=np.int64)}],
            "node_sets": [{"id": 2, "name": "edge", "nodes": edge}],
            "block_names": {1: "left", 2: "right"}}


class RegionOnlyTest(ServerTest):
    def check(self, cells, coords, blocks, sets, box, levels, max_share):
        with ma.Client(self.address) as client:
            whole = client.coarsen(cells, coords, box=box, levels=levels, block_ids=blocks, sets=sets)
            self.assertLess(whole.cells.shape[0], cells.shape[0])
            for mode in ("always", "auto"):
                piece = client.coarsen(cells, coords, box=box, levels=levels, block_ids=blocks, sets=sets,
                                       region_only=mode)
                self.assertGreater(piece.piece_cells, 0)
                self.assertEqual(piece.cells.tobytes(), whole.cells.tobytes())
                self.assertEqual(piece.coords.tobytes(), whole.coords.tobytes())
                self.assertEqual(piece.block_ids.tobytes(), whole.block_ids.tobytes())
                self.assertEqual(piece.old_nodes_to_new_nodes.tobytes(), whole.old_nodes_to_new_nodes.tobytes())
                self.assertEqual(piece.new_cells_to_old_cells.tobytes(), whole.new_cells_to_old_cells.tobytes())
                self.assertEqual(piece.sha256, whole.sha256)
                for kind, keys in (("side_sets", ("cells", "local_facets")), ("node_sets", ("nodes",))):
                    for a, b in zip(piece.sets[kind], whole.sets[kind], strict=True):
                        for key in keys:
                            self.assertEqual(a[key].tolist(), b[key].tolist(), f"{kind} {key}")
                self.assertEqual(piece.sets["block_names"], whole.sets["block_names"])
                self.assertEqual(piece.diagnostics["region_cells_after"], whole.diagnostics["region_cells_after"])
                # The server received the piece only.
                share = piece.summary["bytes_received"] / whole.summary["bytes_received"]
                self.assertLess(share, max_share)
            never = client.coarsen(cells, coords, box=box, levels=levels, block_ids=blocks, sets=sets,
                                   region_only="never")
            self.assertEqual(never.piece_cells, 0)
            self.assertEqual(never.sha256, whole.sha256)

    def test_quad_grid_with_blocks_and_sets(self):
        cells, coords = grid(120, 80)
        blocks = np.where(coords[cells[:, 0], 0] < 45, 1, 2).astype(np.int32)
        xyz = np.hstack([coords, np.zeros((coords.shape[0], 1))])
        sets = bottom_sets(cells, xyz, 1)
        # 30 x 16 cells on the bottom boundary: a piece of 36 x 19 of 9600 cells (7%).
        self.check(cells, coords, blocks, sets, (30, 0, 60, 16), 2, 0.1)

    def test_hex_grid_with_blocks_and_sets(self):
        cells, coords = hex_grid(30, 30, 20)
        blocks = np.where(coords[cells[:, 0], 0] < 15, 1, 2).astype(np.int32)
        sets = bottom_sets(cells, coords, 2)
        # 18 x 18 x 11 piece cells of 18000 (20%): the request is 20.5% of the whole one.
        self.check(cells, coords, blocks, sets, (8, 8, 0, 20, 20, 8), 1, 0.22)

    def test_bad_modes_are_refused(self):
        cells, coords = grid(8, 8)
        with ma.Client(self.address) as client:
            with self.assertRaises(ValueError):
                client.coarsen(cells, coords, box=(2, 2, 6, 6), region_only="sometimes")
            with self.assertRaises(ValueError):
                client.coarsen(cells, coords, size_field={"ball": {"center": (4, 4), "radius": 2, "v_in": 2,
                                                                   "v_out": 1, "thickness": 1}},
                               region_only="always")


if __name__ == "__main__":
    unittest.main()
