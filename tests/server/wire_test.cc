// SPDX-License-Identifier: Apache-2.0
// Chunking, assembly, checksum, regions and diagnostics on the wire, without a server.
#include <array>
#include <cmath>
#include <numeric>
#include <string>

#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "proto/wire/mesh_wire.h"
#include "tests/testing/mesh_builders.h"
#include "tests/testing/status_matchers.h"

namespace meshadapt::wire {
namespace {

using ::meshadapt::testing::StatusIs;

core::Mesh OneQuad() {
  core::Mesh mesh;
  mesh.cell_type = core::CellType::kQuad4;
  mesh.coords = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0};
  mesh.cell2verts = {0, 1, 2, 3};
  mesh.cell_blocks = {7};
  return mesh;
}

TEST(MeshWireTest, Sha256IsOverTheCanonicalLittleEndianBytes) {
  // python3: hashlib.sha256(struct.pack('<B',1) + struct.pack('<QQ',4,1) + struct.pack('<12d',...) +
  //          struct.pack('<4I',0,1,2,3) + struct.pack('<i',7)).hexdigest()
  const std::array<uint8_t, 32> sha = MeshSha256(OneQuad());
  EXPECT_EQ(ToHex(std::string(sha.begin(), sha.end())),
            "eb5181ee7954803316225cd35accd8dd243353d1274340c907aee433d1c7f264");
  core::Mesh other = OneQuad();
  other.cell_blocks[0] = 8;
  EXPECT_NE(MeshSha256(other), sha);
}

TEST(MeshWireTest, ChunksRespectTheSizeAndReassembleExactly) {
  core::Mesh mesh = testing::Perturb(testing::QuadGrid(120, 90), 0.2, 5);
  testing::SplitBlocks(&mesh, 60, -3, 1 << 20);  // negative ids take 10 bytes on the wire
  Provenance provenance;
  provenance.old_verts2new_verts.resize(static_cast<size_t>(mesh.nverts()));
  std::iota(provenance.old_verts2new_verts.begin(), provenance.old_verts2new_verts.end(), 0);
  provenance.old_verts2new_verts[5] = core::kNone;
  provenance.new_cells2old_cells.assign(static_cast<size_t>(mesh.ncells()), 3);
  for (size_t max_bytes : {size_t{1024}, size_t{4096}, size_t{65536}, kDefaultChunkBytes}) {
    SCOPED_TRACE(max_bytes);
    MeshChunker chunker(&mesh, max_bytes, &provenance);
    MeshAssembler assembler;
    v1::MeshHeader header = MakeMeshHeader(mesh);
    header.set_provenance(true);
    ASSERT_OK(assembler.Start(header, mesh.nverts()));
    v1::CoarsenResponse response;
    int chunks = 0;
    while (!chunker.Done() && chunks < 100000) {
      chunker.Next(response.mutable_output_chunk());
      EXPECT_LE(response.ByteSizeLong(), max_bytes);
      ASSERT_OK(assembler.Add(response.output_chunk()));
      ++chunks;
    }
    EXPECT_TRUE(assembler.Complete());
    Provenance back;
    ASSERT_OK_AND_ASSIGN(core::Mesh out, assembler.Take(&back));
    EXPECT_EQ(out, mesh);
    EXPECT_EQ(back.old_verts2new_verts, provenance.old_verts2new_verts);
    EXPECT_EQ(back.new_cells2old_cells, provenance.new_cells2old_cells);
  }
}

// Fields travel after the other arrays, sliced like them, and come back equal (header and values).
TEST(MeshWireTest, FieldsChunkAndReassembleExactly) {
  const core::Mesh mesh = testing::Perturb(testing::QuadGrid(60, 40), 0.2, 5);
  std::vector<core::Field> fields(3);
  fields[0] = {"T", core::FieldAssociation::kPoint, 1, core::CellFieldKind::kConservative, {}};
  fields[1] = {"u", core::FieldAssociation::kPoint, 3, core::CellFieldKind::kConservative, {}};
  fields[2] = {"material", core::FieldAssociation::kCell, 1, core::CellFieldKind::kCategorical, {}};
  for (core::Id n = 0; n < mesh.nverts(); ++n) {
    fields[0].values.push_back(0.5 * n);
    for (int k = 0; k < 3; ++k) fields[1].values.push_back(n + 0.25 * k);
  }
  for (core::Id c = 0; c < mesh.ncells(); ++c) fields[2].values.push_back(c % 3);
  for (size_t max_bytes : {size_t{1024}, size_t{65536}, kDefaultChunkBytes}) {
    SCOPED_TRACE(max_bytes);
    MeshChunker chunker(&mesh, max_bytes, nullptr, nullptr, &fields);
    v1::MeshHeader header = MakeMeshHeader(mesh);
    FieldsToHeader(fields, &header);
    MeshAssembler assembler;
    ASSERT_OK(assembler.Start(header));
    v1::CoarsenRequest request;
    int chunks = 0;
    while (!chunker.Done() && chunks < 100000) {
      chunker.Next(request.mutable_chunk());
      EXPECT_LE(request.ByteSizeLong(), max_bytes);
      ASSERT_OK(assembler.Add(request.chunk()));
      ++chunks;
    }
    ASSERT_OK_AND_ASSIGN(core::Mesh out, assembler.Take());
    EXPECT_EQ(out, mesh);
    EXPECT_EQ(assembler.TakeFields(), fields);
  }
  // A truncated field and bad headers are refused naming the field.
  v1::MeshHeader header = MakeMeshHeader(mesh);
  FieldsToHeader(fields, &header);
  MeshAssembler assembler;
  ASSERT_OK(assembler.Start(header));
  MeshChunker chunker(&mesh, kDefaultChunkBytes);
  v1::CoarsenRequest request;
  while (!chunker.Done()) {
    chunker.Next(request.mutable_chunk());
    ASSERT_OK(assembler.Add(request.chunk()));
  }
  EXPECT_THAT(assembler.Take(), StatusIs(absl::StatusCode::kInvalidArgument, "0 of 2501 values of field 'T'"));
  header.mutable_fields(1)->set_name("T");
  EXPECT_THAT(assembler.Start(header), StatusIs(absl::StatusCode::kInvalidArgument, "fields[1].name 'T' is given twice"));
  header.mutable_fields(1)->set_name("u");
  header.mutable_fields(0)->set_association(v1::FIELD_ASSOCIATION_UNSPECIFIED);
  EXPECT_THAT(assembler.Start(header), StatusIs(absl::StatusCode::kInvalidArgument, "fields[0].association"));
  header.mutable_fields(0)->set_association(v1::FIELD_ASSOCIATION_POINT);
  header.mutable_fields(1)->set_kind(v1::FIELD_KIND_CATEGORICAL);
  EXPECT_THAT(assembler.Start(header), StatusIs(absl::StatusCode::kInvalidArgument, "fields[1].kind CATEGORICAL"));
  header.mutable_fields(1)->set_kind(v1::FIELD_KIND_UNSPECIFIED);
  header.mutable_fields(1)->set_components(12);
  EXPECT_THAT(assembler.Start(header), StatusIs(absl::StatusCode::kInvalidArgument, "components is 12"));
}

TEST(MeshWireTest, AssemblerRefusesOutOfOrderOverlongAndTruncated) {
  const core::Mesh mesh = testing::QuadGrid(30, 30);
  MeshChunker chunker(&mesh, 4096);
  std::vector<v1::MeshChunk> chunks;
  while (!chunker.Done()) chunker.Next(&chunks.emplace_back());
  ASSERT_GT(chunks.size(), 3u);
  {
    MeshAssembler a;
    ASSERT_OK(a.Start(MakeMeshHeader(mesh)));
    ASSERT_OK(a.Add(chunks[0]));
    EXPECT_THAT(a.Add(chunks[2]), StatusIs(absl::StatusCode::kInvalidArgument, "chunk 2 arrived where chunk 1"));
  }
  {
    MeshAssembler a;
    ASSERT_OK(a.Start(MakeMeshHeader(mesh)));
    v1::MeshChunk shifted = chunks[0];
    shifted.set_coordinates_offset(3);
    EXPECT_THAT(a.Add(shifted), StatusIs(absl::StatusCode::kInvalidArgument, "coordinates at offset 3 but 0"));
  }
  {
    MeshAssembler a;
    v1::MeshHeader small = MakeMeshHeader(mesh);
    small.set_node_count(10);
    ASSERT_OK(a.Start(small));
    EXPECT_THAT(a.Add(chunks[0]), StatusIs(absl::StatusCode::kInvalidArgument, "the header announces 30"));
  }
  {
    MeshAssembler a;
    ASSERT_OK(a.Start(MakeMeshHeader(mesh)));
    ASSERT_OK(a.Add(chunks[0]));
    EXPECT_FALSE(a.Complete());
    EXPECT_THAT(a.Take(), StatusIs(absl::StatusCode::kInvalidArgument, "truncated stream"));
  }
  {
    MeshAssembler a;
    v1::MeshHeader header = MakeMeshHeader(mesh);
    header.set_provenance(true);
    EXPECT_THAT(a.Start(header), StatusIs(absl::StatusCode::kInvalidArgument, "responses only"));
    header.set_provenance(false);
    ASSERT_OK(a.Start(header));
    v1::MeshChunk with_provenance = chunks[0];
    with_provenance.add_old_nodes_to_new_nodes(1);
    EXPECT_THAT(a.Add(with_provenance), StatusIs(absl::StatusCode::kInvalidArgument, "only responses may carry"));
  }
}

TEST(MeshWireTest, HeaderChecks) {
  MeshAssembler a;
  v1::MeshHeader header;
  header.set_node_count(4);
  header.set_cell_count(1);
  EXPECT_THAT(a.Start(header), StatusIs(absl::StatusCode::kInvalidArgument, "CELL_TYPE_UNSPECIFIED"));
  header.set_cell_type(static_cast<v1::CellType>(7));
  EXPECT_THAT(a.Start(header), StatusIs(absl::StatusCode::kInvalidArgument, "7 is not a known cell type"));
  header.set_cell_type(v1::CELL_TYPE_HEX8);
  header.set_node_count(0);
  EXPECT_THAT(a.Start(header), StatusIs(absl::StatusCode::kInvalidArgument, "node_count is 0"));
  header.set_node_count(uint64_t{1} << 40);
  EXPECT_THAT(a.Start(header), StatusIs(absl::StatusCode::kInvalidArgument, "fit in int32 ids"));
  header.set_node_count(8);
  header.set_cell_count(300'000'000);
  EXPECT_THAT(a.Start(header), StatusIs(absl::StatusCode::kInvalidArgument, "header.mesh:"));
}

TEST(MeshWireTest, RegionsRoundTrip) {
  core::Region cells;
  cells.kind = core::Region::Kind::kCells;
  cells.cells = {3, 4, 5, 9, 1, 2, 20};
  v1::Region proto;
  RegionToProto(cells, &proto);
  EXPECT_EQ(proto.cells().ranges_size(), 4);  // 3-5, 9, 1-2, 20
  ASSERT_OK_AND_ASSIGN(core::Region back, RegionFromProto(proto, 100));
  EXPECT_EQ(back.cells, cells.cells);
  // A range past the end stops at its first id out of range (the core names it).
  v1::Region huge;
  v1::CellRange* range = huge.mutable_cells()->add_ranges();
  range->set_first(5);
  range->set_last(4'000'000'000u);
  ASSERT_OK_AND_ASSIGN(core::Region stopped, RegionFromProto(huge, 10));
  EXPECT_EQ(stopped.cells.size(), 6u);
  EXPECT_EQ(stopped.cells.back(), 10);
  range->set_first(6);
  range->set_last(5);
  EXPECT_THAT(RegionFromProto(huge, 10), StatusIs(absl::StatusCode::kInvalidArgument, "runs backwards"));
  EXPECT_THAT(RegionFromProto(v1::Region(), 10), StatusIs(absl::StatusCode::kInvalidArgument, "no region given"));

  core::Region sphere;
  sphere.kind = core::Region::Kind::kSphere;
  sphere.centre = {1, 2, 3};
  sphere.radius = 4;
  RegionToProto(sphere, &proto);
  ASSERT_OK_AND_ASSIGN(core::Region s, RegionFromProto(proto, 10));
  EXPECT_EQ(s.centre, sphere.centre);
  EXPECT_EQ(s.radius, 4);
  core::Region blocks;
  blocks.kind = core::Region::Kind::kBlocks;
  blocks.blocks = {2, -1};
  RegionToProto(blocks, &proto);
  ASSERT_OK_AND_ASSIGN(core::Region b, RegionFromProto(proto, 10));
  EXPECT_EQ(b.blocks, blocks.blocks);
}

TEST(MeshWireTest, DiagnosticsRoundTrip) {
  core::CoarsenDiagnostics d;
  d.input_cells = 10;
  d.output_nodes = 4;
  d.levels_run = 2;
  d.chords_rejected = {{"touches the boundary", 3}};
  d.backed_out = {{"left inverted cells after smoothing", 1}};
  d.transition_valence = {{3, 5}, {5, 6}};
  d.notes = {"a", "b"};
  d.timing = {{"select", 1.5}, {"pass", 2.5}};
  d.min_scaled_jacobian_after = 0.25;
  d.conforming_after = true;
  d.total_ms = 9;
  d.boundary = {0.01, 0.5, 9.4, 9.3, 4, 4, 12, 11, 2, 1};
  v1::CoarsenDiagnostics proto;
  DiagnosticsToProto(d, &proto);
  const core::CoarsenDiagnostics back = DiagnosticsFromProto(proto);
  EXPECT_EQ(back.input_cells, 10);
  EXPECT_EQ(back.output_nodes, 4);
  EXPECT_EQ(back.chords_rejected, d.chords_rejected);
  EXPECT_EQ(back.backed_out, d.backed_out);
  EXPECT_EQ(back.transition_valence, d.transition_valence);
  EXPECT_EQ(back.notes, d.notes);
  ASSERT_EQ(back.timing.size(), 2u);
  EXPECT_EQ(back.timing[1].stage, "pass");
  EXPECT_EQ(back.min_scaled_jacobian_after, 0.25);
  EXPECT_TRUE(back.conforming_after);
  EXPECT_EQ(back.total_ms, 9);
  EXPECT_EQ(back.boundary.max_deviation, 0.01);
  EXPECT_EQ(back.boundary.max_deviation_ratio, 0.5);
  EXPECT_EQ(back.boundary.measure_after, 9.3);
  EXPECT_EQ(back.boundary.corners_kept, 4);
  EXPECT_EQ(back.boundary.feature_nodes_kept, 11);
  EXPECT_EQ(back.boundary.feature_curves, 1);
  EXPECT_FALSE(back.size_fit.has_value());
}

core::SizeFitCounts Counts(int64_t base) {
  core::SizeFitCounts c;
  for (int b = 0; b < core::SizeFitCounts::kBins; ++b) c.histogram[b] = base + b;
  c.count = 7 * base + 21;
  c.within_07_14 = 0.125 * static_cast<double>(base);
  c.within_factor_2 = 0.0625 * static_cast<double>(base);
  return c;
}

void ExpectSameCounts(const core::SizeFitCounts& a, const core::SizeFitCounts& b) {
  EXPECT_EQ(a.histogram, b.histogram);
  EXPECT_EQ(a.count, b.count);
  EXPECT_EQ(a.within_07_14, b.within_07_14);
  EXPECT_EQ(a.within_factor_2, b.within_factor_2);
}

TEST(MeshWireTest, SizeFitRoundTrip) {
  core::CoarsenDiagnostics d;
  core::SizeFit& f = d.size_fit.emplace();
  f.histogram = {1, 2, 3, 4, 5, 6};
  f.cells = 21;
  f.within_factor_2 = 0.25;
  f.coarsened_histogram = {0, 1, 0, 1, 0, 1};
  f.coarsened_cells = 3;
  f.coarsened_within_factor_2 = 1.0 / 3;
  f.level_region_cells = {40, 12};
  f.cell_fit = Counts(1);
  f.edge_fit = Counts(2);
  f.asked_cell_fit = Counts(3);
  f.asked_edge_fit = Counts(4);
  f.asked_input_cells = 17;
  f.gradation = {2, 48, 5.25, {123, 124}};
  f.levels = {{.level = 1, .region_cells = 40, .cells_before = 100, .cells_after = 70, .before = {0.1, 0.05},
               .after = {0.6, 0.3}, .ms = 0, .kept = true},
              {.level = 2, .region_cells = 12, .cells_before = 70, .cells_after = 66, .before = {0.6, 0.3},
               .after = {0.55, 0.3}, .ms = 0, .kept = false}};
  v1::CoarsenDiagnostics proto;
  DiagnosticsToProto(d, &proto);
  EXPECT_EQ(proto.size_fit().edge_fit().histogram_size(), 7);
  EXPECT_EQ(proto.size_fit().gradation().max_ratio_large_cell(), 124);
  const core::CoarsenDiagnostics back = DiagnosticsFromProto(proto);
  ASSERT_TRUE(back.size_fit.has_value());
  const core::SizeFit& g = *back.size_fit;
  EXPECT_EQ(g.histogram, f.histogram);
  EXPECT_EQ(g.cells, 21);
  EXPECT_EQ(g.within_factor_2, 0.25);
  EXPECT_EQ(g.coarsened_histogram, f.coarsened_histogram);
  EXPECT_EQ(g.coarsened_within_factor_2, f.coarsened_within_factor_2);
  EXPECT_EQ(g.level_region_cells, f.level_region_cells);
  ExpectSameCounts(g.cell_fit, f.cell_fit);
  ExpectSameCounts(g.edge_fit, f.edge_fit);
  ExpectSameCounts(g.asked_cell_fit, f.asked_cell_fit);
  ExpectSameCounts(g.asked_edge_fit, f.asked_edge_fit);
  EXPECT_EQ(g.asked_input_cells, 17);
  EXPECT_EQ(g.gradation.hgrad, 2);
  EXPECT_EQ(g.gradation.cells_lowered, 48);
  EXPECT_EQ(g.gradation.max_ratio, 5.25);
  EXPECT_EQ(g.gradation.max_ratio_cells, (std::array<core::Id, 2>{123, 124}));
  ASSERT_EQ(g.levels.size(), 2u);
  for (size_t k = 0; k < 2; ++k) {
    EXPECT_EQ(g.levels[k].level, f.levels[k].level);
    EXPECT_EQ(g.levels[k].region_cells, f.levels[k].region_cells);
    EXPECT_EQ(g.levels[k].cells_before, f.levels[k].cells_before);
    EXPECT_EQ(g.levels[k].cells_after, f.levels[k].cells_after);
    EXPECT_EQ(g.levels[k].before.within_2x, f.levels[k].before.within_2x);
    EXPECT_EQ(g.levels[k].after.within_band, f.levels[k].after.within_band);
    EXPECT_EQ(g.levels[k].kept, f.levels[k].kept);
  }
}

TEST(MeshWireTest, SizeFieldHgradRoundTripAndChecks) {
  core::SizeField f;
  f.kind = core::SizeField::Kind::kBall;
  f.radius = 1;
  f.hgrad = 1.5;
  v1::SizeField p;
  ASSERT_TRUE(SizeFieldToProto(f, &p).ok());
  EXPECT_TRUE(p.has_hgrad());
  absl::StatusOr<core::SizeField> back = SizeFieldFromProto(p, core::CellType::kQuad4);
  ASSERT_TRUE(back.ok()) << back.status();
  EXPECT_EQ(back->hgrad, 1.5);
  p.clear_hgrad();  // unset: the default
  back = SizeFieldFromProto(p, core::CellType::kQuad4);
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(back->hgrad, 2);
  p.set_hgrad(0);  // off
  back = SizeFieldFromProto(p, core::CellType::kQuad4);
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(back->hgrad, 0);
  p.set_hgrad(1);
  back = SizeFieldFromProto(p, core::CellType::kQuad4);
  EXPECT_THAT(back.status(), StatusIs(absl::StatusCode::kInvalidArgument, "header.size_field.hgrad is 1"));
}

}  // namespace
}  // namespace meshadapt::wire
