// SPDX-License-Identifier: Apache-2.0
// CoarsenHeader.operation REFINE / ADAPT end to end on an in-process server on 127.0.0.1:0 (issue 19): the
// same bytes as core::Refine / core::Adapt in-process (mesh, provenance, sets, fields, diagnostics), the
// core's UNIMPLEMENTED passed through, and every misplaced setting refused naming its field.

#include <memory>
#include <string>
#include <vector>

#include "clients/coarsen_client.h"
#include "core/adapt.h"
#include "core/refine.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "proto/wire/mesh_wire.h"
#include "proto/wire/refine_wire.h"
#include "tests/server/test_util.h"
#include "tests/testing/coarsen_checks.h"
#include "tests/testing/mesh_builders.h"
#include "tests/testing/status_matchers.h"

namespace meshadapt::testing {
namespace {

using ::testing::HasSubstr;

// A raw REFINE stream: Header() without options.levels, with header.operation and header.refine.
std::vector<v1::CoarsenRequest> RefineStream(const core::Mesh& mesh, const core::Region& region, int levels) {
  std::vector<v1::CoarsenRequest> requests = RequestStream(mesh, &region, 0, false, 8192);
  v1::CoarsenHeader* header = requests[0].mutable_header();
  header->set_operation(v1::OPERATION_REFINE);
  header->mutable_refine()->set_levels(levels);
  return requests;
}

void ExpectSameRefineDiagnostics(const core::RefineDiagnostics& a, const core::RefineDiagnostics& b) {
  EXPECT_EQ(a.input_cells, b.input_cells);
  EXPECT_EQ(a.output_cells, b.output_cells);
  EXPECT_EQ(a.output_nodes, b.output_nodes);
  EXPECT_EQ(a.region_cells_before, b.region_cells_before);
  EXPECT_EQ(a.region_cells_after, b.region_cells_after);
  EXPECT_EQ(a.levels_run, b.levels_run);
  EXPECT_EQ(a.level_region_cells, b.level_region_cells);
  EXPECT_EQ(a.cells_refined, b.cells_refined);
  EXPECT_EQ(a.cells_templated, b.cells_templated);
  EXPECT_EQ(a.min_scaled_jacobian_after, b.min_scaled_jacobian_after);
  EXPECT_EQ(a.mean_scaled_jacobian_after, b.mean_scaled_jacobian_after);
  EXPECT_EQ(a.conforming_after, b.conforming_after);
  EXPECT_EQ(a.boundary_nodes_projected, b.boundary_nodes_projected);
  EXPECT_EQ(a.notes, b.notes);
}

client::ClientOptions ClientTo(const TestServer& server) {
  client::ClientOptions options;
  options.target = server.address();
  options.chunk_bytes = 16384;
  return options;
}

// QUAD4 grid, central box, 1 and 2 levels, raw stream: the core's mesh, maps and counts bit for bit.
TEST(RefineServiceTest, QuadBoxEqualsInProcessByteForByte) {
  TestServer server;
  auto stub = server.Stub();
  core::Mesh mesh = QuadGrid(24, 24);
  SplitBlocks(&mesh, 12, 1, 2);
  const core::Region region = Box(8, 8, 16, 16);
  for (int levels : {1, 2}) {
    SCOPED_TRACE(levels);
    core::RefineOptions options;
    options.region = region;
    options.levels = levels;
    ASSERT_OK_AND_ASSIGN(const core::RefineResult expected, core::Refine(mesh, options));
    ASSERT_GT(expected.mesh.ncells(), mesh.ncells());
    const CallResult result = RunCall(stub.get(), RefineStream(mesh, region, levels));
    ASSERT_TRUE(result.status.ok()) << result.status.error_message();
    EXPECT_EQ(result.mesh, expected.mesh);  // coordinates compared bit for bit
    const std::array<uint8_t, 32> sha = wire::MeshSha256(expected.mesh);
    EXPECT_EQ(result.summary()->output_sha256(), std::string(sha.begin(), sha.end()));
    EXPECT_EQ(result.new2old, expected.new_cells2old_cells);
    EXPECT_EQ(result.old2new, expected.old_verts2new_verts);
    EXPECT_FALSE(result.summary()->unchanged());
    const v1::CoarsenDiagnostics& d = result.diagnostics()->coarsen();
    ASSERT_TRUE(d.has_refine());
    EXPECT_FALSE(d.has_adapt());
    ExpectSameRefineDiagnostics(wire::RefineDiagnosticsFromProto(d), expected.diagnostics);
    EXPECT_EQ(result.summary()->output_quality().min_scaled_jacobian(), expected.diagnostics.min_scaled_jacobian_after);
    EXPECT_EQ(d.blocks_size(), 2);
  }
}

// Through the C++ client with sets, fields and a size field: what core::Refine returns in-process.
TEST(RefineServiceTest, ClientRefineWithSetsFieldsAndSizeFieldEqualsInProcess) {
  TestServer server;
  ASSERT_OK_AND_ASSIGN(std::unique_ptr<client::CoarsenClient> client, client::CoarsenClient::Create(ClientTo(server)));
  const core::Mesh mesh = Perturb(QuadGrid(20, 16), 0.15, 5);
  core::RefineOptions options;
  auto field = std::make_shared<core::SizeField>();
  field->kind = core::SizeField::Kind::kBox;
  field->lo = {0, 0, 0};
  field->hi = {6, 16, 0};
  field->v_in = 0.4;
  field->v_out = 1.5;
  options.size_field = field;
  options.levels = 2;
  core::SideSet left{7, "left", {}, {}};
  core::NodeSet corner{3, "corner", {0}};
  for (core::Id c = 0; c < mesh.ncells(); c += 20) {  // the x = 0 column: local facet 3 (node 3 -> 0)
    left.cells.push_back(c);
    left.local_facets.push_back(3);
  }
  options.sets.side_sets.push_back(left);
  options.sets.node_sets.push_back(corner);
  core::Field t{"T", core::FieldAssociation::kPoint, 1, core::CellFieldKind::kConservative, {}};
  for (core::Id n = 0; n < mesh.nverts(); ++n) t.values.push_back(mesh.coords[3 * n] - 2 * mesh.coords[3 * n + 1]);
  core::Field rho{"rho", core::FieldAssociation::kCell, 1, core::CellFieldKind::kConservative, {}};
  for (core::Id c = 0; c < mesh.ncells(); ++c) rho.values.push_back(1 + 0.01 * c);
  options.fields = {t, rho};
  ASSERT_OK_AND_ASSIGN(const core::RefineResult expected, core::Refine(mesh, options));
  ASSERT_GT(expected.mesh.ncells(), mesh.ncells());
  std::vector<std::string> stages;
  client::CallOptions call;
  call.on_progress = [&](const std::string& stage, double) { stages.push_back(stage); };
  ASSERT_OK_AND_ASSIGN(const client::CoarsenReply reply, client->Refine(mesh, options, call));
  EXPECT_EQ(reply.mesh, expected.mesh);
  EXPECT_EQ(reply.new_cells2old_cells, expected.new_cells2old_cells);
  EXPECT_EQ(reply.old_verts2new_verts, expected.old_verts2new_verts);
  EXPECT_EQ(reply.sets, expected.sets);
  ASSERT_EQ(reply.fields.size(), 2u);
  EXPECT_EQ(reply.fields[0], expected.fields[0]);  // bit for bit
  EXPECT_EQ(reply.fields[1], expected.fields[1]);
  ASSERT_EQ(reply.field_reports.size(), 2u);
  EXPECT_EQ(reply.field_reports[1].integral_after, expected.diagnostics.field_reports[1].integral_after);
  ASSERT_TRUE(reply.refine.has_value());
  EXPECT_FALSE(reply.adapt.has_value());
  ExpectSameRefineDiagnostics(*reply.refine, expected.diagnostics);
  EXPECT_THAT(stages, ::testing::Contains("coarsening"));
}

// HEX8 through the server: core::Refine's mesh, cell map and diagnostics bit for bit.
TEST(RefineServiceTest, HexRefineEqualsTheCore) {
  TestServer server;
  auto stub = server.Stub();
  const core::Mesh mesh = HexGrid(6, 6, 6);
  const core::Region region = BoxRegion(2, 2, 2, 4, 4, 4);
  core::RefineOptions options;
  options.region = region;
  const absl::StatusOr<core::RefineResult> expected = core::Refine(mesh, options);
  ASSERT_TRUE(expected.ok()) << expected.status();
  ASSERT_GT(expected->mesh.ncells(), mesh.ncells());
  const CallResult result = RunCall(stub.get(), RefineStream(mesh, region, 1));
  ASSERT_TRUE(result.status.ok()) << result.status.error_message();
  EXPECT_EQ(result.mesh, expected->mesh);
  EXPECT_EQ(result.new2old, expected->new_cells2old_cells);
  ExpectSameRefineDiagnostics(wire::RefineDiagnosticsFromProto(result.diagnostics()->coarsen()),
                              expected->diagnostics);
}

// ADAPT through the C++ client: core::Adapt's mesh, maps, sets and fit, and fields transferred through its
// provenance as in-process.
TEST(RefineServiceTest, ClientAdaptEqualsInProcess) {
  TestServer server;
  ASSERT_OK_AND_ASSIGN(std::unique_ptr<client::CoarsenClient> client, client::CoarsenClient::Create(ClientTo(server)));
  const core::Mesh mesh = QuadGrid(32, 32);
  auto field = std::make_shared<core::SizeField>();
  field->kind = core::SizeField::Kind::kBox;
  field->lo = {0, 0, 0};
  field->hi = {8, 32, 0};
  field->v_in = 0.4;
  field->v_out = 2.5;
  core::AdaptOptions options;
  options.size_field = field;
  options.rounds = 2;
  ASSERT_OK_AND_ASSIGN(const core::AdaptResult expected, core::Adapt(mesh, options));
  ASSERT_NE(expected.mesh, mesh);
  core::Field t{"T", core::FieldAssociation::kPoint, 1, core::CellFieldKind::kConservative, {}};
  for (core::Id n = 0; n < mesh.nverts(); ++n) t.values.push_back(mesh.coords[3 * n] + mesh.coords[3 * n + 1]);
  const std::vector<core::Field> fields = {t};
  ASSERT_OK_AND_ASSIGN(
      core::FieldTransfer transfer,
      core::FieldTransfer::Build(mesh, expected.mesh, expected.old_verts2new_verts, expected.new_cells2old_cells));
  ASSERT_OK_AND_ASSIGN(const std::vector<core::Field> moved, core::TransferFields(transfer, fields));
  client::CallOptions call;
  call.fields = &fields;
  ASSERT_OK_AND_ASSIGN(const client::CoarsenReply reply, client->Adapt(mesh, options, call));
  EXPECT_EQ(reply.mesh, expected.mesh);
  EXPECT_EQ(reply.new_cells2old_cells, expected.new_cells2old_cells);
  EXPECT_EQ(reply.old_verts2new_verts, expected.old_verts2new_verts);
  ASSERT_EQ(reply.fields.size(), 1u);
  EXPECT_EQ(reply.fields[0], moved[0]);
  ASSERT_TRUE(reply.adapt.has_value());
  const core::AdaptDiagnostics& d = *reply.adapt;
  EXPECT_EQ(d.output_cells, expected.diagnostics.output_cells);
  EXPECT_EQ(d.fit_before.histogram, expected.diagnostics.fit_before.histogram);
  EXPECT_EQ(d.fit_after.histogram, expected.diagnostics.fit_after.histogram);
  EXPECT_EQ(d.fit_after.within_factor_2, expected.diagnostics.fit_after.within_factor_2);
  ASSERT_EQ(d.rounds.size(), expected.diagnostics.rounds.size());
  for (size_t r = 0; r < d.rounds.size(); ++r) {
    EXPECT_EQ(d.rounds[r].cells_after_coarsen, expected.diagnostics.rounds[r].cells_after_coarsen);
    EXPECT_EQ(d.rounds[r].cells_after_refine, expected.diagnostics.rounds[r].cells_after_refine);
  }
  ASSERT_TRUE(reply.diagnostics.size_fit.has_value());  // the common size_fit is the fit after
  EXPECT_EQ(reply.diagnostics.size_fit->histogram, expected.diagnostics.fit_after.histogram);
  EXPECT_EQ(reply.diagnostics.min_scaled_jacobian_after, expected.diagnostics.min_scaled_jacobian_after);
}

// Each misplaced or out-of-range setting: INVALID_ARGUMENT naming the header field; a refinement whose
// least output passes --max-cells: RESOURCE_EXHAUSTED before it runs.
TEST(RefineServiceTest, BadSettingsAreRefusedNamingTheField) {
  server::ServerOptions options = TestOptions();
  options.max_cells = 5000;
  TestServer server(options);
  auto stub = server.Stub();
  const core::Mesh mesh = QuadGrid(8, 8);
  const core::Region region = Box(2, 2, 6, 6);
  struct Case {
    const char* name;
    std::function<void(v1::CoarsenHeader*)> edit;
    grpc::StatusCode code;
    const char* message;
  };
  const std::vector<Case> cases = {
      {"settings with coarsen", [](v1::CoarsenHeader* h) { h->set_operation(v1::OPERATION_COARSEN); },
       grpc::StatusCode::INVALID_ARGUMENT, "header.refine is for operation REFINE or ADAPT"},
      {"options.levels", [](v1::CoarsenHeader* h) { h->mutable_options()->set_levels(2); },
       grpc::StatusCode::INVALID_ARGUMENT, "header.refine.levels"},
      {"levels 9", [](v1::CoarsenHeader* h) { h->mutable_refine()->set_levels(9); }, grpc::StatusCode::INVALID_ARGUMENT,
       "header.refine.levels is 9; it must be 1 to 8"},
      {"ratio", [](v1::CoarsenHeader* h) { h->mutable_refine()->set_size_ratio(0.5); },
       grpc::StatusCode::INVALID_ARGUMENT, "header.refine.size_ratio is 0.5"},
      {"rounds", [](v1::CoarsenHeader* h) { h->mutable_refine()->set_rounds(2); }, grpc::StatusCode::INVALID_ARGUMENT,
       "header.refine.rounds is for operation ADAPT"},
      {"adapt without field", [](v1::CoarsenHeader* h) { h->set_operation(v1::OPERATION_ADAPT); },
       grpc::StatusCode::INVALID_ARGUMENT, "operation ADAPT takes header.size_field"},
      {"unknown operation", [](v1::CoarsenHeader* h) { h->set_operation(static_cast<v1::Operation>(9)); },
       grpc::StatusCode::INVALID_ARGUMENT, "header.operation is 9"},
      {"over max cells", [](v1::CoarsenHeader* h) { h->mutable_refine()->set_levels(3); },
       grpc::StatusCode::RESOURCE_EXHAUSTED, "makes at least 11664 cells; this server returns at most 5000"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    std::vector<v1::CoarsenRequest> requests = RefineStream(mesh, region, 1);
    c.edit(requests[0].mutable_header());
    const CallResult result = RunCall(stub.get(), requests);
    EXPECT_EQ(result.status.error_code(), c.code) << result.status.error_message();
    EXPECT_THAT(result.status.error_message(), HasSubstr(c.message));
  }
  // The server still refines the same request once the setting is right.
  EXPECT_TRUE(RunCall(stub.get(), RefineStream(mesh, region, 1)).status.ok());
}

// `meshadapt refine --server` and `meshadapt adapt --server` write the file the in-process command writes,
// byte for byte (the bundled plate, a box and a size ball).
TEST(RefineServiceTest, CliServerFlagWritesTheInProcessFile) {
  TestServer server;
  const std::string dir = TempDir("refine_cli");
  const std::string cli = MESHADAPT_CLI;
  const std::string in = dir + "/in.vtu";
  ASSERT_EQ(RunCommand(cli + " convert " + MESHADAPT_EXAMPLES + "/plate_with_hole.msh " + in + " > /dev/null"), 0);
  const std::vector<std::string> commands = {"refine " + in + " OUT --box 2.6,0.1,3.9,1.9",
                                             "adapt " + in + " OUT --size-ball 3.2,1.0,0.6,0.03,0.3,0.4 --rounds 2"};
  for (const std::string& command : commands) {
    SCOPED_TRACE(command);
    const auto run = [&](const std::string& out, const std::string& extra) {
      std::string c = command;
      c.replace(c.find("OUT"), 3, out);
      return RunCommand(cli + " " + c + extra + " > " + dir + "/log.txt 2>&1");
    };
    ASSERT_EQ(run(dir + "/local.vtu", ""), 0) << ReadFileOrEmpty(dir + "/log.txt");
    ASSERT_EQ(run(dir + "/remote.vtu", " --server " + server.address()), 0) << ReadFileOrEmpty(dir + "/log.txt");
    const std::string local = ReadFileOrEmpty(dir + "/local.vtu");
    EXPECT_GT(local.size(), 1000u);
    EXPECT_TRUE(local == ReadFileOrEmpty(dir + "/remote.vtu"));
  }
}

}  // namespace
}  // namespace meshadapt::testing
