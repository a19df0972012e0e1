// SPDX-License-Identifier: Apache-2.0
// Region-only requests (core/region_piece.h over the service): only the piece around the region travels,
// the client stitches the server's result back, and the output is the whole-mesh path's bit for bit.
#include <cstdio>
#include <fstream>
#include <memory>

#include "clients/coarsen_client.h"
#include "core/region_piece.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "proto/wire/mesh_wire.h"
#include "tests/server/test_util.h"
#include "tests/testing/mesh_builders.h"
#include "tests/testing/set_checks.h"
#include "tests/testing/status_matchers.h"

namespace meshadapt::testing {
namespace {

using P = std::array<double, 3>;

bool Near(double a, double b) { return std::abs(a - b) < 1e-9; }

core::CoarsenOptions BoxWithSets(core::Mesh* mesh, P lo, P hi) {
  core::CoarsenOptions o;
  o.region.kind = core::Region::Kind::kBox;
  o.region.lo = lo;
  o.region.hi = hi;
  SplitBlocks(mesh, 0.5 * (lo[0] + hi[0]), 1, 2);
  const int up = mesh->cell_type == core::CellType::kHex8 ? 2 : 1;
  o.sets.block_names = {{1, "left"}, {2, "right"}};
  o.sets.side_sets.push_back(SideSetWhere(*mesh, 1, "bottom", [up](const P& c) { return Near(c[up], 0); }));
  o.sets.node_sets.push_back(NodeSetWhere(*mesh, 2, "edge", [up](const P& x) { return Near(x[0], 0) && Near(x[up], 0); }));
  return o;
}

std::unique_ptr<client::CoarsenClient> Client(const TestServer& server) {
  client::ClientOptions options;
  options.target = server.address();
  absl::StatusOr<std::unique_ptr<client::CoarsenClient>> c = client::CoarsenClient::Create(options);
  EXPECT_TRUE(c.ok()) << c.status();
  return c.ok() ? *std::move(c) : nullptr;
}

// The region-only reply equals the whole-mesh reply and in-process Coarsen, and sends at most
// `max_share` of the whole request's bytes.
void ExpectRegionOnlyMatches(const core::Mesh& mesh, const core::CoarsenOptions& options, double max_share) {
  TestServer server;
  std::unique_ptr<client::CoarsenClient> client = Client(server);
  ASSERT_NE(client, nullptr);
  ASSERT_OK_AND_ASSIGN(const core::CoarsenResult local, core::Coarsen(mesh, options));
  ASSERT_LT(local.mesh.ncells(), mesh.ncells());
  ASSERT_OK_AND_ASSIGN(const client::CoarsenReply whole, client->Coarsen(mesh, options));
  ASSERT_OK_AND_ASSIGN(const client::CoarsenReply piece, client->CoarsenRegionOnly(mesh, options));
  for (const client::CoarsenReply* r : {&whole, &piece}) {
    EXPECT_TRUE(r->mesh == local.mesh);
    EXPECT_TRUE(r->old_verts2new_verts == local.old_verts2new_verts);
    EXPECT_TRUE(r->new_cells2old_cells == local.new_cells2old_cells);
    EXPECT_TRUE(r->sets == local.sets);
    EXPECT_EQ(r->diagnostics.region_cells_after, local.diagnostics.region_cells_after);
    EXPECT_EQ(r->diagnostics.min_scaled_jacobian_after, local.diagnostics.min_scaled_jacobian_after);
  }
  EXPECT_GT(piece.piece_cells, 0);
  EXPECT_EQ(whole.piece_cells, 0);
  EXPECT_LE(static_cast<double>(piece.bytes_sent), max_share * static_cast<double>(whole.bytes_sent))
      << piece.bytes_sent << " of " << whole.bytes_sent;
  EXPECT_LE(static_cast<double>(piece.bytes_received), max_share * static_cast<double>(whole.bytes_received))
      << piece.bytes_received << " of " << whole.bytes_received;
}

TEST(RegionOnlyTest, QuadPieceRequestIsBitIdenticalToTheWholeMesh) {
  core::Mesh mesh = QuadGrid(160, 120);
  const core::CoarsenOptions o = BoxWithSets(&mesh, {8, 0, 0}, {32, 16, 0});  // on the bottom, with the sets
  // 29 x 19 piece cells of 19200: 2.9% of the cells; the request also carries the rim ids.
  ExpectRegionOnlyMatches(mesh, o, 0.05);
}

TEST(RegionOnlyTest, HexPieceRequestIsBitIdenticalToTheWholeMesh) {
  core::Mesh mesh = HexGrid(40, 40, 30);
  const core::CoarsenOptions o = BoxWithSets(&mesh, {10, 10, 0}, {20, 20, 8});
  ExpectRegionOnlyMatches(mesh, o, 0.06);
}

// The middle 12 x 12 cells of a 20 x 20 grid.
core::Region MiddleBox() {
  core::Region box;
  box.lo = {4, 4, 0};
  box.hi = {16, 16, 0};
  return box;
}

// A whole-mesh request's reply carries none of the piece fields: an old client sees no change.
TEST(RegionOnlyTest, WholeMeshRepliesCarryNoPieceFields) {
  TestServer server;
  const core::Mesh mesh = QuadGrid(20, 20);
  const core::Region box = MiddleBox();
  const CallResult call = RunCall(server.Stub().get(), RequestStream(mesh, &box, 1, false));
  ASSERT_TRUE(call.status.ok()) << call.status.error_message();
  bool seen = false;
  for (const v1::CoarsenResponse& r : call.responses) {
    if (!r.has_output_mesh()) continue;
    seen = true;
    EXPECT_EQ(r.output_mesh().kept_cells(), 0u);
    EXPECT_EQ(r.output_mesh().kept_nodes(), 0u);
  }
  EXPECT_TRUE(seen);
}

TEST(RegionOnlyTest, BadPiecesAreRefusedNamingTheField) {
  TestServer server;
  const core::Mesh mesh = QuadGrid(20, 20);
  const core::Region box = MiddleBox();
  struct Case {
    std::function<void(v1::MeshPiece*)> edit;
    std::string message;
  };
  const std::vector<Case> cases = {
      {[](v1::MeshPiece* p) { p->add_frozen_nodes(441); }, "header.piece.frozen_nodes[0] is 441"},
      {[](v1::MeshPiece* p) { p->add_frozen_cells(400); }, "header.piece.frozen_cells[0] is 400"},
      {[](v1::MeshPiece* p) { p->set_input_min_scaled_jacobian(2); }, "header.piece.input_min_scaled_jacobian"},
      // Node (10, 10) belongs to region cells.
      {[](v1::MeshPiece* p) { p->add_frozen_nodes(10 + 21 * 10); }, "is a node of region cell"},
  };
  for (const Case& c : cases) {
    std::vector<v1::CoarsenRequest> stream = RequestStream(mesh, &box, 1, false);
    v1::MeshPiece* piece = stream[0].mutable_header()->mutable_piece();
    piece->set_input_min_scaled_jacobian(1);
    c.edit(piece);
    const CallResult call = RunCall(server.Stub().get(), stream);
    EXPECT_EQ(call.status.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << c.message;
    EXPECT_THAT(call.status.error_message(), ::testing::HasSubstr(c.message));
  }
}

// The legacy VTK text form of a quad mesh, for the CLI.
void WriteVtk(const core::Mesh& mesh, const std::string& path) {
  std::ofstream f(path);
  f << "# vtk DataFile Version 3.0\ngrid\nASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS " << mesh.nverts() << " double\n";
  for (core::Id v = 0; v < mesh.nverts(); ++v) {
    f << mesh.coords[3 * v] << " " << mesh.coords[3 * v + 1] << " " << mesh.coords[3 * v + 2] << "\n";
  }
  f << "CELLS " << mesh.ncells() << " " << 5 * mesh.ncells() << "\n";
  for (core::Id c = 0; c < mesh.ncells(); ++c) {
    f << 4;
    for (int i = 0; i < 4; ++i) f << " " << mesh.cell(c)[i];
    f << "\n";
  }
  f << "CELL_TYPES " << mesh.ncells() << "\n";
  for (core::Id c = 0; c < mesh.ncells(); ++c) f << "9\n";
}

// `meshadapt coarsen --server`: auto takes the piece (the rule: at most a quarter of the cells), always and
// never force a path; the three files are the in-process one byte for byte.
TEST(RegionOnlyTest, CliRegionOnlyGivesTheInProcessFile) {
  TestServer server;
  const std::string dir = TempDir("region_only_cli");
  WriteVtk(QuadGrid(120, 80), dir + "/in.vtk");
  const std::string cli = std::string(MESHADAPT_CLI) + " coarsen " + dir + "/in.vtk ";
  const std::string args = " --box 30,20,60,50 --levels 2";
  ASSERT_EQ(RunCommand(cli + dir + "/local.vtu" + args + " --report " + dir + "/local.json > /dev/null 2>&1"), 0);
  const std::string local = ReadFileOrEmpty(dir + "/local.vtu");

  ASSERT_GT(local.size(), 1000u);
  for (const std::string mode : {"auto", "always", "never"}) {
    SCOPED_TRACE(mode);
    const std::string out = dir + "/" + mode + ".vtu", err = dir + "/" + mode + ".txt";
    ASSERT_EQ(RunCommand(cli + out + args + " --server " + server.address() + " --region-only " + mode +
                         " --service-stats --report " + dir + "/" + mode + ".json > " + err + " 2>&1"),
              0)
        << ReadFileOrEmpty(err);
    EXPECT_EQ(ReadFileOrEmpty(out), local);
    EXPECT_EQ(ComparableReport(dir + "/" + mode + ".json"), ComparableReport(dir + "/local.json"));
    EXPECT_THAT(ReadFileOrEmpty(err), ::testing::HasSubstr(mode == "never" ? "service: whole mesh"
                                                                           : "service: region-only (a piece of"));
  }
  // A region as large as the mesh: auto sends the whole mesh.
  ASSERT_EQ(RunCommand(cli + dir + "/big.vtu --box -1,-1,200,200 --server " + server.address() +
                       " --service-stats > " + dir + "/big.txt 2>&1"),
            0);
  EXPECT_THAT(ReadFileOrEmpty(dir + "/big.txt"), ::testing::HasSubstr("service: whole mesh"));
}

}  // namespace
}  // namespace meshadapt::testing
