# SPDX-License-Identifier: Apache-2.0
# Writes the meshio test files (quad + lines, hex + quads) as .vtk 5.1 / 4.2 and .vtu ascii / base64 / zlib.
# Run with Debian's python3-meshio: /usr/bin/python3 tests/data/vtk/make_meshio_files.py
import os

import meshio
import numpy as np

here = os.path.dirname(os.path.abspath(__file__))


def quad_mesh():
    nx, ny = 3, 2
    pts = np.array([[i * 0.5, j * 0.25, 0.0] for j in range(ny + 1) for i in range(nx + 1)])
    v = lambda i, j: i + (nx + 1) * j
    quads = np.array([[v(i, j), v(i + 1, j), v(i + 1, j + 1), v(i, j + 1)] for j in range(ny) for i in range(nx)])
    lines = np.array([[v(i, 0), v(i + 1, 0)] for i in range(nx)])  # bottom edge
    blocks = np.array([1, 1, 2, 1, 2, 2], dtype=np.int32)
    line_tags = np.array([7, 7, 7], dtype=np.int32)
    return meshio.Mesh(pts, [("quad", quads), ("line", lines)], cell_data={"gmsh:physical": [blocks, line_tags]})


def hex_mesh():
    nx, ny, nz = 2, 2, 1
    pts = np.array([[i * 1.0, j * 1.0, k * 0.5] for k in range(nz + 1) for j in range(ny + 1) for i in range(nx + 1)])
    v = lambda i, j, k: i + (nx + 1) * (j + (ny + 1) * k)
    hexes = np.array([[v(i, j, 0), v(i + 1, j, 0), v(i + 1, j + 1, 0), v(i, j + 1, 0),
                       v(i, j, 1), v(i + 1, j, 1), v(i + 1, j + 1, 1), v(i, j + 1, 1)]
                      for j in range(ny) for i in range(nx)])
    # Bottom faces, outward (counter-clockwise seen from below).
    quads = np.array([[v(i, j, 0), v(i, j + 1, 0), v(i + 1, j + 1, 0), v(i + 1, j, 0)]
                      for j in range(ny) for i in range(nx)])
    mats = np.array([3, 4, 3, 4], dtype=np.int32)
    face_tags = np.array([9, 9, 9, 9], dtype=np.int32)
    return meshio.Mesh(pts, [("hexahedron", hexes), ("quad", quads)], cell_data={"MaterialIds": [mats, face_tags]})


for name, mesh in (("quad", quad_mesh()), ("hex", hex_mesh())):
    for ver in ("51", "42"):
        for binary in (False, True):
            path = os.path.join(here, f"{name}_meshio_{ver}_{'binary' if binary else 'ascii'}.vtk")
            if ver == "51":
                meshio.vtk.write(path, mesh, binary=binary)
            else:
                meshio.vtk.write(path, mesh, fmt_version="4.2", binary=binary)
    meshio.vtu.write(os.path.join(here, f"{name}_meshio_ascii.vtu"), mesh, binary=False)
    meshio.vtu.write(os.path.join(here, f"{name}_meshio_base64.vtu"), mesh, binary=True, compression=None)
    meshio.vtu.write(os.path.join(here, f"{name}_meshio_zlib.vtu"), mesh, binary=True, compression="zlib")
