#!/usr/bin/python3
# SPDX-License-Identifier: Apache-2.0
"""Exodus files meshadapt writes open in VTK's vtkExodusIIReader (ParaView's reader) with the counts the
report gives: cells, nodes, element blocks (with names), side sets (boundary facets plus both sides of the
interface lines) and node sets, and the provenance variables. Usage: exodus_vtk_check.py MESHADAPT EXAMPLES_DIR WORK_DIR. Exit 77 (skipped) without VTK."""
import json
import os
import subprocess
import sys

try:
    from vtkmodules.vtkIOExodus import vtkExodusIIReader
except ImportError:
    print("python3-vtk9 is not installed; skipping")
    sys.exit(77)

meshadapt, examples, work = sys.argv[1:4]
os.makedirs(work, exist_ok=True)


def check(name, mesh, box):
    out = os.path.join(work, name + ".exo")
    report = os.path.join(work, name + ".json")
    subprocess.run([meshadapt, "coarsen", os.path.join(examples, mesh), out, "--box", box, "--levels", "2",
                    "--provenance", "--report", report], check=True, stdout=subprocess.DEVNULL)
    rep = json.load(open(report))
    r = vtkExodusIIReader()
    r.SetFileName(out)
    r.UpdateInformation()
    for kind in (r.ELEM_BLOCK, r.SIDE_SET, r.NODE_SET):
        for i in range(r.GetNumberOfObjects(kind)):
            r.SetObjectStatus(kind, i, 1)
    r.SetElementResultArrayStatus("input_cell", 1)
    r.SetPointResultArrayStatus("input_node", 1)
    r.Update()
    blocks = r.GetNumberOfObjects(r.ELEM_BLOCK)
    assert blocks == len(rep["blocks"]), (blocks, rep["blocks"])
    names = [r.GetObjectName(r.ELEM_BLOCK, i) for i in range(blocks)]
    for b in rep["blocks"]:
        assert any(b["name"] in n for n in names), (b, names)
    cells = sum(r.GetNumberOfEntriesInObject(r.ELEM_BLOCK, i) for i in range(blocks))
    assert cells == rep["output"]["cells"], (cells, rep["output"]["cells"])
    assert r.GetNumberOfNodesInFile() == rep["output"]["nodes"]
    sides = [r.GetNumberOfEntriesInObject(r.SIDE_SET, i) for i in range(r.GetNumberOfObjects(r.SIDE_SET))]
    # A side set also holds both sides of each interface line of its tag (the plate's 24, after coarsening
    # output.lower_dim_cells): all of the report's lower cells are such lines in these examples.
    assert len(sides) == len(rep["side_sets"]), (sides, rep["side_sets"])
    assert all(n >= s["facets_after"] for n, s in zip(sides, rep["side_sets"])), (sides, rep["side_sets"])
    interface = rep["output"]["lower_dim_cells"]
    assert sum(sides) == sum(s["facets_after"] for s in rep["side_sets"]) + 2 * interface, (sides, rep)
    nodes = [r.GetNumberOfEntriesInObject(r.NODE_SET, i) for i in range(r.GetNumberOfObjects(r.NODE_SET))]
    assert nodes == [s["nodes_after"] for s in rep["node_sets"]], (nodes, rep["node_sets"])
    assert all(n > 0 for n in sides + nodes)
    data = r.GetOutput()
    block0 = data.GetBlock(0).GetBlock(0)  # element blocks, first block
    assert block0.GetCellData().GetArray("input_cell") is not None
    assert block0.GetPointData().GetArray("input_node") is not None
    print(f"{name}: {cells} cells in {blocks} blocks, side sets {sides}, node sets {nodes}: VTK reads it")


check("plate", "plate_with_hole.msh", "0,0,3.9,1.9")
check("bracket", "bracket.msh", "-100,-100,-100,100,100,100")
