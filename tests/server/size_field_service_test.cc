// SPDX-License-Identifier: Apache-2.0
// Coarsening to a size field through MeshAdaptService (header.size_field, per-node / per-cell target sizes
// in MeshChunk.target_sizes): equal to core::Coarsen in-process, byte for byte, and every bad field refused
// with INVALID_ARGUMENT naming it.

#include <sys/wait.h>

#include <cmath>
#include <fstream>
#include <limits>
#include <memory>

#include "clients/coarsen_client.h"
#include "core/size_field.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "proto/wire/mesh_wire.h"
#include "tests/server/test_util.h"
#include "tests/testing/mesh_builders.h"
#include "tests/testing/status_matchers.h"

namespace meshadapt::testing {
namespace {

using ::testing::HasSubstr;

std::string Sha(const core::Mesh& mesh) {
  const std::array<uint8_t, 32> sha = wire::MeshSha256(mesh);
  return std::string(sha.begin(), sha.end());
}

core::Mesh Plate() { return Perturb(QuadGrid(40, 30), 0.15, 11); }

std::shared_ptr<core::SizeField> BoxField() {
  auto f = std::make_shared<core::SizeField>();
  f->kind = core::SizeField::Kind::kBox;
  f->lo = {10, 8, 0};
  f->hi = {30, 22, 0};
  f->v_in = 4;
  f->v_out = 1;
  f->thickness = 6;
  return f;
}

core::CoarsenResult InProcess(const core::Mesh& mesh, std::shared_ptr<const core::SizeField> field, int levels,
                              const core::MeshSets& sets = {}) {
  core::CoarsenOptions options;
  options.size_field = std::move(field);
  options.levels = levels;
  options.sets = sets;
  absl::StatusOr<core::CoarsenResult> result = core::Coarsen(mesh, options);
  EXPECT_TRUE(result.ok()) << result.status();
  return result.ok() ? *std::move(result) : core::CoarsenResult{};
}

// Header with `field` (no region), then chunks of at most `chunk_bytes`, target sizes included.
std::vector<v1::CoarsenRequest> SizeStream(const core::Mesh& mesh, const core::SizeField& field, int levels,
                                           size_t chunk_bytes, const core::MeshSets& sets = {}) {
  std::vector<v1::CoarsenRequest> requests = {Header(mesh, nullptr, levels, false)};
  v1::CoarsenHeader* header = requests[0].mutable_header();
  EXPECT_OK(wire::SizeFieldToProto(field, header->mutable_size_field()));
  wire::SetsToProto(sets, header->mutable_mesh()->mutable_sets());
  const bool values =
      field.kind == core::SizeField::Kind::kNodeValues || field.kind == core::SizeField::Kind::kCellValues;
  wire::MeshChunker chunker(&mesh, chunk_bytes, nullptr, values ? &field.values : nullptr);
  for (int guard = 0; !chunker.Done() && guard < 100000; ++guard) {
    requests.emplace_back();
    chunker.Next(requests.back().mutable_chunk());
  }
  return requests;
}

void ExpectSameSizeFit(const core::CoarsenDiagnostics& got, const core::CoarsenDiagnostics& want) {
  ASSERT_TRUE(want.size_fit.has_value());
  ASSERT_TRUE(got.size_fit.has_value());
  const core::SizeFit &a = *got.size_fit, &b = *want.size_fit;
  EXPECT_EQ(a.histogram, b.histogram);
  EXPECT_EQ(a.cells, b.cells);
  EXPECT_EQ(a.within_factor_2, b.within_factor_2);
  EXPECT_EQ(a.coarsened_histogram, b.coarsened_histogram);
  EXPECT_EQ(a.coarsened_cells, b.coarsened_cells);
  EXPECT_EQ(a.coarsened_within_factor_2, b.coarsened_within_factor_2);
  EXPECT_EQ(a.level_region_cells, b.level_region_cells);
  EXPECT_EQ(a.cell_fit.histogram, b.cell_fit.histogram);
  EXPECT_EQ(a.edge_fit.histogram, b.edge_fit.histogram);
  EXPECT_EQ(a.asked_edge_fit.within_07_14, b.asked_edge_fit.within_07_14);
  EXPECT_EQ(a.asked_input_cells, b.asked_input_cells);
  EXPECT_EQ(a.gradation.cells_lowered, b.gradation.cells_lowered);
  EXPECT_EQ(a.gradation.max_ratio_cells, b.gradation.max_ratio_cells);
  ASSERT_EQ(a.levels.size(), b.levels.size());
  for (size_t k = 0; k < a.levels.size(); ++k) {
    EXPECT_EQ(a.levels[k].cells_after, b.levels[k].cells_after);
    EXPECT_EQ(a.levels[k].after.within_2x, b.levels[k].after.within_2x);
    EXPECT_EQ(a.levels[k].kept, b.levels[k].kept);
  }
}

void ExpectSameAsInProcess(const CallResult& result, const core::CoarsenResult& expected) {
  ASSERT_TRUE(result.status.ok()) << result.status.error_message();
  EXPECT_EQ(result.mesh, expected.mesh);  // coordinates bit for bit
  ASSERT_NE(result.summary(), nullptr);
  EXPECT_EQ(result.summary()->output_sha256(), Sha(expected.mesh));
  EXPECT_EQ(result.old2new, expected.old_verts2new_verts);
  EXPECT_EQ(result.new2old, expected.new_cells2old_cells);
  ASSERT_NE(result.diagnostics(), nullptr);
  const core::CoarsenDiagnostics d = wire::DiagnosticsFromProto(result.diagnostics()->coarsen());
  EXPECT_EQ(d.levels_run, expected.diagnostics.levels_run);
  EXPECT_EQ(d.region_cells_before, expected.diagnostics.region_cells_before);
  EXPECT_EQ(d.min_scaled_jacobian_after, expected.diagnostics.min_scaled_jacobian_after);
  ExpectSameSizeFit(d, expected.diagnostics);
}

TEST(SizeFieldServiceTest, BoxFieldEqualsInProcessByteForByte) {
  TestServer server;
  auto stub = server.Stub();
  const core::Mesh mesh = Plate();
  const std::shared_ptr<core::SizeField> field = BoxField();
  const core::CoarsenResult expected = InProcess(mesh, field, 8);
  ASSERT_LT(expected.mesh.ncells(), mesh.ncells());
  // levels 0 means 8 with a size field.
  ExpectSameAsInProcess(RunCall(stub.get(), SizeStream(mesh, *field, 0, 8192)), expected);

  // The same through the C++ client, with the size_fit diagnostics.
  client::ClientOptions options;
  options.target = server.address();
  options.chunk_bytes = 4096;
  ASSERT_OK_AND_ASSIGN(std::unique_ptr<client::CoarsenClient> client, client::CoarsenClient::Create(options));
  core::CoarsenOptions coarsen;
  coarsen.size_field = field;
  coarsen.levels = 8;
  ASSERT_OK_AND_ASSIGN(client::CoarsenReply reply, client->Coarsen(mesh, coarsen));
  EXPECT_EQ(reply.mesh, expected.mesh);
  EXPECT_EQ(reply.old_verts2new_verts, expected.old_verts2new_verts);
  EXPECT_EQ(reply.new_cells2old_cells, expected.new_cells2old_cells);
  ExpectSameSizeFit(reply.diagnostics, expected.diagnostics);
  EXPECT_GT(reply.diagnostics.size_fit->coarsened_cells, 0);
}

TEST(SizeFieldServiceTest, PerNodeAndPerCellSizesTravelInChunks) {
  TestServer server;
  auto stub = server.Stub();
  const core::Mesh mesh = Plate();
  const std::shared_ptr<core::SizeField> box = BoxField();
  for (const core::SizeField::Kind kind : {core::SizeField::Kind::kNodeValues, core::SizeField::Kind::kCellValues}) {
    SCOPED_TRACE(core::SizeFieldKindName(kind));
    // The box field sampled at the nodes / cell centroids.
    auto field = std::make_shared<core::SizeField>();
    field->kind = kind;
    if (kind == core::SizeField::Kind::kNodeValues) {
      for (core::Id v = 0; v < mesh.nverts(); ++v) {
        field->values.push_back(core::EvaluateSizeField(*box, {mesh.coords[3 * v], mesh.coords[3 * v + 1], 0}, 2));
      }
    } else {
      for (core::Id c = 0; c < mesh.ncells(); ++c) {
        std::array<double, 3> x{};
        for (int i = 0; i < 4; ++i) {
          for (int k = 0; k < 2; ++k) x[k] += mesh.coords[3 * mesh.cell(c)[i] + k] / 4;
        }
        field->values.push_back(core::EvaluateSizeField(*box, x, 2));
      }
    }
    const core::CoarsenResult expected = InProcess(mesh, field, 8);
    ASSERT_LT(expected.mesh.ncells(), mesh.ncells());
    const std::vector<v1::CoarsenRequest> requests = SizeStream(mesh, *field, 8, 2048);
    int carrying = 0;
    for (const v1::CoarsenRequest& r : requests) {
      carrying += r.has_chunk() && r.chunk().target_sizes_size() > 0;
      EXPECT_LE(r.ByteSizeLong(), 2048u);
    }
    EXPECT_GE(carrying, 2);  // the values are cut into chunks like the mesh arrays
    ExpectSameAsInProcess(RunCall(stub.get(), requests), expected);
  }
}

TEST(SizeFieldServiceTest, ThresholdToASideSetEqualsInProcess) {
  TestServer server;
  auto stub = server.Stub();
  const core::Mesh mesh = QuadGrid(32, 24);
  core::MeshSets sets;
  core::SideSet& bottom = sets.side_sets.emplace_back();
  bottom.id = 7;
  bottom.name = "bottom";
  for (core::Id c = 0; c < 32; ++c) {
    bottom.cells.push_back(c);
    bottom.local_facets.push_back(0);
  }
  ASSERT_OK(core::ValidateSets(mesh, sets));
  auto field = std::make_shared<core::SizeField>();
  field->kind = core::SizeField::Kind::kThreshold;
  core::ThresholdField& t = field->threshold;
  t.source = core::ThresholdField::Source::kFacets;
  t.side_set_id = 7;
  t.dist_min = 4;
  t.dist_max = 16;
  t.size_min = 1;
  t.size_max = 4;
  ASSERT_OK_AND_ASSIGN(t.facet_nodes, core::SideSetFacetNodes(mesh, bottom));
  const core::CoarsenResult expected = InProcess(mesh, field, 8, sets);
  ASSERT_LT(expected.mesh.ncells(), mesh.ncells());
  ExpectSameAsInProcess(RunCall(stub.get(), SizeStream(mesh, *field, 8, 8192, sets)), expected);
}

TEST(SizeFieldServiceTest, BadFieldsAreInvalidArgumentNamingTheField) {
  TestServer server;
  auto stub = server.Stub();
  const core::Mesh mesh = QuadGrid(8, 6);
  auto expect_refused = [&](const std::vector<v1::CoarsenRequest>& requests, const std::string& substring) {
    const CallResult result = RunCall(stub.get(), requests);
    EXPECT_EQ(result.status.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << result.status.error_message();
    EXPECT_THAT(result.status.error_message(), HasSubstr(substring));
  };
  auto with_box = [&](auto edit) {
    core::SizeField f = *BoxField();
    edit(&f);
    return SizeStream(mesh, f, 1, 4096);
  };
  expect_refused(with_box([](core::SizeField* f) { f->thickness = -1; }), "header.size_field.box.thickness");
  expect_refused(with_box([](core::SizeField* f) { f->v_in = 0; }), "header.size_field.box.v_in");
  expect_refused(with_box([](core::SizeField* f) { f->v_out = std::numeric_limits<double>::quiet_NaN(); }),
                 "header.size_field.box.v_out");
  expect_refused(with_box([](core::SizeField* f) { f->lo[1] = 40; }), "header.size_field.box.min.y");
  {
    core::SizeField ball;
    ball.kind = core::SizeField::Kind::kBall;
    ball.radius = -2;
    expect_refused(SizeStream(mesh, ball, 1, 4096), "header.size_field.ball.radius");
  }
  {
    core::SizeField th;
    th.kind = core::SizeField::Kind::kThreshold;
    th.threshold.dist_min = 5;
    th.threshold.dist_max = 2;
    th.threshold.points = {0, 0, 0};
    expect_refused(SizeStream(mesh, th, 1, 4096), "header.size_field.threshold: dist_min");
    th.threshold.dist_min = 1;
    th.threshold.points.clear();
    expect_refused(SizeStream(mesh, th, 1, 4096), "header.size_field.threshold.points has no points");
    th.threshold.source = core::ThresholdField::Source::kFacets;
    th.threshold.side_set_id = 3;
    expect_refused(SizeStream(mesh, th, 1, 4096), "side_set_id 3 names no side set");
  }
  // A region and a size field together; a size field of no kind.
  {
    std::vector<v1::CoarsenRequest> requests = SizeStream(mesh, *BoxField(), 1, 4096);
    wire::RegionToProto(Box(0, 0, 4, 4), requests[0].mutable_header()->mutable_region());
    expect_refused(requests, "exclusive");
    requests[0].mutable_header()->clear_region();
    requests[0].mutable_header()->mutable_size_field()->Clear();
    expect_refused(requests, "header.size_field: no kind given");
  }
  // Per-node values: one that is not positive, too few, and values sent for an analytic field.
  core::SizeField nodes;
  nodes.kind = core::SizeField::Kind::kNodeValues;
  nodes.values.assign(static_cast<size_t>(mesh.nverts()), 2.0);
  nodes.values[5] = -1;
  expect_refused(SizeStream(mesh, nodes, 1, 4096), "target_sizes[5] is -1");
  nodes.values[5] = 2;
  nodes.values.pop_back();
  expect_refused(SizeStream(mesh, nodes, 1, 4096), "target_sizes");
  {
    std::vector<v1::CoarsenRequest> requests = SizeStream(mesh, *BoxField(), 1, 4096);
    requests.back().mutable_chunk()->add_target_sizes(1.0);
    expect_refused(requests, "carries target_sizes");
  }
  // Values sent with the wrong count: one too many.
  nodes.values.assign(static_cast<size_t>(mesh.nverts()) + 1, 2.0);
  expect_refused(SizeStream(mesh, nodes, 1, 4096), "target_sizes");
  // The server stays healthy and serves a good field after all of these.
  const CallResult ok = RunCall(stub.get(), SizeStream(mesh, *BoxField(), 1, 4096));
  EXPECT_TRUE(ok.status.ok()) << ok.status.error_message();
}

TEST(SizeFieldServiceTest, DryRunChecksTheFieldAndReturnsTheMesh) {
  TestServer server;
  auto stub = server.Stub();
  const core::Mesh mesh = QuadGrid(8, 6);
  std::vector<v1::CoarsenRequest> requests = SizeStream(mesh, *BoxField(), 1, 4096);
  requests[0].mutable_header()->mutable_options()->set_dry_run(true);
  const CallResult result = RunCall(stub.get(), requests);
  ASSERT_TRUE(result.status.ok()) << result.status.error_message();
  EXPECT_EQ(result.mesh, mesh);
  EXPECT_TRUE(result.summary()->unchanged());
}

// An ASCII VTU of `mesh` (QUAD4) with the point array target_size.
std::string VtuWithTargetSizes(const core::Mesh& mesh, const std::vector<double>& values) {
  std::string x = "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" "
                  "byte_order=\"LittleEndian\" header_type=\"UInt64\">\n<UnstructuredGrid>\n";
  x += "<Piece NumberOfPoints=\"" + std::to_string(mesh.nverts()) + "\" NumberOfCells=\"" +
       std::to_string(mesh.ncells()) + "\">\n";
  x += "<PointData><DataArray type=\"Float64\" Name=\"target_size\" format=\"ascii\">\n";
  for (double v : values) x += std::to_string(v) + "\n";
  x += "</DataArray></PointData>\n";
  x += "<Points><DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">\n";
  for (double c : mesh.coords) x += std::to_string(c) + " ";
  x += "\n</DataArray></Points>\n<Cells><DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">\n";
  for (core::Id v : mesh.cell2verts) x += std::to_string(v) + " ";
  x += "\n</DataArray><DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n";
  for (core::Id c = 1; c <= mesh.ncells(); ++c) x += std::to_string(4 * c) + " ";
  x += "\n</DataArray><DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">\n";
  for (core::Id c = 0; c < mesh.ncells(); ++c) x += "9 ";
  x += "\n</DataArray></Cells>\n</Piece>\n</UnstructuredGrid>\n</VTKFile>\n";
  return x;
}

TEST(SizeFieldServiceTest, CliThroughTheServerMatchesInProcess) {
  TestServer server;
  const std::string dir = TempDir("size_cli");
  const core::Mesh mesh = QuadGrid(40, 40);
  const std::shared_ptr<core::SizeField> box = BoxField();
  std::vector<double> values;
  for (core::Id v = 0; v < mesh.nverts(); ++v) {
    values.push_back(core::EvaluateSizeField(*box, {mesh.coords[3 * v], mesh.coords[3 * v + 1], 0}, 2));
  }
  const std::string in = dir + "/in.vtu";  // the mesh and its own size field
  {
    std::ofstream f(in);
    f << VtuWithTargetSizes(mesh, values);
  }
  for (const std::string& args : {std::string("--size-box 10,8,30,22,4,1,6"), "--size-field " + in}) {
    SCOPED_TRACE(args);
    const std::string cli = std::string(MESHADAPT_CLI) + " coarsen " + in + " ";
    const int local = RunCommand(cli + dir + "/local.vtu " + args + " > " + dir + "/local.txt 2>&1");
    const int remote = RunCommand(cli + dir + "/remote.vtu " + args + " --server " + server.address() + " > " + dir +
                                  "/remote.txt 2>&1");
    ASSERT_TRUE(WIFEXITED(local) && WEXITSTATUS(local) == 0) << ReadFileOrEmpty(dir + "/local.txt");
    ASSERT_TRUE(WIFEXITED(remote) && WEXITSTATUS(remote) == 0) << ReadFileOrEmpty(dir + "/remote.txt");
    const std::string a = ReadFileOrEmpty(dir + "/local.vtu"), b = ReadFileOrEmpty(dir + "/remote.vtu");
    EXPECT_GT(a.size(), 1000u);
    EXPECT_EQ(a, b) << "output meshes differ";
    EXPECT_THAT(ReadFileOrEmpty(dir + "/remote.txt"), HasSubstr("size fit: "));
  }
}

}  // namespace
}  // namespace meshadapt::testing
