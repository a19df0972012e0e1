#!/usr/bin/python3
# SPDX-License-Identifier: Apache-2.0
"""CGNS files meshadapt writes open in VTK's (ParaView's) vtkCGNSReader with the cell and node counts
`meshadapt info` gives, for the two bundled examples (QUAD_4 and HEXA_8). Usage: cgns_vtk_check.py
MESHADAPT EXAMPLES_DIR WORK_DIR. Exit 77 (skipped) without VTK's CGNS reader."""
import json
import os
import subprocess
import sys

try:
    from vtkmodules.vtkIOCGNSReader import vtkCGNSReader
except ImportError:
    print("python3-vtk9 with vtkCGNSReader is not installed; skipping")
    sys.exit(77)

meshadapt, examples, work = sys.argv[1:4]
os.makedirs(work, exist_ok=True)


def leaves(o):
    if hasattr(o, "GetNumberOfBlocks"):
        for i in range(o.GetNumberOfBlocks()):
            b = o.GetBlock(i)
            if b is not None:
                yield from leaves(b)
    else:
        yield o


for mesh in ("plate_with_hole.msh", "bracket.msh"):
    out = os.path.join(work, mesh.replace(".msh", ".cgns"))
    subprocess.run([meshadapt, "convert", os.path.join(examples, mesh), out], check=True, stdout=subprocess.DEVNULL)
    info = json.loads(subprocess.run([meshadapt, "info", "--json", out], check=True, capture_output=True).stdout)
    r = vtkCGNSReader()
    r.SetFileName(out)
    r.UpdateInformation()
    r.EnableAllBases()
    r.Update()
    grids = list(leaves(r.GetOutput()))
    assert len(grids) == 1, grids
    assert grids[0].GetNumberOfCells() == info["cells"], (grids[0].GetNumberOfCells(), info["cells"])
    assert grids[0].GetNumberOfPoints() == info["nodes"], (grids[0].GetNumberOfPoints(), info["nodes"])
    print(f"{mesh}: vtkCGNSReader reads {info['cells']} cells, {info['nodes']} nodes")
