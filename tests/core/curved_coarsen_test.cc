// SPDX-License-Identifier: Apache-2.0
// Coarsening on curved and noisy boundaries (issue 12): the boundary model lets chords and sheets end on
// and run along smooth boundary parts, moved nodes go back onto the input boundary, and every result stays
// within hausd of it. Figures are the measured ones less at most 5 points.
#include <cmath>
#include <cstdio>
#include <string>
#include <utility>

#include "core/adjacency.h"
#include "core/coarsen.h"
#include "core/quality.h"
#include "gtest/gtest.h"
#include "tests/testing/coarsen_checks.h"
#include "tests/testing/gmsh_meshes.h"
#include "tests/testing/mesh_builders.h"

namespace meshadapt::core {
namespace {

using testing::CoarsenIn;
using testing::Drop;
using testing::MeetsCoarsenGuarantees;
using testing::Selected;

constexpr auto Box = testing::BoxRegion;

// The guarantees plus what the issue asks of every curved result: the deviation within hausd, the corners
// kept, and quality (0.3 for quads / 0.2 for hexes, or half the input's minimum).
void ExpectCurvedGuarantees(const Mesh& mesh, const Region& region, const CoarsenResult& r) {
  EXPECT_TRUE(MeetsCoarsenGuarantees(mesh, r.mesh, Selected(mesh, region)));
  const CoarsenDiagnostics& d = r.diagnostics;
  EXPECT_LE(d.boundary.max_deviation_ratio, 1.0);
  EXPECT_EQ(d.boundary.corners_kept, d.boundary.corners);
  EXPECT_EQ(d.boundary.feature_nodes_kept, d.boundary.feature_nodes);
  const double floor = std::min(mesh.cell_type == CellType::kQuad4 ? 0.3 : 0.2, 0.5 * d.min_scaled_jacobian_before);
  EXPECT_GE(d.min_scaled_jacobian_after, floor);
}

// A structured ring (polar grid 32 x 256, radii 1 and 2): a box through the wall (both circles), and one
// touching the outer circle only. Measured: -74.9% and -73.2%, local simplification merging wall nodes
// along the circles (78 -> 38 wall nodes in the first box); -53.7% and -56.2% while it kept boundary nodes
// (the dual pass won), 0% before the model.
TEST(CurvedCoarsenTest, QuadRingBoxThroughTheWallAndOnOneWall) {
  const Mesh mesh = testing::QuadRing(32, 256, 1.0, 2.0);
  const Region wall = Box(0.3, -0.6, -1, 2.2, 0.6, 1);
  const CoarsenResult a = CoarsenIn(mesh, wall);
  ExpectCurvedGuarantees(mesh, wall, a);
  EXPECT_GE(Drop(a.diagnostics), 0.70);
  {
    // The wall nodes in the box: local simplification merges them along the circles too.
    int64_t before = 0, after = 0;
    for (const auto& [m, count] : {std::pair{&mesh, &before}, std::pair{&a.mesh, &after}}) {
      const std::vector<Id> facet2opp = BuildFacetAdjacency(*m).value();
      std::vector<uint8_t> on(m->nverts(), 0);
      for (Id f = 0; f < static_cast<Id>(facet2opp.size()); ++f) {
        if (facet2opp[f] != kNone) continue;
        Id fv[2];
        FacetVerts(*m, f, fv);
        for (Id v : fv) {
          const double x = m->coords[3 * static_cast<int64_t>(v)], y = m->coords[3 * static_cast<int64_t>(v) + 1];
          on[v] = x >= 0.3 && x <= 2.2 && y >= -0.6 && y <= 0.6;
        }
      }
      *count = std::count(on.begin(), on.end(), 1);
    }
    std::string methods;
    for (const std::string& s : a.diagnostics.level_methods) methods += s + " ";
    std::printf(
        "ring wall box: %lld -> %lld (-%.1f%%), methods %s, wall nodes in the box %lld -> %lld, deviation %.3g of "
        "hausd, min SJ %.2f\n",
        static_cast<long long>(a.diagnostics.region_cells_before), static_cast<long long>(a.diagnostics.region_cells_after),
        100 * Drop(a.diagnostics), methods.c_str(), static_cast<long long>(before), static_cast<long long>(after),
        a.diagnostics.boundary.max_deviation_ratio, a.diagnostics.min_scaled_jacobian_after);
    for (const std::string& n : a.diagnostics.notes) std::printf("  %s\n", n.c_str());
    EXPECT_EQ(before, 78);
    EXPECT_LE(after, 42);  // measured 38
  }
  const Region outer = Box(1.3, -0.6, -1, 2.2, 0.6, 1);
  const CoarsenResult b = CoarsenIn(mesh, outer);
  ExpectCurvedGuarantees(mesh, outer, b);
  std::printf("ring outer box: %lld -> %lld (-%.1f%%), deviation %.3g of hausd, min SJ %.2f\n",
              static_cast<long long>(b.diagnostics.region_cells_before),
              static_cast<long long>(b.diagnostics.region_cells_after), 100 * Drop(b.diagnostics),
              b.diagnostics.boundary.max_deviation_ratio, b.diagnostics.min_scaled_jacobian_after);
  EXPECT_GE(Drop(b.diagnostics), 0.69);
  // The area changes only by what the chords cut off the circles (well inside the hausd band).
  EXPECT_NEAR(a.diagnostics.boundary.measure_after, a.diagnostics.boundary.measure_before,
              1e-3 * a.diagnostics.boundary.measure_before);
}

// A tighter hausd backs out what the default accepts (local simplification wins both: measured -72.9% at
// 1e-4, deviation 6.9e-5, against -74.9%, deviation 8.9e-4); a feature angle over 180 is refused.
TEST(CurvedCoarsenTest, HausdIsAnUpperBound) {
  const Mesh mesh = testing::QuadRing(32, 256, 1.0, 2.0);
  CoarsenOptions options;
  options.region = Box(0.3, -0.6, -1, 2.2, 0.6, 1);
  options.hausd = 1e-4;
  const CoarsenResult r = Coarsen(mesh, options).value();
  EXPECT_LE(r.diagnostics.boundary.max_deviation, 1e-4);
  EXPECT_TRUE(MeetsCoarsenGuarantees(mesh, r.mesh, Selected(mesh, options.region)));
  CoarsenOptions loose_options = options;
  loose_options.hausd = 0;
  const CoarsenResult loose = Coarsen(mesh, loose_options).value();
  std::printf("hausd 1e-4: -%.1f%% (deviation %.3g), default: -%.1f%% (deviation %.3g)\n", 100 * Drop(r.diagnostics),
              r.diagnostics.boundary.max_deviation, 100 * Drop(loose.diagnostics), loose.diagnostics.boundary.max_deviation);
  EXPECT_GT(loose.diagnostics.boundary.max_deviation, 1e-4);
  EXPECT_LT(Drop(r.diagnostics), Drop(loose.diagnostics));
  options.feature_angle_deg = 200;
  EXPECT_FALSE(Coarsen(mesh, options).ok());
}

// Grids whose boundary nodes sit 1e-6 of the size off their line / plane coarsen like the exact grids
// (within 5 points). Measured: quads -74.4% (exact -74.8%; -65.5% both while local simplification kept
// boundary nodes), hex corner box -79.3% (exact -77.5%).
TEST(CurvedCoarsenTest, NoisyGridsCoarsenLikeExactOnes) {
  {
    const Mesh exact = testing::QuadGrid(64, 64);
    const Mesh noisy = testing::PerturbBoundaryNormal(exact, 1e-6 * 64, 3);
    const Region box = Box(-1, 16, -1, 32, 48, 1);
    const CoarsenResult e = CoarsenIn(exact, box), n = CoarsenIn(noisy, box);
    ExpectCurvedGuarantees(noisy, box, n);
    std::printf("noisy quad grid: -%.1f%% (exact -%.1f%%), deviation %.3g of hausd, min SJ %.2f\n",
                100 * Drop(n.diagnostics), 100 * Drop(e.diagnostics), n.diagnostics.boundary.max_deviation_ratio,
                n.diagnostics.min_scaled_jacobian_after);
    EXPECT_GE(Drop(n.diagnostics), 0.70);
    EXPECT_NEAR(Drop(n.diagnostics), Drop(e.diagnostics), 0.05);
  }
  {
    const Mesh exact = testing::HexGrid(24, 24, 24);
    const Mesh noisy = testing::PerturbBoundaryNormal(exact, 1e-6 * 24, 3);
    const Region box = Box(-1, -1, -1, 12, 12, 12);
    const CoarsenResult e = CoarsenIn(exact, box), n = CoarsenIn(noisy, box);
    ExpectCurvedGuarantees(noisy, box, n);
    EXPECT_GE(Drop(n.diagnostics), 0.74);
    EXPECT_NEAR(Drop(n.diagnostics), Drop(e.diagnostics), 0.05);
  }
}

// An extruded ring (12 x 96 x 8 hexes): boxes through the wall (lower half) and on the outer wall. Measured
// -50.9% and -37.0% (0% before the boundary model; -25.1% / -19.5% before the staircase steps a box cuts
// out of the polar grid were trimmed, see hex_region_test.cc): the circles at the ends are feature curves,
// sheets run along the cylinders.
TEST(CurvedCoarsenTest, HexRingBoxesOnTheCurvedWalls) {
  const Mesh mesh = testing::HexRing(12, 96, 8, 1.0, 2.0, 0.1);
  const Region wall = Box(0.3, -0.6, -1, 2.2, 0.6, 0.45);
  const CoarsenResult a = CoarsenIn(mesh, wall);
  ExpectCurvedGuarantees(mesh, wall, a);
  EXPECT_GE(Drop(a.diagnostics), 0.46);
  const Region outer = Box(1.3, -0.6, 0.15, 2.2, 0.6, 0.65);
  const CoarsenResult b = CoarsenIn(mesh, outer);
  ExpectCurvedGuarantees(mesh, outer, b);
  EXPECT_GE(Drop(b.diagnostics), 0.33);
}

// The same ring, regions along the polar grid (no staircase): a sector through the wall (both cylinders
// and the bottom annulus) and the outer half of a sector (one curved wall). Measured -63.0% and -67.4%.
TEST(CurvedCoarsenTest, HexRingSectors) {
  const int nr = 12, nt = 96, nz = 8;
  const Mesh mesh = testing::HexRing(nr, nt, nz, 1.0, 2.0, 0.1);
  for (const int i0 : {0, 6}) {
    Region r;
    r.kind = Region::Kind::kCells;
    for (int k = 0; k < 4; ++k) {
      for (int j = 0; j < 24; ++j) {
        for (int i = i0; i < nr; ++i) r.cells.push_back(i + nr * (j + nt * k));
      }
    }
    SCOPED_TRACE(i0);
    const CoarsenResult res = CoarsenIn(mesh, r);
    ExpectCurvedGuarantees(mesh, r, res);
    EXPECT_GE(Drop(res.diagnostics), i0 == 0 ? 0.58 : 0.62);
  }
}

TEST(CurvedCoarsenTest, Deterministic) {
  const Mesh mesh = testing::PerturbBoundaryNormal(testing::QuadRing(16, 128, 1.0, 2.0), 1e-6, 5);
  const Region box = Box(0.3, -0.6, -1, 2.2, 0.6, 1);
  EXPECT_EQ(CoarsenIn(mesh, box).mesh, CoarsenIn(mesh, box).mesh);
}

// gmsh parts with curved walls, meshed in the test: a 5-block O-grid ("butterfly") pipe, radius 1, 12672 hexes
// extruded in 24 layers; and a flange with its hub (an L-shaped profile, r 1..2) revolved about z, 18432
// hexes. Boxes touching the curved walls. Measured (one level): pipe -49.2% (1056 -> 536) and -43.1%
// (392 -> 223); flange -41.4% (1046 -> 613) and -48.6% (494 -> 254). Also with `meshadapt coarsen --box`.
const char kOGridPipe[] =
    "R = 1; a = 0.4; n = 12; m = 8; L = 3;\n"
    "Point(1) = {0, 0, 0};\n"
    "Point(2) = {a, a, 0}; Point(3) = {-a, a, 0}; Point(4) = {-a, -a, 0}; Point(5) = {a, -a, 0};\n"
    "c = R / Sqrt(2);\n"
    "Point(6) = {c, c, 0}; Point(7) = {-c, c, 0}; Point(8) = {-c, -c, 0}; Point(9) = {c, -c, 0};\n"
    "Line(1) = {2, 3}; Line(2) = {3, 4}; Line(3) = {4, 5}; Line(4) = {5, 2};\n"
    "Circle(5) = {6, 1, 7}; Circle(6) = {7, 1, 8}; Circle(7) = {8, 1, 9}; Circle(8) = {9, 1, 6};\n"
    "Line(9) = {2, 6}; Line(10) = {3, 7}; Line(11) = {4, 8}; Line(12) = {5, 9};\n"
    "Curve Loop(1) = {1, 2, 3, 4}; Plane Surface(1) = {1};\n"
    "Curve Loop(2) = {9, 5, -10, -1}; Plane Surface(2) = {2};\n"
    "Curve Loop(3) = {10, 6, -11, -2}; Plane Surface(3) = {3};\n"
    "Curve Loop(4) = {11, 7, -12, -3}; Plane Surface(4) = {4};\n"
    "Curve Loop(5) = {12, 8, -9, -4}; Plane Surface(5) = {5};\n"
    "Transfinite Curve{1:8} = n + 1; Transfinite Curve{9:12} = m + 1;\n"
    "Transfinite Surface{1:5}; Recombine Surface{1:5};\n"
    "out[] = Extrude {0, 0, L} { Surface{1:5}; Layers{24}; Recombine; };\n"
    "Physical Volume(1) = {1:5};\n";
const char kRevolvedFlange[] =
    "Point(1) = {1, 0, 0}; Point(2) = {2, 0, 0}; Point(3) = {2, 0, 0.4}; Point(4) = {1.4, 0, 0.4};\n"
    "Point(5) = {1.4, 0, 1.4}; Point(6) = {1, 0, 1.4}; Point(7) = {1, 0, 0.4};\n"
    "Line(1) = {1, 2}; Line(2) = {2, 3}; Line(3) = {3, 4}; Line(4) = {4, 7}; Line(5) = {7, 1};\n"
    "Line(6) = {4, 5}; Line(7) = {5, 6}; Line(8) = {6, 7};\n"
    "Curve Loop(1) = {1, 2, 3, 4, 5}; Plane Surface(1) = {1};\n"
    "Curve Loop(2) = {-4, 6, 7, 8}; Plane Surface(2) = {2};\n"
    "Transfinite Curve{1} = 17; Transfinite Curve{3} = 11; Transfinite Curve{4, 7} = 7;\n"
    "Transfinite Curve{2, 5} = 7; Transfinite Curve{6, 8} = 17;\n"
    "Transfinite Surface{1} = {1, 2, 3, 7}; Transfinite Surface{2};\n"
    "Recombine Surface{1, 2};\n"
    "s[] = {1, 2};\n"
    "For q In {0:3}\n"
    "  out[] = Extrude {{0, 0, 1}, {0, 0, 0}, Pi / 2} { Surface{s[]}; Layers{24}; Recombine; };\n"
    "  s[] = {out[0], out[7]};\n"
    "EndFor\n"
    "Physical Volume(1) = {1:8};\n";

TEST(CurvedCoarsenTest, GmshOGridPipeAndRevolvedFlange) {
  struct Case {
    const char* name;
    const char* geo;
    Region box;
    double drop;
  };
  const Case cases[] = {
      {"ogrid_pipe", kOGridPipe, Box(0.45, -0.45, 0.5, 1.1, 0.45, 2.5), 0.44},
      {"ogrid_pipe", kOGridPipe, Box(0.6, -0.3, 0.6, 1.1, 0.3, 2.4), 0.38},
      {"revolved_flange", kRevolvedFlange, Box(1.0, -0.5, 0, 2.1, 0.5, 0.45), 0.36},
      {"revolved_flange", kRevolvedFlange, Box(1.3, -0.4, 0, 2.1, 0.4, 0.45), 0.43},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    const absl::StatusOr<Mesh> mesh = testing::MeshWithGmsh(c.name, c.geo, 3);
    ASSERT_TRUE(mesh.ok()) << mesh.status();
    const CoarsenResult r = CoarsenIn(*mesh, c.box);
    ExpectCurvedGuarantees(*mesh, c.box, r);
    EXPECT_GT(r.diagnostics.boundary.smooth_parts, 0);
    std::printf("[ figures ] %s: region %lld -> %lld (-%.1f%%), deviation / hausd %.2f, min SJ %.2f\n", c.name,
                static_cast<long long>(r.diagnostics.region_cells_before),
                static_cast<long long>(r.diagnostics.region_cells_after), 100 * Drop(r.diagnostics),
                r.diagnostics.boundary.max_deviation_ratio, r.diagnostics.min_scaled_jacobian_after);
    EXPECT_GE(Drop(r.diagnostics), c.drop);
  }
}

}  // namespace
}  // namespace meshadapt::core
