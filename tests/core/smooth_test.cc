// SPDX-License-Identifier: Apache-2.0
#include "core/smooth.h"

#include <algorithm>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <random>
#include <utility>
#include <vector>

#include "core/adjacency.h"
#include "core/quality.h"
#include "core/validate.h"
#include "gtest/gtest.h"
#include "tests/testing/mesh_builders.h"
#include "tests/testing/status_matchers.h"

namespace meshadapt::core {
namespace {

using ::meshadapt::testing::HexFromVoxels;
using ::meshadapt::testing::HexGrid;
using ::meshadapt::testing::Measure;
using ::meshadapt::testing::Perturb;
using ::meshadapt::testing::QuadGrid;

double X(const Mesh& m, Id v) { return m.coords[3 * v]; }
double Y(const Mesh& m, Id v) { return m.coords[3 * v + 1]; }
double Z(const Mesh& m, Id v) { return m.coords[3 * v + 2]; }

double MinQuality(const Mesh& m) { return Summarize(ScaledJacobians(m)).min; }

std::vector<uint8_t> BoundaryFlags(const Mesh& m) {
  std::vector<uint8_t> on(m.nverts(), 0);
  const std::vector<Id> facet2opp = BuildFacetAdjacency(m).value();
  Id fv[4];
  for (Id f = 0; f < static_cast<Id>(facet2opp.size()); ++f) {
    if (facet2opp[f] != kNone) continue;
    FacetVerts(m, f, fv);
    for (int k = 0; k < VertsPerFacet(m.cell_type); ++k) on[fv[k]] = 1;
  }
  return on;
}

std::vector<uint8_t> InteriorFree(const Mesh& m) {
  std::vector<uint8_t> free = BoundaryFlags(m);
  for (uint8_t& f : free) f = !f;
  return free;
}

// nr rings of nt quads between radii r0 and r1: both boundaries are circles.
Mesh Annulus(int nr, int nt, double r0, double r1) {
  Mesh m;
  for (int i = 0; i <= nr; ++i) {
    const double r = r0 + (r1 - r0) * i / nr;
    for (int j = 0; j < nt; ++j) {
      const double t = 2 * M_PI * j / nt;
      m.coords.insert(m.coords.end(), {r * std::cos(t), r * std::sin(t), 0.0});
    }
  }
  auto v = [nt](int i, int j) { return static_cast<Id>(i * nt + (j % nt)); };
  for (int i = 0; i < nr; ++i) {
    for (int j = 0; j < nt; ++j)
      m.cell2verts.insert(m.cell2verts.end(), {v(i, j), v(i + 1, j), v(i + 1, j + 1), v(i, j + 1)});
  }
  m.cell_blocks.assign(static_cast<size_t>(nr) * nt, 1);
  return m;
}

// An unstructured all-quad mesh: a triangulated nx x ny grid, each triangle split into three quads at its
// centroid and edge midpoints (nodes of valence 3, 4 and 6).
Mesh SplitTriangles(int nx, int ny) {
  Mesh m;
  auto add = [&m](double x, double y) {
    m.coords.insert(m.coords.end(), {x, y, 0.0});
    return static_cast<Id>(m.coords.size() / 3 - 1);
  };
  for (int j = 0; j <= ny; ++j) {
    for (int i = 0; i <= nx; ++i) add(i, j);
  }
  std::map<std::pair<Id, Id>, Id> mids;
  auto mid = [&](Id a, Id b) {
    const std::pair<Id, Id> key = std::minmax(a, b);
    auto it = mids.find(key);
    if (it != mids.end()) return it->second;
    const Id id = add(0.5 * (X(m, a) + X(m, b)), 0.5 * (Y(m, a) + Y(m, b)));
    mids.emplace(key, id);
    return id;
  };
  auto split = [&](Id a, Id b, Id c) {  // counter-clockwise triangle
    const Id g = add((X(m, a) + X(m, b) + X(m, c)) / 3, (Y(m, a) + Y(m, b) + Y(m, c)) / 3);
    const Id ab = mid(a, b), bc = mid(b, c), ca = mid(c, a);
    m.cell2verts.insert(m.cell2verts.end(), {a, ab, g, ca, b, bc, g, ab, c, ca, g, bc});
  };
  auto v = [nx](int i, int j) { return static_cast<Id>(i + (nx + 1) * j); };
  for (int j = 0; j < ny; ++j) {
    for (int i = 0; i < nx; ++i) {
      if ((i + j) % 2 == 0) {
        split(v(i, j), v(i + 1, j), v(i + 1, j + 1));
        split(v(i, j), v(i + 1, j + 1), v(i, j + 1));
      } else {
        split(v(i, j), v(i + 1, j), v(i, j + 1));
        split(v(i + 1, j), v(i + 1, j + 1), v(i, j + 1));
      }
    }
  }
  m.cell_blocks.assign(m.cell2verts.size() / 4, 1);
  return m;
}

// Moves each flagged node by a uniform offset of at most `amplitude` per axis (fixed seed).
void Jitter(Mesh* m, const std::vector<uint8_t>& which, double amplitude, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> d(-amplitude, amplitude);
  for (Id v = 0; v < m->nverts(); ++v) {
    const double dx = d(rng), dy = d(rng);
    if (!which[v]) continue;
    m->coords[3 * v] += dx;
    m->coords[3 * v + 1] += dy;
  }
}

int64_t InvertedCells(const Mesh& m) {
  const std::vector<double> q = ScaledJacobians(m);
  return std::count_if(q.begin(), q.end(), [](double x) { return x <= 0; });
}

TEST(SmoothTest, NonFreeNodesAreBitIdentical) {
  Mesh mesh = Perturb(QuadGrid(12, 12), 0.3, 3);
  std::vector<uint8_t> free(mesh.nverts(), 0);
  for (Id v = 0; v < mesh.nverts(); ++v) free[v] = (v % 3 != 0);  // boundary nodes included
  const Mesh before = mesh;
  Smooth(&mesh, free);
  for (Id v = 0; v < mesh.nverts(); ++v) {
    if (free[v]) continue;
    for (int k = 0; k < 3; ++k) EXPECT_EQ(mesh.coords[3 * v + k], before.coords[3 * v + k]) << v;
  }
  EXPECT_EQ(mesh.cell2verts, before.cell2verts);
  EXPECT_EQ(mesh.cell_blocks, before.cell_blocks);
}

TEST(SmoothTest, PerturbedGridImproves) {
  Mesh mesh = Perturb(QuadGrid(30, 30), 0.3, 7);
  const double before = MinQuality(mesh);
  const SmoothStats stats = Smooth(&mesh, InteriorFree(mesh));
  const double after = MinQuality(mesh);
  std::printf("perturbed 30x30 (0.3): min SJ %.4f -> %.4f, %d + %d sweeps, %lld moves\n", before, after,
              stats.laplacian_sweeps, stats.optimize_sweeps, static_cast<long long>(stats.moves));
  EXPECT_GT(after, before);
  EXPECT_GT(after, 0.5);
  EXPECT_DOUBLE_EQ(stats.min_before, before);  // every cell touches an interior node
  EXPECT_DOUBLE_EQ(stats.min_after, after);
  EXPECT_GT(stats.laplacian_sweeps, 0);
  EXPECT_OK(CheckValid(mesh));
}

TEST(SmoothTest, UntanglesAnInvertedNode) {
  // Node (3, 3) moved past its right neighbour (4, 3), also upwards, or onto it (a zero-length edge).
  const double kMoves[3][2] = {{4.3, 3.0}, {4.3, 4.4}, {4.0, 3.0}};
  for (const int laplacian_sweeps : {10, 0}) {  // 0: the optimiser alone untangles
    for (const auto& to : kMoves) {
      Mesh mesh = QuadGrid(6, 6);
      const Id v = 3 + 7 * 3;
      mesh.coords[3 * v] = to[0];
      mesh.coords[3 * v + 1] = to[1];
      const int64_t inverted = InvertedCells(mesh);
      ASSERT_GE(inverted, 2);
      ASSERT_LE(inverted, 4);
      SmoothOptions options;
      options.laplacian_sweeps = laplacian_sweeps;
      const SmoothStats stats = Smooth(&mesh, InteriorFree(mesh), options);
      std::printf("tangled node (to %.1f %.1f, %lld inverted, %d Laplacian sweeps): min SJ %.4f -> %.4f\n", to[0],
                  to[1], static_cast<long long>(inverted), laplacian_sweeps, stats.min_before, stats.min_after);
      EXPECT_LE(stats.min_before, 0);
      EXPECT_GT(stats.min_after, 0);
      EXPECT_EQ(InvertedCells(mesh), 0);
      EXPECT_OK(CheckValid(mesh));
    }
  }
}

TEST(SmoothTest, UntanglesAClusterWithOnlyTheOptimiser) {
  Mesh mesh = QuadGrid(10, 10);
  std::vector<uint8_t> free = InteriorFree(mesh);
  // Swap two rows of a 3x3 block of nodes: a fold of several inverted cells.
  for (int i = 4; i <= 6; ++i) std::swap(mesh.coords[3 * (i + 11 * 4) + 1], mesh.coords[3 * (i + 11 * 6) + 1]);
  const int64_t inverted = InvertedCells(mesh);
  ASSERT_GT(inverted, 4);
  SmoothOptions options;
  options.laplacian_sweeps = 0;
  const SmoothStats stats = Smooth(&mesh, free, options);
  std::printf("folded block (%lld inverted), optimiser only: min SJ %.4f -> %.4f, %d sweeps, %lld moves\n",
              static_cast<long long>(inverted), stats.min_before, stats.min_after, stats.optimize_sweeps,
              static_cast<long long>(stats.moves));
  EXPECT_GT(stats.min_after, 0.3);
  EXPECT_OK(CheckValid(mesh));
}

TEST(SmoothTest, BoundaryNodesSlideOnStraightSides) {
  const int n = 10;
  Mesh mesh = Perturb(QuadGrid(n, n), 0.3, 11);
  const double area = Measure(mesh);
  const Mesh before = mesh;
  const std::vector<uint8_t> free(mesh.nverts(), 1);  // corners too: they must stay anyway
  Smooth(&mesh, free);
  const std::vector<uint8_t> boundary = BoundaryFlags(mesh);
  int slid = 0;
  for (int i = 0; i <= n; ++i) {
    const Id bottom = i, top = i + (n + 1) * n, left = (n + 1) * i, right = n + (n + 1) * i;
    EXPECT_EQ(Y(mesh, bottom), 0.0);
    EXPECT_EQ(Y(mesh, top), n);
    EXPECT_EQ(X(mesh, left), 0.0);
    EXPECT_EQ(X(mesh, right), n);
    slid += X(mesh, bottom) != X(before, bottom);
  }
  EXPECT_GT(slid, 0);
  for (const Id corner : {0, n, (n + 1) * n, (n + 1) * (n + 1) - 1}) {
    EXPECT_EQ(X(mesh, corner), X(before, corner));
    EXPECT_EQ(Y(mesh, corner), Y(before, corner));
  }
  // Boundary nodes keep their order along each side: a sorted bottom row.
  for (int i = 0; i < n; ++i) EXPECT_LT(X(mesh, i), X(mesh, i + 1));
  EXPECT_NEAR(Measure(mesh), area, 1e-12 * area);
  EXPECT_OK(CheckValid(mesh));
  EXPECT_GT(MinQuality(mesh), 0.5);
}

TEST(SmoothTest, BoundaryNodesAtBendsStay) {
  // Bottom side of a grid bent into a roof: node 5 is the ridge, the two slopes are straight.
  const int n = 10;
  Mesh mesh = QuadGrid(n, n);
  for (int i = 0; i <= n; ++i) mesh.coords[3 * i + 1] = -0.1 * (5 - std::abs(i - 5));
  const std::vector<uint8_t> interior = InteriorFree(mesh);
  Jitter(&mesh, interior, 0.3, 5);
  const Mesh before = mesh;
  const double area = Measure(mesh);
  Smooth(&mesh, std::vector<uint8_t>(mesh.nverts(), 1));
  for (const Id bend : {0, 5, 10}) {
    EXPECT_EQ(X(mesh, bend), X(before, bend));
    EXPECT_EQ(Y(mesh, bend), Y(before, bend));
  }
  for (int i = 1; i < n; ++i) {
    if (i == 5) continue;
    // Still on its slope: y = -0.1 (5 - |x - 5|).
    EXPECT_NEAR(Y(mesh, i), -0.1 * (5 - std::abs(X(mesh, i) - 5)), 1e-12) << i;
    EXPECT_LT(X(mesh, i - 1), X(mesh, i));
  }
  EXPECT_NEAR(Measure(mesh), area, 1e-12 * area);
  EXPECT_OK(CheckValid(mesh));
}

TEST(SmoothTest, NodesOnACurvedBoundaryStay) {
  Mesh mesh = Annulus(6, 40, 1.0, 2.0);
  const std::vector<uint8_t> boundary = BoundaryFlags(mesh);
  std::vector<uint8_t> interior(boundary.size());
  for (size_t v = 0; v < boundary.size(); ++v) interior[v] = !boundary[v];
  Jitter(&mesh, interior, 0.05, 9);
  const Mesh before = mesh;
  const SmoothStats stats = Smooth(&mesh, std::vector<uint8_t>(mesh.nverts(), 1));
  std::printf("annulus: min SJ %.4f -> %.4f\n", stats.min_before, stats.min_after);
  int moved = 0;
  for (Id v = 0; v < mesh.nverts(); ++v) {
    if (boundary[v]) {
      EXPECT_EQ(X(mesh, v), X(before, v)) << v;
      EXPECT_EQ(Y(mesh, v), Y(before, v)) << v;
    } else {
      moved += X(mesh, v) != X(before, v) || Y(mesh, v) != Y(before, v);
    }
  }
  EXPECT_GT(moved, 0);
  EXPECT_GT(stats.min_after, stats.min_before);
  EXPECT_OK(CheckValid(mesh));
}

TEST(SmoothTest, Deterministic) {
  const Mesh input = Perturb(QuadGrid(25, 25), 0.3, 17);
  std::vector<uint8_t> free(input.nverts(), 1);
  Mesh a = input, b = input;
  const SmoothStats sa = Smooth(&a, free), sb = Smooth(&b, free);
  EXPECT_EQ(a.coords, b.coords);  // bitwise: doubles compared with ==, no NaN here
  EXPECT_EQ(sa.moves, sb.moves);
  EXPECT_EQ(sa.min_after, sb.min_after);
}

TEST(SmoothTest, ValidNeighbourhoodsStayValid) {
  for (uint64_t seed = 1; seed <= 6; ++seed) {
    SCOPED_TRACE(seed);
    Mesh mesh = Perturb(QuadGrid(20, 20), 0.24, seed);
    ASSERT_OK(CheckValid(mesh));
    std::mt19937_64 rng(seed);
    std::vector<uint8_t> free(mesh.nverts());
    for (uint8_t& f : free) f = rng() % 2;
    SmoothOptions options;
    options.optimize_below = seed % 2 ? 0.5 : 1.0;  // 1.0: the optimiser visits every free node
    const SmoothStats stats = Smooth(&mesh, free, options);
    EXPECT_OK(CheckValid(mesh));
    EXPECT_GE(stats.min_after, stats.min_before);
  }
}

TEST(SmoothTest, LaplacianAloneNeverLowersTheMinimum) {
  Mesh mesh = Perturb(QuadGrid(20, 20), 0.24, 21);
  SmoothOptions options;
  options.optimize_sweeps = 0;
  const SmoothStats stats = Smooth(&mesh, InteriorFree(mesh), options);
  EXPECT_GE(stats.min_after, stats.min_before);
  EXPECT_EQ(stats.optimize_sweeps, 0);
  EXPECT_EQ(stats.moves, 0);
  EXPECT_OK(CheckValid(mesh));
}

TEST(SmoothTest, UnstructuredMeshIsUntangled) {
  Mesh mesh = SplitTriangles(12, 12);
  ASSERT_OK(CheckValid(mesh));
  Jitter(&mesh, InteriorFree(mesh), 0.15, 23);
  const int64_t inverted = InvertedCells(mesh);
  ASSERT_GT(inverted, 0);
  const double area = Measure(mesh);
  const SmoothStats stats = Smooth(&mesh, std::vector<uint8_t>(mesh.nverts(), 1));
  std::printf("split triangles (%lld cells, %lld inverted): min SJ %.4f -> %.4f, %d + %d sweeps, %lld moves\n",
              static_cast<long long>(mesh.ncells()), static_cast<long long>(inverted), stats.min_before,
              stats.min_after, stats.laplacian_sweeps, stats.optimize_sweeps, static_cast<long long>(stats.moves));
  EXPECT_GT(stats.min_after, 0.3);
  EXPECT_NEAR(Measure(mesh), area, 1e-12 * area);
  EXPECT_OK(CheckValid(mesh));
}

TEST(SmoothTest, NothingFreeChangesNothing) {
  Mesh mesh = Perturb(QuadGrid(5, 5), 0.2, 1);
  const Mesh before = mesh;
  const SmoothStats stats = Smooth(&mesh, std::vector<uint8_t>(mesh.nverts(), 0));
  EXPECT_EQ(mesh, before);
  EXPECT_EQ(stats.moves, 0);
  EXPECT_EQ(stats.min_before, stats.min_after);
}

TEST(SmoothTest, WrongFlagCountChangesNothing) {
  Mesh quad = Perturb(QuadGrid(5, 5), 0.2, 1);
  const Mesh quad_before = quad;
  Smooth(&quad, std::vector<uint8_t>(3, 1));
  EXPECT_EQ(quad, quad_before);

  Mesh hex = Perturb(HexGrid(3, 3, 3), 0.2, 1);
  const Mesh hex_before = hex;
  const SmoothStats stats = Smooth(&hex, std::vector<uint8_t>(hex.nverts() - 1, 1));
  EXPECT_EQ(hex, hex_before);
  EXPECT_EQ(stats.moves, 0);
}

TEST(SmoothTest, NonConformingMeshChangesNothing) {
  Mesh mesh = QuadGrid(2, 1);
  std::swap(mesh.cell2verts[4], mesh.cell2verts[6]);  // second cell clockwise: inconsistent orientation
  const Mesh before = mesh;
  const SmoothStats stats = Smooth(&mesh, std::vector<uint8_t>(mesh.nverts(), 1));
  EXPECT_EQ(mesh, before);
  EXPECT_EQ(stats.moves, 0);
}

TEST(SmoothTest, DISABLED_Benchmark500x500) {
  Mesh mesh = Perturb(QuadGrid(500, 500), 0.3, 1);
  const std::vector<uint8_t> free = InteriorFree(mesh);
  const auto start = std::chrono::steady_clock::now();
  const SmoothStats stats = Smooth(&mesh, free);
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  std::printf("500x500 perturbed (0.3), %lld free nodes: %.1f ms, min SJ %.4f -> %.4f, %d + %d sweeps, %lld moves\n",
              static_cast<long long>(std::count(free.begin(), free.end(), 1)), ms, stats.min_before, stats.min_after,
              stats.laplacian_sweeps, stats.optimize_sweeps, static_cast<long long>(stats.moves));
  EXPECT_GT(stats.min_after, 0.3);
}

// HEX8.

// Vertex (i, j, k) of HexGrid(n, n, n).
Id GridVert(int n, int i, int j, int k) { return static_cast<Id>(i + (n + 1) * (j + (n + 1) * k)); }

// Moves each flagged hex node by a uniform offset of at most `amplitude` along the axes whose bit is set in
// its axes entry (fixed seed).
void Jitter3(Mesh* m, const std::vector<uint8_t>& axes, double amplitude, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> d(-amplitude, amplitude);
  for (Id v = 0; v < m->nverts(); ++v) {
    for (int k = 0; k < 3; ++k) {
      const double delta = d(rng);
      if (axes[v] & (1 << k)) m->coords[3 * v + k] += delta;
    }
  }
}

// Per vertex of HexGrid(n, n, n): the axes along which it is not on the box boundary (bit k: axis k).
std::vector<uint8_t> BoxFreeAxes(int n) {
  std::vector<uint8_t> axes(static_cast<size_t>(n + 1) * (n + 1) * (n + 1), 0);
  for (int k = 0; k <= n; ++k) {
    for (int j = 0; j <= n; ++j) {
      for (int i = 0; i <= n; ++i) {
        const int ijk[3] = {i, j, k};
        uint8_t& a = axes[GridVert(n, i, j, k)];
        for (int d = 0; d < 3; ++d) a |= (ijk[d] != 0 && ijk[d] != n) << d;
      }
    }
  }
  return axes;
}

// nr x nt x nz hexes between radii r0 and r1 and heights 0 and h; the radius at height z is
// r + bulge sin(pi z / h): bulge 0 gives a cylinder shell (walls ruled by straight vertical lines), else a
// barrel (walls curved both ways). Vertex (i, j, k) is i + (nr + 1) (j + nt k).
Mesh HexRing(int nr, int nt, int nz, double r0, double r1, double h, double bulge) {
  Mesh m;
  m.cell_type = CellType::kHex8;
  for (int k = 0; k <= nz; ++k) {
    const double z = h * k / nz, dr = bulge * std::sin(M_PI * z / h);
    for (int j = 0; j < nt; ++j) {
      const double t = 2 * M_PI * j / nt;
      for (int i = 0; i <= nr; ++i) {
        const double r = r0 + (r1 - r0) * i / nr + dr;
        m.coords.insert(m.coords.end(), {r * std::cos(t), r * std::sin(t), z});
      }
    }
  }
  auto v = [nr, nt](int i, int j, int k) { return static_cast<Id>(i + (nr + 1) * ((j % nt) + nt * k)); };
  for (int k = 0; k < nz; ++k) {
    for (int j = 0; j < nt; ++j) {
      for (int i = 0; i < nr; ++i) {
        m.cell2verts.insert(m.cell2verts.end(),
                            {v(i, j, k), v(i + 1, j, k), v(i + 1, j + 1, k), v(i, j + 1, k), v(i, j, k + 1),
                             v(i + 1, j, k + 1), v(i + 1, j + 1, k + 1), v(i, j + 1, k + 1)});
      }
    }
  }
  m.cell_blocks.assign(m.cell2verts.size() / 8, 1);
  return m;
}

// nz unit layers of hexes over a QUAD4 mesh: vertex v of layer k is v + nverts * k.
Mesh Extrude(const Mesh& quad, int nz) {
  Mesh m;
  m.cell_type = CellType::kHex8;
  const Id nv = quad.nverts();
  for (int k = 0; k <= nz; ++k) {
    for (Id v = 0; v < nv; ++v) m.coords.insert(m.coords.end(), {X(quad, v), Y(quad, v), static_cast<double>(k)});
  }
  for (int k = 0; k < nz; ++k) {
    for (Id c = 0; c < quad.ncells(); ++c) {
      for (const int layer : {k, k + 1}) {
        for (int i = 0; i < 4; ++i) m.cell2verts.push_back(quad.cell(c)[i] + nv * layer);
      }
    }
  }
  m.cell_blocks.assign(m.cell2verts.size() / 8, 1);
  return m;
}

TEST(SmoothHexTest, NonFreeNodesAreBitIdentical) {
  Mesh mesh = Perturb(HexGrid(6, 6, 6), 0.25, 3);
  std::vector<uint8_t> free(mesh.nverts(), 0);
  for (Id v = 0; v < mesh.nverts(); ++v) free[v] = (v % 3 != 0);  // boundary nodes included
  const Mesh before = mesh;
  const SmoothStats stats = Smooth(&mesh, free);
  for (Id v = 0; v < mesh.nverts(); ++v) {
    if (free[v]) continue;
    for (int k = 0; k < 3; ++k) EXPECT_EQ(mesh.coords[3 * v + k], before.coords[3 * v + k]) << v;
  }
  EXPECT_NE(mesh.coords, before.coords);
  EXPECT_EQ(mesh.cell2verts, before.cell2verts);
  EXPECT_EQ(mesh.cell_blocks, before.cell_blocks);
  EXPECT_GE(stats.min_after, stats.min_before);
}

TEST(SmoothHexTest, PerturbedGridImproves) {
  Mesh mesh = Perturb(HexGrid(12, 12, 12), 0.25, 7);
  const double before = MinQuality(mesh);
  const SmoothStats stats = Smooth(&mesh, InteriorFree(mesh));
  const double after = MinQuality(mesh);
  std::printf("perturbed hex 12^3 (0.25): min SJ %.4f -> %.4f, %d + %d sweeps, %lld moves\n", before, after,
              stats.laplacian_sweeps, stats.optimize_sweeps, static_cast<long long>(stats.moves));
  EXPECT_GT(after, before);
  EXPECT_GT(after, 0.5);
  EXPECT_DOUBLE_EQ(stats.min_before, before);  // every cell touches an interior node
  EXPECT_DOUBLE_EQ(stats.min_after, after);
  EXPECT_GT(stats.laplacian_sweeps, 0);
  EXPECT_OK(CheckValid(mesh));
}

TEST(SmoothHexTest, UntanglesAnInvertedNode) {
  // Node (3, 3, 3) moved past its neighbour (4, 3, 3), also sideways, or onto it (a zero-length edge).
  const double kMoves[3][3] = {{4.3, 3.0, 3.0}, {4.3, 3.6, 3.4}, {4.0, 3.0, 3.0}};
  for (const int laplacian_sweeps : {10, 0}) {  // 0: the optimiser alone untangles
    for (const auto& to : kMoves) {
      Mesh mesh = HexGrid(6, 6, 6);
      const Id v = GridVert(6, 3, 3, 3);
      for (int k = 0; k < 3; ++k) mesh.coords[3 * v + k] = to[k];
      const int64_t inverted = InvertedCells(mesh);
      ASSERT_GE(inverted, 4);
      ASSERT_LE(inverted, 8);
      SmoothOptions options;
      options.laplacian_sweeps = laplacian_sweeps;
      const SmoothStats stats = Smooth(&mesh, InteriorFree(mesh), options);
      std::printf("tangled hex node (to %.1f %.1f %.1f, %lld inverted, %d Laplacian sweeps): min SJ %.4f -> %.4f\n",
                  to[0], to[1], to[2], static_cast<long long>(inverted), laplacian_sweeps, stats.min_before,
                  stats.min_after);
      EXPECT_LE(stats.min_before, 0);
      EXPECT_GT(stats.min_after, laplacian_sweeps > 0 ? 0.9 : 0.3);
      EXPECT_EQ(InvertedCells(mesh), 0);
      EXPECT_OK(CheckValid(mesh));
    }
  }
}

TEST(SmoothHexTest, UntanglesAFoldWithOnlyTheOptimiser) {
  const int n = 8;
  Mesh mesh = HexGrid(n, n, n);
  const std::vector<uint8_t> free = InteriorFree(mesh);
  // Swap two layers of a 3x3 block of nodes in z: a fold of several inverted cells.
  for (int j = 3; j <= 5; ++j) {
    for (int i = 3; i <= 5; ++i)
      std::swap(mesh.coords[3 * GridVert(n, i, j, 3) + 2], mesh.coords[3 * GridVert(n, i, j, 5) + 2]);
  }
  const int64_t inverted = InvertedCells(mesh);
  ASSERT_GT(inverted, 8);
  SmoothOptions options;
  options.laplacian_sweeps = 0;
  const SmoothStats stats = Smooth(&mesh, free, options);
  std::printf("folded hex block (%lld inverted), optimiser only: min SJ %.4f -> %.4f, %d sweeps, %lld moves\n",
              static_cast<long long>(inverted), stats.min_before, stats.min_after, stats.optimize_sweeps,
              static_cast<long long>(stats.moves));
  EXPECT_GT(stats.min_after, 0.3);
  EXPECT_OK(CheckValid(mesh));
}

TEST(SmoothHexTest, BoundaryNodesSlideOnFacesAndEdges) {
  const int n = 8;
  Mesh mesh = HexGrid(n, n, n);
  const std::vector<uint8_t> axes = BoxFreeAxes(n);
  Jitter3(&mesh, axes, 0.2, 13);  // inside in space, on faces in their plane, on edges along them
  const Mesh before = mesh;
  const double volume = Measure(mesh);
  const SmoothStats stats = Smooth(&mesh, std::vector<uint8_t>(mesh.nverts(), 1));  // corners too
  std::printf("jittered hex box 8^3 (0.2), all free: min SJ %.4f -> %.4f\n", stats.min_before, stats.min_after);
  int slid_on_faces = 0, slid_on_edges = 0;
  for (Id v = 0; v < mesh.nverts(); ++v) {
    const int nfree = std::popcount(axes[v]);
    bool moved = false;
    for (int k = 0; k < 3; ++k) {
      // Coordinates across the box boundary are bit-identical: faces stay in their planes, edges on their lines,
      // corners in place.
      if (!(axes[v] & (1 << k))) {
        EXPECT_EQ(mesh.coords[3 * v + k], before.coords[3 * v + k]) << v << " " << k;
      }
      moved = moved || mesh.coords[3 * v + k] != before.coords[3 * v + k];
    }
    slid_on_faces += nfree == 2 && moved;
    slid_on_edges += nfree == 1 && moved;
  }
  EXPECT_GT(slid_on_faces, 0);
  EXPECT_GT(slid_on_edges, 0);
  // Edge nodes keep their order along the edge: the x = y = 0 edge is sorted in z.
  for (int k = 0; k < n; ++k) EXPECT_LT(Z(mesh, GridVert(n, 0, 0, k)), Z(mesh, GridVert(n, 0, 0, k + 1)));
  EXPECT_NEAR(Measure(mesh), volume, 1e-12 * volume);
  EXPECT_GT(stats.min_after, stats.min_before);
  EXPECT_GT(stats.min_after, 0.5);
  EXPECT_OK(CheckValid(mesh));
}

TEST(SmoothHexTest, TiltedFacesKeepTheirPlanes) {
  // The jittered box of the test above, rotated: no boundary plane is axis-aligned.
  const int n = 6;
  Mesh mesh = HexGrid(n, n, n);
  const std::vector<uint8_t> axes = BoxFreeAxes(n);
  Jitter3(&mesh, axes, 0.2, 31);
  const Mesh box = mesh;
  const double c = std::cos(0.7), s = std::sin(0.7), t = std::cos(0.4), u = std::sin(0.4);
  const double rot[3][3] = {{c, -s * t, s * u}, {s, c * t, -c * u}, {0, u, t}};  // z by 0.7 after x by 0.4
  for (Id v = 0; v < mesh.nverts(); ++v) {
    for (int r = 0; r < 3; ++r) {
      double x = 0;
      for (int k = 0; k < 3; ++k) x += rot[r][k] * box.coords[3 * v + k];
      mesh.coords[3 * v + r] = x;
    }
  }
  const double volume = Measure(mesh);
  const Mesh before = mesh;
  const SmoothStats stats = Smooth(&mesh, std::vector<uint8_t>(mesh.nverts(), 1));
  std::printf("tilted jittered hex box: min SJ %.4f -> %.4f\n", stats.min_before, stats.min_after);
  int slid = 0;
  for (Id v = 0; v < mesh.nverts(); ++v) {
    bool moved = false;
    for (int k = 0; k < 3; ++k) {
      moved = moved || mesh.coords[3 * v + k] != before.coords[3 * v + k];
      if (axes[v] & (1 << k)) continue;
      // Box coordinate k (rotated back) is still on its face.
      double x = 0;
      for (int r = 0; r < 3; ++r) x += rot[r][k] * mesh.coords[3 * v + r];
      EXPECT_NEAR(x, box.coords[3 * v + k], 1e-13 * n) << v;
    }
    slid += axes[v] != 7 && moved;
  }
  EXPECT_GT(slid, 0);
  EXPECT_NEAR(Measure(mesh), volume, 1e-12 * volume);
  EXPECT_GT(stats.min_after, 0.5);
  EXPECT_OK(CheckValid(mesh));
}

TEST(SmoothHexTest, RandomVoxelShapesKeepTheirVolume) {
  // Holes, non-convex corners, and edges and vertices where voxels touch without sharing a face.
  for (uint64_t seed = 1; seed <= 6; ++seed) {
    SCOPED_TRACE(seed);
    const int n = 7;
    std::mt19937_64 rng(seed);
    std::vector<uint8_t> mask(n * n * n);
    for (uint8_t& m : mask) m = rng() % 10 < 7;
    Mesh mesh = Perturb(HexFromVoxels(n, n, n, mask), 0.2, seed);
    ASSERT_GT(MinQuality(mesh), 0);
    const double volume = Measure(mesh);
    const SmoothStats stats = Smooth(&mesh, std::vector<uint8_t>(mesh.nverts(), 1));
    EXPECT_NEAR(Measure(mesh), volume, 1e-12 * volume);
    EXPECT_GE(stats.min_after, stats.min_before);
    EXPECT_GT(MinQuality(mesh), 0);
  }
}

TEST(SmoothHexTest, ReentrantEdgesSlideAndVolumeStays) {
  // An L-shaped block: the re-entrant edge is a straight feature edge between two planes.
  const int n = 6;
  std::vector<uint8_t> mask(n * n * n, 1);
  for (int k = 0; k < n; ++k) {
    for (int j = n / 2; j < n; ++j) {
      for (int i = n / 2; i < n; ++i) mask[i + n * (j + n * k)] = 0;
    }
  }
  Mesh mesh = Perturb(HexFromVoxels(n, n, n, mask), 0.2, 19);
  ASSERT_OK(CheckValid(mesh));
  const double volume = Measure(mesh);
  const Mesh before = mesh;
  const SmoothStats stats = Smooth(&mesh, std::vector<uint8_t>(mesh.nverts(), 1));
  std::printf("L-shaped hex block: min SJ %.4f -> %.4f\n", stats.min_before, stats.min_after);
  // Every node that started on x = 3 and y = 3 (the re-entrant edge) keeps both coordinates.
  for (Id v = 0; v < mesh.nverts(); ++v) {
    if (X(before, v) == n / 2 && Y(before, v) == n / 2) {
      EXPECT_EQ(X(mesh, v), n / 2) << v;
      EXPECT_EQ(Y(mesh, v), n / 2) << v;
    }
  }
  EXPECT_NEAR(Measure(mesh), volume, 1e-12 * volume);
  EXPECT_GT(stats.min_after, stats.min_before);
  EXPECT_OK(CheckValid(mesh));
}

TEST(SmoothHexTest, NodesOnACurvedBoundaryStay) {
  const int nr = 3, nt = 24, nz = 4;
  Mesh mesh = HexRing(nr, nt, nz, 1.0, 2.0, 1.5, 0.3);  // a barrel: the walls are curved both ways
  ASSERT_OK(CheckValid(mesh));
  mesh = Perturb(mesh, 0.03, 9);
  const std::vector<uint8_t> boundary = BoundaryFlags(mesh);
  const Mesh before = mesh;
  const SmoothStats stats = Smooth(&mesh, std::vector<uint8_t>(mesh.nverts(), 1));
  std::printf("hex barrel: min SJ %.4f -> %.4f\n", stats.min_before, stats.min_after);
  int moved = 0;
  for (Id v = 0; v < mesh.nverts(); ++v) {
    const int i = v % (nr + 1), k = v / ((nr + 1) * nt);
    if (i == 0 || i == nr) {  // on a wall
      for (int d = 0; d < 3; ++d) EXPECT_EQ(mesh.coords[3 * v + d], before.coords[3 * v + d]) << v;
    } else if (k == 0 || k == nz) {  // on a flat end: in its plane
      EXPECT_EQ(Z(mesh, v), Z(before, v)) << v;
    }
    moved += !boundary[v] && (X(mesh, v) != X(before, v) || Y(mesh, v) != Y(before, v));
  }
  EXPECT_GT(moved, 0);
  EXPECT_GT(stats.min_after, stats.min_before);
  EXPECT_OK(CheckValid(mesh));
}

TEST(SmoothHexTest, RuledWallsSlideAlongTheirLines) {
  // A cylinder shell: wall nodes may slide along the straight vertical lines of the faceted wall; the
  // circles where walls meet the flat ends have three planes and stay.
  const int nr = 3, nt = 24, nz = 4;
  Mesh mesh = HexRing(nr, nt, nz, 1.0, 2.0, 2.0, 0.0);
  std::vector<uint8_t> axial(mesh.nverts(), 0);
  for (Id v = 0; v < mesh.nverts(); ++v) {
    const int i = v % (nr + 1), k = v / ((nr + 1) * nt);
    axial[v] = (i == 0 || i == nr) && k != 0 && k != nz ? 4 : 0;
  }
  Jitter3(&mesh, axial, 0.15, 29);
  const double volume = Measure(mesh);
  const Mesh before = mesh;
  const SmoothStats stats = Smooth(&mesh, std::vector<uint8_t>(mesh.nverts(), 1));
  std::printf("hex cylinder shell, jittered walls: min SJ %.4f -> %.4f\n", stats.min_before, stats.min_after);
  int slid = 0;
  for (Id v = 0; v < mesh.nverts(); ++v) {
    const int i = v % (nr + 1), k = v / ((nr + 1) * nt);
    if (i != 0 && i != nr) continue;
    EXPECT_EQ(X(mesh, v), X(before, v)) << v;
    EXPECT_EQ(Y(mesh, v), Y(before, v)) << v;
    if (k == 0 || k == nz) {
      EXPECT_EQ(Z(mesh, v), Z(before, v)) << v;
    }
    slid += Z(mesh, v) != Z(before, v);
  }
  EXPECT_GT(slid, 0);
  EXPECT_NEAR(Measure(mesh), volume, 1e-12 * volume);
  EXPECT_GT(stats.min_after, stats.min_before);
  EXPECT_OK(CheckValid(mesh));
}

TEST(SmoothHexTest, UnstructuredMeshIsUntangled) {
  Mesh mesh = Extrude(SplitTriangles(8, 8), 4);
  ASSERT_OK(CheckValid(mesh));
  std::vector<uint8_t> axes = InteriorFree(mesh);
  for (uint8_t& a : axes) a = a ? 7 : 0;
  Jitter3(&mesh, axes, 0.15, 23);
  const int64_t inverted = InvertedCells(mesh);
  ASSERT_GT(inverted, 0);
  const double volume = Measure(mesh);
  const SmoothStats stats = Smooth(&mesh, std::vector<uint8_t>(mesh.nverts(), 1));
  std::printf("extruded split triangles (%lld hexes, %lld inverted): min SJ %.4f -> %.4f, %d + %d sweeps, %lld moves\n",
              static_cast<long long>(mesh.ncells()), static_cast<long long>(inverted), stats.min_before,
              stats.min_after, stats.laplacian_sweeps, stats.optimize_sweeps, static_cast<long long>(stats.moves));
  EXPECT_GT(stats.min_after, 0.3);
  EXPECT_NEAR(Measure(mesh), volume, 1e-12 * volume);
  EXPECT_OK(CheckValid(mesh));
}

TEST(SmoothHexTest, Deterministic) {
  const Mesh input = Perturb(HexGrid(10, 10, 10), 0.25, 17);
  std::vector<uint8_t> free(input.nverts(), 1);
  Mesh a = input, b = input;
  const SmoothStats sa = Smooth(&a, free), sb = Smooth(&b, free);
  EXPECT_EQ(a.coords, b.coords);
  EXPECT_EQ(sa.moves, sb.moves);
  EXPECT_EQ(sa.min_after, sb.min_after);
}

TEST(SmoothHexTest, ValidNeighbourhoodsStayValid) {
  for (uint64_t seed = 1; seed <= 6; ++seed) {
    SCOPED_TRACE(seed);
    Mesh mesh = Perturb(HexGrid(8, 8, 8), 0.24, seed);
    ASSERT_OK(CheckValid(mesh));
    std::mt19937_64 rng(seed);
    std::vector<uint8_t> free(mesh.nverts());
    for (uint8_t& f : free) f = rng() % 2;
    SmoothOptions options;
    options.optimize_below = seed % 2 ? 0.5 : 1.0;  // 1.0: the optimiser visits every free node
    options.optimize_sweeps = seed % 3 ? 20 : 0;    // 0: Laplacian alone
    const double volume = Measure(mesh);
    const SmoothStats stats = Smooth(&mesh, free, options);
    EXPECT_OK(CheckValid(mesh));
    EXPECT_GE(stats.min_after, stats.min_before);
    EXPECT_NEAR(Measure(mesh), volume, 1e-12 * volume);
  }
}

TEST(SmoothHexTest, DISABLED_Benchmark50x50x50) {
  Mesh mesh = Perturb(HexGrid(50, 50, 50), 0.25, 1);
  const std::vector<uint8_t> free = InteriorFree(mesh);
  const auto start = std::chrono::steady_clock::now();
  const SmoothStats stats = Smooth(&mesh, free);
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  std::printf("50^3 hex perturbed (0.25), %lld free nodes: %.1f ms, min SJ %.4f -> %.4f, %d + %d sweeps, %lld moves\n",
              static_cast<long long>(std::count(free.begin(), free.end(), 1)), ms, stats.min_before, stats.min_after,
              stats.laplacian_sweeps, stats.optimize_sweeps, static_cast<long long>(stats.moves));
  EXPECT_GT(stats.min_after, 0.5);
}

}  // namespace
}  // namespace meshadapt::core
