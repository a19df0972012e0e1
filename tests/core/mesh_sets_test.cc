// SPDX-License-Identifier: Apache-2.0
// Blocks, side sets and node sets: validation, the Gmsh lower-cell form, and carrying them through
// coarsening (every set kept non-empty and consistent with the output).
#include "core/mesh_sets.h"

#include <cmath>
#include <iostream>
#include <memory>
#include <numeric>

#include "core/adjacency.h"
#include "core/coarsen.h"
#include "core/region.h"
#include "core/size_coarsen.h"
#include "core/size_field.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "tests/testing/coarsen_checks.h"
#include "tests/testing/mesh_builders.h"
#include "tests/testing/set_checks.h"
#include "tests/testing/size_checks.h"
#include "tests/testing/status_matchers.h"

namespace meshadapt::core {
namespace {

using ::meshadapt::testing::MeetsCoarsenGuarantees;
using ::meshadapt::testing::MeetsSetGuarantees;
using ::meshadapt::testing::NodeSetWhere;
using ::meshadapt::testing::SideSetWhere;
using ::meshadapt::testing::StatusIs;
using P = std::array<double, 3>;

bool Near(double a, double b) { return std::abs(a - b) < 1e-9; }

Region Box(double x0, double y0, double z0, double x1, double y1, double z1) {
  Region r;
  r.kind = Region::Kind::kBox;
  r.lo = {x0, y0, z0};
  r.hi = {x1, y1, z1};
  return r;
}

// 32 x 32 quads, blocks 1 (x < 16) and 2, three side sets and two node sets.
struct Fixture {
  Mesh mesh;
  MeshSets sets;
};

Fixture QuadFixture() {
  Fixture f;
  f.mesh = testing::QuadGrid(32, 32);
  testing::SplitBlocks(&f.mesh, 16.0, 1, 2);
  f.sets.block_names = {{1, "steel"}, {2, "rubber"}};
  f.sets.side_sets.push_back(SideSetWhere(f.mesh, 1, "bottom", [](const P& c) { return Near(c[1], 0); }));
  f.sets.side_sets.push_back(SideSetWhere(f.mesh, 2, "right", [](const P& c) { return Near(c[0], 32); }));
  f.sets.side_sets.push_back(
      SideSetWhere(f.mesh, 3, "top_left", [](const P& c) { return Near(c[1], 32) && c[0] < 10; }));
  f.sets.node_sets.push_back(NodeSetWhere(f.mesh, 1, "left_edge", [](const P& x) { return Near(x[0], 0); }));
  f.sets.node_sets.push_back(NodeSetWhere(f.mesh, 2, "probes", [](const P& x) {
    return (Near(x[0], 32) && Near(x[1], 0)) || (Near(x[0], 16) && Near(x[1], 16)) || (Near(x[0], 12) && Near(x[1], 1));
  }));
  return f;
}

// 12^3 hexes, blocks 1 (x < 6) and 2, three side sets and two node sets.
Fixture HexFixture() {
  Fixture f;
  f.mesh = testing::HexGrid(12, 12, 12);
  testing::SplitBlocks(&f.mesh, 6.0, 1, 2);
  f.sets.block_names = {{1, "core"}, {2, "shell"}};
  f.sets.side_sets.push_back(SideSetWhere(f.mesh, 10, "bottom", [](const P& c) { return Near(c[2], 0); }));
  f.sets.side_sets.push_back(SideSetWhere(f.mesh, 11, "top", [](const P& c) { return Near(c[2], 12); }));
  f.sets.side_sets.push_back(
      SideSetWhere(f.mesh, 12, "left_front", [](const P& c) { return Near(c[0], 0) && c[1] < 6; }));
  f.sets.node_sets.push_back(
      NodeSetWhere(f.mesh, 20, "edge", [](const P& x) { return Near(x[0], 0) && Near(x[1], 0); }));
  f.sets.node_sets.push_back(NodeSetWhere(f.mesh, 21, "probes", [](const P& x) {
    return (Near(x[0], 12) && Near(x[1], 12) && Near(x[2], 12)) || (Near(x[0], 6) && Near(x[1], 6) && Near(x[2], 6));
  }));
  return f;
}

absl::StatusOr<CoarsenResult> CoarsenWithSets(const Fixture& f, const Region& region, int levels = 1,
                                              CoarsenOptions::QuadMethod method = CoarsenOptions::QuadMethod::kAuto) {
  CoarsenOptions options;
  options.region = region;
  options.levels = levels;
  options.sets = f.sets;
  options.quad_method = method;
  return Coarsen(f.mesh, options);
}

// Every cell of block 1 on the x <= split side and of block 2 on the other: the interface is intact.
void ExpectInterface(const Mesh& mesh, double split) {
  for (Id c = 0; c < mesh.ncells(); ++c) {
    for (int i = 0; i < mesh.verts_per_cell(); ++i) {
      const double x = mesh.coords[3 * static_cast<int64_t>(mesh.cell(c)[i])];
      if (mesh.cell_blocks[c] == 1) {
        ASSERT_LE(x, split + 1e-12) << "cell " << c;
      } else {
        ASSERT_GE(x, split - 1e-12) << "cell " << c;
      }
    }
  }
}

TEST(MeshSetsTest, FixturesAreValid) {
  for (const Fixture& f : {QuadFixture(), HexFixture()}) {
    EXPECT_OK(ValidateSets(f.mesh, f.sets));
    for (const SideSet& s : f.sets.side_sets) EXPECT_GT(s.size(), 0) << s.name;
    for (const NodeSet& s : f.sets.node_sets) EXPECT_GT(s.size(), 0) << s.name;
  }
}

TEST(MeshSetsTest, ValidateNamesTheBadEntry) {
  const Fixture f = QuadFixture();
  MeshSets bad = f.sets;
  bad.side_sets[0].cells.push_back(16 + 32 * 16);  // an interior cell's facet
  bad.side_sets[0].local_facets.push_back(0);
  EXPECT_THAT(ValidateSets(f.mesh, bad), StatusIs(absl::StatusCode::kInvalidArgument,
                                                  "is not on the mesh boundary"));
  bad = f.sets;
  bad.side_sets[1].cells.push_back(bad.side_sets[1].cells[0]);
  bad.side_sets[1].local_facets.push_back(bad.side_sets[1].local_facets[0]);
  EXPECT_THAT(ValidateSets(f.mesh, bad), StatusIs(absl::StatusCode::kInvalidArgument, "twice"));
  bad = f.sets;
  bad.node_sets[0].nodes.push_back(f.mesh.nverts());
  EXPECT_THAT(ValidateSets(f.mesh, bad),
              StatusIs(absl::StatusCode::kInvalidArgument, "out of range"));
  CoarsenOptions options;
  options.region = Box(8, 8, 0, 24, 24, 0);
  options.sets = bad;
  EXPECT_THAT(Coarsen(f.mesh, options), StatusIs(absl::StatusCode::kInvalidArgument, "out of range"));
}

TEST(MeshSetsTest, LowerCellRoundTrip) {
  for (const Fixture& f : {QuadFixture(), HexFixture()}) {
    PhysicalNames names;
    LowerDimCells lower = LowerCellsFromSets(f.mesh, f.sets, &names);
    // An interface line / face (not on the boundary) and an untagged cell are no set: they stay lower cells.
    const Id interior[4] = {f.mesh.cell(0)[1], f.mesh.cell(0)[2], f.mesh.cell(0)[6 % f.mesh.verts_per_cell()],
                            f.mesh.cell(0)[5 % f.mesh.verts_per_cell()]};
    const LowerCellType facet = f.mesh.cell_type == CellType::kHex8 ? LowerCellType::kQuad : LowerCellType::kLine;
    lower.Add(facet, interior, 99);
    lower.Add(LowerCellType::kVertex, interior, 0);
    LowerDimCells rest;
    const MeshSets back = SetsFromLowerCells(f.mesh, lower, names, &rest);
    EXPECT_EQ(back, f.sets);
    EXPECT_EQ(rest.ncells(), 2);
  }
}

TEST(MeshSetsTest, QuadBoxesKeepEverySet) {
  const Fixture f = QuadFixture();
  // Interior, touching the bottom (through the interface), and the whole mesh.
  for (const Region& region : {Box(8, 8, 0, 24, 24, 0), Box(6, 0, 0, 26, 14, 0), Box(-1, -1, 0, 33, 33, 0)}) {
    for (int levels : {1, 2}) {
      SCOPED_TRACE(::testing::Message() << region.lo[0] << "," << region.lo[1] << " levels " << levels);
      const absl::StatusOr<CoarsenResult> r = CoarsenWithSets(f, region, levels);
      ASSERT_OK(r);
      EXPECT_LT(r->mesh.ncells(), f.mesh.ncells());
      EXPECT_TRUE(MeetsCoarsenGuarantees(f.mesh, r->mesh, SelectRegion(f.mesh, region).value()));
      EXPECT_TRUE(MeetsSetGuarantees(f.mesh, f.sets, *r));
      ExpectInterface(r->mesh, 16.0);
      ASSERT_EQ(r->diagnostics.side_sets.size(), 3u);
      EXPECT_EQ(r->diagnostics.side_sets[0].name, "bottom");
      EXPECT_EQ(r->diagnostics.side_sets[0].before, 32);
      EXPECT_EQ(r->diagnostics.blocks[0].name, "steel");
      EXPECT_EQ(r->diagnostics.blocks[0].before, 16 * 32);
    }
  }
}

TEST(MeshSetsTest, SetsAwayFromTheRegionAreUnchanged) {
  const Fixture f = QuadFixture();
  const absl::StatusOr<CoarsenResult> r = CoarsenWithSets(f, Box(8, 8, 0, 24, 24, 0));
  ASSERT_OK(r);
  ASSERT_LT(r->mesh.ncells(), f.mesh.ncells());
  for (size_t s = 0; s < f.sets.side_sets.size(); ++s) EXPECT_EQ(r->sets.side_sets[s].size(), f.sets.side_sets[s].size());
  EXPECT_EQ(r->sets.node_sets[0].size(), f.sets.node_sets[0].size());
  EXPECT_TRUE(MeetsSetGuarantees(f.mesh, f.sets, *r));
}

TEST(MeshSetsTest, BoundaryCoarseningMergesSetFacets) {
  const Fixture f = QuadFixture();
  // Whichever method wins (local simplification merges boundary nodes of the bottom too, with the boundary
  // model), the bottom set's facets are merged.
  const absl::StatusOr<CoarsenResult> r = CoarsenWithSets(f, Box(6, 0, 0, 26, 14, 0), 2);
  ASSERT_OK(r);
  EXPECT_TRUE(MeetsSetGuarantees(f.mesh, f.sets, *r));
  EXPECT_THAT(r->diagnostics.level_methods, ::testing::Each("local"));
  const absl::StatusOr<CoarsenResult> dual =
      CoarsenWithSets(f, Box(6, 0, 0, 26, 14, 0), 2, CoarsenOptions::QuadMethod::kDual);
  ASSERT_OK(dual);
  EXPECT_LT(r->mesh.ncells(), dual->mesh.ncells());
  EXPECT_LT(r->sets.side_sets[0].size(), dual->sets.side_sets[0].size());
  std::cout << "bottom facets 32 -> " << r->sets.side_sets[0].size() << " (dual pass alone "
            << dual->sets.side_sets[0].size() << "), cells " << r->mesh.ncells() << " (dual pass alone "
            << dual->mesh.ncells() << ")\n";
  // The bottom is coarsened: fewer, longer facets, still covering the whole edge y = 0.
  const SideSet& bottom = r->sets.side_sets[0];
  EXPECT_LT(bottom.size(), 32);
  double length = 0;
  for (Id k = 0; k < bottom.size(); ++k) {
    Id fv[2];
    FacetVerts(r->mesh, bottom.cells[k] * 4 + bottom.local_facets[k], fv);
    const double* a = &r->mesh.coords[3 * static_cast<int64_t>(fv[0])];
    const double* b = &r->mesh.coords[3 * static_cast<int64_t>(fv[1])];
    EXPECT_NEAR(a[1], 0, 1e-12);
    EXPECT_NEAR(b[1], 0, 1e-12);
    length += std::hypot(b[0] - a[0], b[1] - a[1]);
  }
  EXPECT_NEAR(length, 32.0, 1e-9);
}

// A set of one facet or one node in the coarsened strip along the boundary: it must never vanish.
TEST(MeshSetsTest, SmallSetsNeverVanish) {
  int64_t guarded = 0;
  for (int i = 6; i < 26; ++i) {
    Fixture f;
    f.mesh = testing::QuadGrid(32, 32);
    f.sets.side_sets.push_back(SideSetWhere(f.mesh, 1, "one", [i](const P& c) { return Near(c[1], 0) && Near(c[0], i + 0.5); }));
    f.sets.node_sets.push_back(NodeSetWhere(f.mesh, 2, "one", [i](const P& x) { return Near(x[1], 0) && Near(x[0], i); }));
    const absl::StatusOr<CoarsenResult> r = CoarsenWithSets(f, Box(4, 0, 0, 28, 14, 0), 2);
    ASSERT_OK(r);
    SCOPED_TRACE(i);
    EXPECT_TRUE(MeetsSetGuarantees(f.mesh, f.sets, *r));
    EXPECT_GE(r->sets.side_sets[0].size(), 1);
    EXPECT_EQ(r->sets.node_sets[0].size(), 1);
    guarded += r->diagnostics.set_guard_backouts;
  }
  RecordProperty("set_guard_backouts", static_cast<int>(guarded));
}

TEST(MeshSetsTest, HexBoxesKeepEverySet) {
  const Fixture f = HexFixture();
  for (const Region& region : {Box(2, 2, 2, 10, 10, 10), Box(2, 2, -1, 10, 10, 8), Box(-1, -1, -1, 13, 13, 13)}) {
    SCOPED_TRACE(::testing::Message() << region.lo[0] << "," << region.lo[2]);
    const absl::StatusOr<CoarsenResult> r = CoarsenWithSets(f, region);
    ASSERT_OK(r);
    EXPECT_LE(r->mesh.ncells(), f.mesh.ncells());
    EXPECT_TRUE(MeetsCoarsenGuarantees(f.mesh, r->mesh, SelectRegion(f.mesh, region).value()));
    EXPECT_TRUE(MeetsSetGuarantees(f.mesh, f.sets, *r));
    ExpectInterface(r->mesh, 6.0);
    ASSERT_EQ(r->diagnostics.blocks.size(), 2u);
    EXPECT_EQ(r->diagnostics.blocks[1].name, "shell");
  }
  const absl::StatusOr<CoarsenResult> r = CoarsenWithSets(f, Box(2, 2, 2, 10, 10, 10));
  ASSERT_OK(r);
  EXPECT_LT(r->mesh.ncells(), f.mesh.ncells());
}

TEST(MeshSetsTest, Deterministic) {
  const Fixture f = QuadFixture();
  const absl::StatusOr<CoarsenResult> a = CoarsenWithSets(f, Box(6, 0, 0, 26, 14, 0), 2);
  const absl::StatusOr<CoarsenResult> b = CoarsenWithSets(f, Box(6, 0, 0, 26, 14, 0), 2);
  ASSERT_OK(a);
  ASSERT_OK(b);
  EXPECT_EQ(a->sets, b->sets);
  EXPECT_EQ(a->mesh, b->mesh);
}

// Size-field runs (CoarsenToSize): the sets go through every level.

SizeField ThresholdTo(ThresholdField::Source source, double dist_min, double dist_max, double size_min,
                      double size_max) {
  return testing::MakeThreshold(source, {}, dist_min, dist_max, size_min, size_max);
}

// Threshold coarse (size_min) inside [lo, hi] and fine (size_max) from dist_max away: a box-shaped marked set.
SizeField ThresholdToBox(P lo, P hi, double dist_max, double size_in, double size_out) {
  SizeField field = ThresholdTo(ThresholdField::Source::kBox, 0, dist_max, size_in, size_out);
  field.threshold.lo = lo;
  field.threshold.hi = hi;
  return field;
}

// Coarsens f to `field` with its sets and checks every guarantee: Coarsen's (against the first level's
// region), the sets' (MeetsSetGuarantees, none empty), the diagnostics' counts, the block interface at
// `split`, and at least 80% of the coarsened cells within a factor of 2 of their target. Returns the result.
CoarsenResult ExpectSizedRunKeepsSets(const Fixture& f, const SizeField& field, double split, int levels = 4,
                                      double min_within_2x = 0.8) {
  std::vector<Id> identity(f.mesh.ncells());
  std::iota(identity.begin(), identity.end(), 0);
  const std::vector<uint8_t> first_region =
      MarkForCoarsening(f.mesh, TargetSizes(field, f.mesh, f.mesh, identity), CellSizes(f.mesh), {},
                        DefaultMarkOptions(f.mesh.cell_type));
  CoarsenOptions options;
  options.levels = levels;
  options.sets = f.sets;
  options.size_field = std::make_shared<SizeField>(field);
  absl::StatusOr<CoarsenResult> r = Coarsen(f.mesh, options);
  EXPECT_OK(r);
  if (!r.ok()) return {};
  const CoarsenDiagnostics& d = r->diagnostics;
  EXPECT_LT(r->mesh.ncells(), f.mesh.ncells());
  EXPECT_GE(d.levels_run, 1);
  EXPECT_TRUE(MeetsCoarsenGuarantees(f.mesh, r->mesh, first_region));
  EXPECT_TRUE(MeetsSetGuarantees(f.mesh, f.sets, *r));
  ExpectInterface(r->mesh, split);
  for (const SideSet& s : r->sets.side_sets) EXPECT_GT(s.size(), 0) << s.name;
  for (const NodeSet& s : r->sets.node_sets) EXPECT_GT(s.size(), 0) << s.name;
  // The counts: before on the input, after on the output, as Coarsen reports them.
  EXPECT_EQ(d.side_sets.size(), f.sets.side_sets.size());
  for (size_t s = 0; s < d.side_sets.size() && s < r->sets.side_sets.size(); ++s) {
    EXPECT_EQ(d.side_sets[s].id, f.sets.side_sets[s].id);
    EXPECT_EQ(d.side_sets[s].name, f.sets.side_sets[s].name);
    EXPECT_EQ(d.side_sets[s].before, f.sets.side_sets[s].size());
    EXPECT_EQ(d.side_sets[s].after, r->sets.side_sets[s].size());
  }
  EXPECT_EQ(d.node_sets.size(), f.sets.node_sets.size());
  for (size_t s = 0; s < d.node_sets.size() && s < r->sets.node_sets.size(); ++s) {
    EXPECT_EQ(d.node_sets[s].name, f.sets.node_sets[s].name);
    EXPECT_EQ(d.node_sets[s].before, f.sets.node_sets[s].size());
    EXPECT_EQ(d.node_sets[s].after, r->sets.node_sets[s].size());
  }
  EXPECT_EQ(d.blocks.size(), f.sets.block_names.size());
  for (const CoarsenDiagnostics::Count& b : d.blocks) EXPECT_EQ(b.name, f.sets.block_names.at(b.id));
  EXPECT_TRUE(d.size_fit.has_value());
  if (!d.size_fit) return *std::move(r);
  const SizeFit& fit = *d.size_fit;
  EXPECT_GT(fit.coarsened_cells, 0);
  EXPECT_GE(fit.coarsened_within_factor_2, min_within_2x)
      << "histogram of the coarsened cells: " << ::testing::PrintToString(fit.coarsened_histogram);
  std::cout << "cells " << d.input_cells << " -> " << d.output_cells << ", levels " << d.levels_run
            << ", coarsened cells " << fit.coarsened_cells << " within 2x " << fit.coarsened_within_factor_2
            << " histogram " << ::testing::PrintToString(fit.coarsened_histogram) << ", set guard back-outs "
            << d.set_guard_backouts << ", sets";
  for (const CoarsenDiagnostics::Count& c : d.side_sets) std::cout << " " << c.name << " " << c.before << "->" << c.after;
  for (const CoarsenDiagnostics::Count& c : d.node_sets) std::cout << " " << c.name << " " << c.before << "->" << c.after;
  std::cout << ", " << d.total_ms << " ms\n";
  return *std::move(r);
}

int64_t SideFacets(const MeshSets& sets) {
  int64_t n = 0;
  for (const SideSet& s : sets.side_sets) n += s.size();
  return n;
}

TEST(MeshSetsSizeFieldTest, QuadThresholdToASideSet) {
  // Fine (1) along the "bottom" side set, coarse (4) from 28 up: the region reaches the three other sides.
  const Fixture f = QuadFixture();
  SizeField field = ThresholdTo(ThresholdField::Source::kFacets, 4, 28, 1, 4);
  field.threshold.facet_nodes = SideSetFacetNodes(f.mesh, f.sets.side_sets[0]).value();
  const CoarsenResult r = ExpectSizedRunKeepsSets(f, field, 16.0);
  EXPECT_GE(r.diagnostics.levels_run, 2);
  EXPECT_EQ(r.sets.side_sets[0], f.sets.side_sets[0]);  // the fine bottom is away from the region
  EXPECT_LT(r.sets.side_sets[1].size(), f.sets.side_sets[1].size());  // "right" is coarsened
}

TEST(MeshSetsSizeFieldTest, QuadThresholdToAPoint) {
  // Fine at the centre, coarse (3) towards every side: every side set is coarsened.
  const Fixture f = QuadFixture();
  SizeField field = ThresholdTo(ThresholdField::Source::kPoints, 2, 14, 1, 3);
  field.threshold.points = {16, 16, 0};
  const CoarsenResult r = ExpectSizedRunKeepsSets(f, field, 16.0);
  EXPECT_LT(SideFacets(r.sets), SideFacets(f.sets));
}

TEST(MeshSetsSizeFieldTest, QuadBoxField) {
  const Fixture f = QuadFixture();
  SizeField field;
  field.kind = SizeField::Kind::kBox;
  // Along the bottom, short of the sides (a strip from side to side is coarsened across only: its
  // side-to-side chords need no transition, the others leave the region).
  field.lo = {6, 0, 0};
  field.hi = {26, 6, 0};
  field.v_in = 4;
  field.v_out = 1;
  field.thickness = 6;
  // Measured 0.775 of the coarsened cells within 2x of the target (0.963 while local simplification kept
  // boundary nodes): level 1 now goes to local simplification (-70% against the dual pass's -62%), whose
  // less regular output leaves level 2 less to coarsen (1024 -> 771 cells in 2 levels, 764 in 3 before).
  const CoarsenResult r = ExpectSizedRunKeepsSets(f, field, 16.0, 4, 0.75);
  EXPECT_LT(r.sets.side_sets[0].size(), f.sets.side_sets[0].size());  // "bottom" is coarsened
}

// The hex fields' marked sets are boxes (the hex pipeline coarsens box-like regions): inside (the "probes"
// node at the centre), a column through the interface touching "bottom", "top", "left_front" and "edge",
// and the whole mesh.
TEST(MeshSetsSizeFieldTest, HexThresholdToABox) {
  const Fixture f = HexFixture();
  for (const auto& [lo, hi] : std::vector<std::pair<P, P>>{
           {{3, 3, 3}, {9, 9, 9}}, {{-1, -1, -1}, {9, 9, 13}}, {{-1, -1, -1}, {13, 13, 13}}}) {
    SCOPED_TRACE(::testing::Message() << lo[0] << "," << lo[2] << " - " << hi[0] << "," << hi[2]);
    const CoarsenResult r = ExpectSizedRunKeepsSets(f, ThresholdToBox(lo, hi, 2, 2, 1), 6.0, 2);
    if (lo[0] < 0) {
      EXPECT_LT(r.sets.side_sets[0].size(), f.sets.side_sets[0].size());  // "bottom" is coarsened
    }
  }
}

TEST(MeshSetsSizeFieldTest, BadSetsRefusedAndDeterministic) {
  const Fixture f = QuadFixture();
  SizeField field = ThresholdTo(ThresholdField::Source::kPoints, 3, 14, 1, 4);
  field.threshold.points = {16, 16, 0};
  CoarsenOptions options;
  options.size_field = std::make_shared<SizeField>(field);
  options.levels = 3;
  options.sets = f.sets;
  const absl::StatusOr<CoarsenResult> a = Coarsen(f.mesh, options), b = Coarsen(f.mesh, options);
  ASSERT_OK(a);
  ASSERT_OK(b);
  EXPECT_EQ(a->sets, b->sets);
  EXPECT_EQ(a->mesh, b->mesh);
  options.sets.node_sets[0].nodes.push_back(f.mesh.nverts());
  EXPECT_THAT(Coarsen(f.mesh, options), StatusIs(absl::StatusCode::kInvalidArgument, "out of range"));
}

}  // namespace
}  // namespace meshadapt::core
