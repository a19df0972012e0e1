// SPDX-License-Identifier: Apache-2.0
// Test meshes built in code: structured grids, perturbations, renumberings, voxel shapes.
#ifndef MESHADAPT_TESTS_TESTING_MESH_BUILDERS_H_
#define MESHADAPT_TESTS_TESTING_MESH_BUILDERS_H_

#include <cstdint>
#include <string>
#include <vector>

#include "core/mesh.h"

namespace meshadapt::testing {

// nx * ny unit-spaced quads on [0, nx] x [0, ny] (scaled by h), counter-clockwise, all block 1.
// Vertex (i, j) is i + (nx + 1) * j; cell (i, j) is i + nx * j.
core::Mesh QuadGrid(int nx, int ny, double h = 1.0);

// nx * ny * nz unit hexes on [0, nx] x [0, ny] x [0, nz] (scaled by h), right-handed, all block 1.
// Vertex (i, j, k) is i + (nx + 1) * (j + (ny + 1) * k); cell (i, j, k) is i + nx * (j + ny * k).
core::Mesh HexGrid(int nx, int ny, int nz, double h = 1.0);

// A quadtree-like quad mesh with a conforming 2:1 transition template: on [0, 4 * periods] in x,
// `coarse_rows` rows of 2 x 2 quads (y from 0), one transition row of height 2 (per 4 fine columns, six
// quads around three inner nodes at mid height), then `fine_rows` rows of unit quads. All block 1.
core::Mesh QuadtreeQuad(int periods, int coarse_rows, int fine_rows);

// QuadtreeQuad extruded: on [0, 4 * periods] in x,
// `coarse_rows` rows of 2 x 2 quads (y from 0), one transition row of height 2 (per 4 fine columns, six
// quads around three inner nodes at mid height: the two coarse edges below become four fine edges above),
// then `fine_rows` rows of unit quads; extruded into `layers` unit layers in z. All block 1. The transition
// ends U-turning chords (sheets) of the fine side and carries the coarse ones through, as octree templates do.
core::Mesh ExtrudedQuadtreeHex(int periods, int coarse_rows, int fine_rows, int layers);

// An octree-like hex mesh refined 2:1 across a plane, conforming through two template layers: on
// [0, 4 * px] x [0, 4 * py], `coarse_layers` layers of 2 x 2 x 2 hexes (z from 0), a layer of height 2 that
// refines x (the ExtrudedQuadtreeHex template in x-z, extruded over y cells of 2), a layer of height 2 that
// refines y (the template in y-z, extruded over x cells of 1), then `fine_layers` layers of unit cubes.
// All block 1.
core::Mesh OctreeTransitionHex(int px, int py, int coarse_layers, int fine_layers);

// Hexes at the voxels whose mask entry is 1 (mask index i + nx * (j + ny * k)), sharing vertices; unused
// grid vertices are dropped. Gives holes and non-convex shapes.
core::Mesh HexFromVoxels(int nx, int ny, int nz, const std::vector<uint8_t>& mask);

// Moves every interior vertex by a uniform random offset of at most `amplitude` (in grid units; keep it
// below 0.25 so cells stay valid) in each in-plane / in-space direction. Boundary vertices stay.
core::Mesh Perturb(const core::Mesh& mesh, double amplitude, uint64_t seed);

// A ring of quads: nr cells across the wall from radius r0 to r1, nt around (a polar grid, closed).
// Vertex (i, j) is i + (nr + 1) * j (j mod nt); cell (i, j) is i + nr * j. Block 1.
core::Mesh QuadRing(int nr, int nt, double r0, double r1);

// QuadRing extruded: nz layers of height dz, right-handed. Vertex (i, j, k) is i + (nr + 1) * (j + nt * k).
core::Mesh HexRing(int nr, int nt, int nz, double r0, double r1, double dz);

// Moves every boundary vertex along its boundary normal (the sum of its boundary facets' normals) by a
// uniform random distance of at most `amplitude` (absolute), both ways: a boundary that is straight or
// planar only up to noise, as float32 files and scanners give.
core::Mesh PerturbBoundaryNormal(const core::Mesh& mesh, double amplitude, uint64_t seed);

// Random renumbering of vertices and cells (and a random rotation of each cell's vertex list that keeps its
// orientation), with the same geometry.
core::Mesh Permute(const core::Mesh& mesh, uint64_t seed);

// HexGrid(2, 1, 1) plus a third hex on the face shared by the first two (nodes 1 4 10 7), built on four
// new nodes: a non-manifold face.
core::Mesh ThreeHexesOnOneFace();

// Sets cell_blocks: cells whose centroid has x < split get block a, others block b.
void SplitBlocks(core::Mesh* mesh, double split, int32_t a, int32_t b);

// Total area (QUAD4) or volume (HEX8; faces split into four triangles at their centroids, so the total is
// exact whenever the boundary faces are planar).
double Measure(const core::Mesh& mesh);

}  // namespace meshadapt::testing

#endif  // MESHADAPT_TESTS_TESTING_MESH_BUILDERS_H_
