// SPDX-License-Identifier: Apache-2.0
#include "core/smooth.h"

#include <algorithm>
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

using ::meshadapt::testing::Measure;
using ::meshadapt::testing::Perturb;
using ::meshadapt::testing::QuadGrid;

double X(const Mesh& m, Id v) { return m.coords[3 * v]; }
double Y(const Mesh& m, Id v) { return m.coords[3 * v + 1]; }

double MinQuality(const Mesh& m) { return Summarize(ScaledJacobians(m)).min; }

std::vector<uint8_t> BoundaryFlags(const Mesh& m) {
  std::vector<uint8_t> on(m.nverts(), 0);
  const std::vector<Id> facet2opp = BuildFacetAdjacency(m).value();
  Id fv[2];
  for (Id f = 0; f < static_cast<Id>(facet2opp.size()); ++f) {
    if (facet2opp[f] != kNone) continue;
    FacetVerts(m, f, fv);
    on[fv[0]] = on[fv[1]] = 1;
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

TEST(SmoothTest, WrongFlagCountOrHexMeshChangesNothing) {
  Mesh quad = Perturb(QuadGrid(5, 5), 0.2, 1);
  const Mesh quad_before = quad;
  Smooth(&quad, std::vector<uint8_t>(3, 1));
  EXPECT_EQ(quad, quad_before);

  Mesh hex = Perturb(testing::HexGrid(3, 3, 3), 0.2, 1);
  const Mesh hex_before = hex;
  const SmoothStats stats = Smooth(&hex, std::vector<uint8_t>(hex.nverts(), 1));
  EXPECT_EQ(hex, hex_before);
  EXPECT_EQ(stats.min_before, stats.min_after);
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

}  // namespace
}  // namespace meshadapt::core
