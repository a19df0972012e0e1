// SPDX-License-Identifier: Apache-2.0
// MeshAdaptService end to end on an in-process server on 127.0.0.1:0: round trips, equality with the
// in-process core, big meshes, every bad input, limits, cancellation, deadlines, saturation, concurrency,
// server info, health, reflection, metrics.

#include <chrono>
#include <cmath>
#include <future>
#include <limits>
#include <thread>

#include "clients/coarsen_client.h"
#include "core/validate.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "meshadapt_testing/reflection.pb.h"
#include "proto/wire/mesh_wire.h"
#include "tests/server/test_util.h"
#include "tests/testing/coarsen_checks.h"
#include "tests/testing/mesh_builders.h"
#include "tests/testing/status_matchers.h"

namespace meshadapt::testing {
namespace {

using ::testing::HasSubstr;
using Clock = std::chrono::steady_clock;

double MsSince(Clock::time_point t) { return std::chrono::duration<double, std::milli>(Clock::now() - t).count(); }

// Expects a call to fail with `code` and a message containing `substring`.
#define EXPECT_CALL_STATUS(result, code, substring)                                     \
  do {                                                                                  \
    EXPECT_EQ((result).status.error_code(), (code)) << (result).status.error_message(); \
    EXPECT_THAT((result).status.error_message(), HasSubstr(substring));                 \
  } while (0)

using ::meshadapt::testing::ExpectSameDiagnostics;

std::string Sha(const core::Mesh& mesh) {
  const std::array<uint8_t, 32> sha = wire::MeshSha256(mesh);
  return std::string(sha.begin(), sha.end());
}

core::Mesh PlateLike() {
  core::Mesh mesh = Perturb(QuadGrid(40, 30), 0.15, 11);
  SplitBlocks(&mesh, 20, 1, 2);
  return mesh;
}

TEST(ServiceTest, QuadDryRunRoundTrip) {
  TestServer server;
  auto stub = server.Stub();
  const core::Mesh mesh = PlateLike();
  const core::Region region = Box(5, 5, 30, 25);
  const CallResult result = RunCall(stub.get(), RequestStream(mesh, &region, 1, /*dry_run=*/true, 4096));
  ASSERT_TRUE(result.status.ok()) << result.status.error_message();
  EXPECT_EQ(result.mesh, mesh);
  ASSERT_NE(result.summary(), nullptr);
  EXPECT_TRUE(result.summary()->dry_run());
  EXPECT_TRUE(result.summary()->unchanged());
  EXPECT_EQ(result.summary()->output_sha256(), Sha(mesh));
  ASSERT_NE(result.diagnostics(), nullptr);
  EXPECT_EQ(result.diagnostics()->coarsen().input_cells(), 1200u);
  EXPECT_EQ(result.diagnostics()->coarsen().output_cells(), 1200u);
  EXPECT_GT(result.diagnostics()->coarsen().region_cells_before(), 0u);
  // Progress comes in stage order; the last message is the summary.
  int last_stage = 0;
  for (const v1::CoarsenResponse& r : result.responses) {
    if (!r.has_progress()) continue;
    EXPECT_GE(r.progress().stage(), last_stage);
    EXPECT_NE(r.progress().stage(), v1::STAGE_COARSENING);  // a dry run does not coarsen
    last_stage = r.progress().stage();
  }
  EXPECT_TRUE(result.responses.back().has_summary());
}

TEST(ServiceTest, HexDryRunRoundTripWithoutRegion) {
  TestServer server;
  auto stub = server.Stub();
  core::Mesh mesh = Perturb(HexGrid(6, 5, 4), 0.1, 3);
  SplitBlocks(&mesh, 3, 4, 9);
  const CallResult result = RunCall(stub.get(), RequestStream(mesh, nullptr, 1, /*dry_run=*/true, 2048));
  ASSERT_TRUE(result.status.ok()) << result.status.error_message();
  EXPECT_EQ(result.mesh, mesh);
  EXPECT_EQ(result.summary()->output_sha256(), Sha(mesh));
  EXPECT_EQ(result.summary()->input_cells(), 120u);
}

TEST(ServiceTest, ReversedMeshComesBackReorientedWithAWarning) {
  TestServer server;
  auto stub = server.Stub();
  core::Mesh mesh = QuadGrid(4, 4);
  for (core::Id c = 0; c < mesh.ncells(); ++c) std::swap(mesh.cell2verts[4 * c + 1], mesh.cell2verts[4 * c + 3]);
  const CallResult result = RunCall(stub.get(), RequestStream(mesh, nullptr, 1, /*dry_run=*/true));
  ASSERT_TRUE(result.status.ok()) << result.status.error_message();
  core::Mesh expected = mesh;
  ASSERT_OK(core::Validate(&expected));
  EXPECT_EQ(result.mesh, expected);
  ASSERT_EQ(result.diagnostics()->warnings_size(), 1);
  EXPECT_THAT(result.diagnostics()->warnings(0), HasSubstr("numbered clockwise"));
}

TEST(ServiceTest, QuadCoarseningEqualsInProcessCoreByteForByte) {
  TestServer server;
  auto stub = server.Stub();
  const core::Mesh mesh = PlateLike();
  for (int levels : {1, 2}) {
    SCOPED_TRACE(levels);
    const core::Region region = Box(4, 4, 36, 26);
    const core::CoarsenResult expected = CoarsenInProcess(mesh, region, levels);
    ASSERT_LT(expected.mesh.ncells(), mesh.ncells());
    const CallResult result = RunCall(stub.get(), RequestStream(mesh, &region, levels, false, 8192));
    ASSERT_TRUE(result.status.ok()) << result.status.error_message();
    EXPECT_EQ(result.mesh, expected.mesh);  // coordinates compared bit for bit
    EXPECT_EQ(result.summary()->output_sha256(), Sha(expected.mesh));
    EXPECT_EQ(result.old2new, expected.old_verts2new_verts);
    EXPECT_EQ(result.new2old, expected.new_cells2old_cells);
    ExpectSameDiagnostics(wire::DiagnosticsFromProto(result.diagnostics()->coarsen()), expected.diagnostics);
    EXPECT_FALSE(result.summary()->unchanged());
    std::vector<std::string> stages;
    for (const v1::StageTiming& t : result.summary()->stage_timings()) stages.push_back(t.stage());
    EXPECT_THAT(stages, ::testing::ElementsAre("receive", "queue", "validate", "coarsen", "checksum", "send"));
  }
}

TEST(ServiceTest, ClientLibraryMatchesInProcess) {
  TestServer server;
  client::ClientOptions options;
  options.target = server.address();
  options.chunk_bytes = 16384;
  ASSERT_OK_AND_ASSIGN(std::unique_ptr<client::CoarsenClient> client, client::CoarsenClient::Create(options));
  const core::Mesh mesh = PlateLike();
  core::CoarsenOptions coarsen;
  coarsen.region.kind = core::Region::Kind::kCells;
  for (core::Id c = 0; c < mesh.ncells(); ++c) {
    if (mesh.cell_blocks[c] == 2) coarsen.region.cells.push_back(c);
  }
  coarsen.levels = 2;
  const core::CoarsenResult expected = CoarsenInProcess(mesh, coarsen.region, 2);
  std::vector<std::string> stages;
  client::CallOptions call;
  call.request_id = "client-test-1";
  call.on_progress = [&](const std::string& stage, double) { stages.push_back(stage); };
  ASSERT_OK_AND_ASSIGN(client::CoarsenReply reply, client->Coarsen(mesh, coarsen, call));
  EXPECT_EQ(reply.mesh, expected.mesh);
  EXPECT_EQ(reply.old_verts2new_verts, expected.old_verts2new_verts);
  EXPECT_EQ(reply.new_cells2old_cells, expected.new_cells2old_cells);
  ExpectSameDiagnostics(reply.diagnostics, expected.diagnostics);
  EXPECT_EQ(reply.request_id, "client-test-1");
  EXPECT_EQ(reply.sha256_hex.size(), 64u);
  EXPECT_THAT(stages, ::testing::Contains("coarsening"));

  ASSERT_OK_AND_ASSIGN(client::ServerInfo info, client->GetServerInfo());
  EXPECT_EQ(info.api, "meshadapt.v1");
  EXPECT_EQ(info.version, MESHADAPT_VERSION);
  EXPECT_THAT(info.cell_types, ::testing::ElementsAre(core::CellType::kQuad4, core::CellType::kHex8));
  EXPECT_EQ(info.workers, 2u);
  EXPECT_EQ(info.max_levels, 64);
  EXPECT_EQ(info.max_message_bytes, 4u << 20);
}

// Fields sent with the mesh come back carried onto the output exactly as core::TransferFields does it
// in-process, with one transfer report each; a non-finite value is refused naming the field and node.
TEST(ServiceTest, FieldsComeBackTransferredAsInProcess) {
  TestServer server;
  client::ClientOptions options;
  options.target = server.address();
  options.chunk_bytes = 4096;
  ASSERT_OK_AND_ASSIGN(std::unique_ptr<client::CoarsenClient> client, client::CoarsenClient::Create(options));
  core::Mesh mesh = testing::HexGrid(10, 10, 10, 0.1);
  testing::SplitBlocks(&mesh, 0.5, 1, 2);
  std::vector<core::Field> fields(3);
  fields[0] = {"T", core::FieldAssociation::kPoint, 1, core::CellFieldKind::kConservative, {}};
  fields[1] = {"density", core::FieldAssociation::kCell, 2, core::CellFieldKind::kConservative, {}};
  fields[2] = {"material", core::FieldAssociation::kCell, 1, core::CellFieldKind::kCategorical, {}};
  for (core::Id n = 0; n < mesh.nverts(); ++n) {
    fields[0].values.push_back(1 + mesh.coords[3 * n] - 2 * mesh.coords[3 * n + 1] + 3 * mesh.coords[3 * n + 2]);
  }
  for (core::Id c = 0; c < mesh.ncells(); ++c) {
    fields[1].values.push_back(std::sin(c * 0.1));
    fields[1].values.push_back(2.0);
    fields[2].values.push_back(mesh.cell_blocks[c]);
  }
  core::CoarsenOptions coarsen;
  coarsen.region = testing::BoxRegion(0.0, 0.2, 0.2, 0.8, 0.8, 0.8);
  const core::CoarsenResult expected = CoarsenInProcess(mesh, coarsen.region, 1);
  ASSERT_LT(expected.mesh.ncells(), mesh.ncells());
  ASSERT_OK_AND_ASSIGN(core::FieldTransfer transfer,
                       core::FieldTransfer::Build(mesh, expected.mesh, expected.old_verts2new_verts,
                                                  expected.new_cells2old_cells));
  std::vector<core::FieldTransferReport> reports;
  ASSERT_OK_AND_ASSIGN(std::vector<core::Field> moved, core::TransferFields(transfer, fields, &reports));
  client::CallOptions call;
  call.fields = &fields;
  ASSERT_OK_AND_ASSIGN(client::CoarsenReply reply, client->Coarsen(mesh, coarsen, call));
  EXPECT_EQ(reply.mesh, expected.mesh);
  ASSERT_EQ(reply.fields.size(), 3u);
  for (size_t f = 0; f < 3; ++f) {
    EXPECT_EQ(reply.fields[f], moved[f]) << fields[f].name;  // bit for bit
    EXPECT_EQ(reply.field_reports[f].integral_before, reports[f].integral_before);
    EXPECT_EQ(reply.field_reports[f].integral_after, reports[f].integral_after);
  }
  EXPECT_NEAR(reports[1].integral_after, reports[1].integral_before, 1e-9 * std::abs(reports[1].integral_before));

  fields[0].values[17] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THAT(client->Coarsen(mesh, coarsen, call),
              StatusIs(absl::StatusCode::kInvalidArgument, "field 'T': field value of node 17"));
}

TEST(ServiceTest, HexCoarseningEqualsTheCore) {
  TestServer server;
  auto stub = server.Stub();
  const core::Mesh mesh = HexGrid(10, 10, 10);
  core::Region region;
  region.kind = core::Region::Kind::kBox;
  region.lo = {2, 2, 2};
  region.hi = {8, 8, 8};
  core::CoarsenOptions options;
  options.region = region;
  const absl::StatusOr<core::CoarsenResult> expected = core::Coarsen(mesh, options);
  const CallResult result = RunCall(stub.get(), RequestStream(mesh, &region, 1, false));
  if (expected.ok()) {
    ASSERT_TRUE(result.status.ok()) << result.status.error_message();
    EXPECT_EQ(result.mesh, expected->mesh);
    EXPECT_EQ(result.old2new, expected->old_verts2new_verts);
    EXPECT_EQ(result.new2old, expected->new_cells2old_cells);
    ExpectSameDiagnostics(wire::DiagnosticsFromProto(result.diagnostics()->coarsen()), expected->diagnostics);
  } else {
    // Today: UNIMPLEMENTED from the core, passed through with its message.
    EXPECT_EQ(static_cast<int>(result.status.error_code()), static_cast<int>(expected.status().code()));
    EXPECT_EQ(result.status.error_message(), expected.status().message());
  }
}

// A per-request thread budget: the same bytes as the core on one thread. --workers x --threads-per-request
// beyond the CPUs is refused unless --oversubscribe.
TEST(ServiceTest, ThreadsPerRequestGivesTheSameResult) {
  server::ServerOptions options = TestOptions();
  options.workers = 1;
  options.threads_per_request = 2;
  options.oversubscribe = true;  // CI machines may have one CPU
  TestServer server(options);
  auto stub = server.Stub();
  const core::Mesh mesh = HexGrid(34, 20, 30);  // more cells than one parallel chunk
  core::Region region;
  region.lo = {10, 5, 8};
  region.hi = {24, 15, 22};
  core::CoarsenOptions core_options;
  core_options.region = region;
  const absl::StatusOr<core::CoarsenResult> expected = core::Coarsen(mesh, core_options);
  ASSERT_TRUE(expected.ok()) << expected.status();
  const CallResult result = RunCall(stub.get(), RequestStream(mesh, &region, 1, false));
  ASSERT_TRUE(result.status.ok()) << result.status.error_message();
  EXPECT_EQ(result.mesh, expected->mesh);
  EXPECT_EQ(result.old2new, expected->old_verts2new_verts);
  EXPECT_EQ(result.new2old, expected->new_cells2old_cells);
  ExpectSameDiagnostics(wire::DiagnosticsFromProto(result.diagnostics()->coarsen()), expected->diagnostics);

  server::ServerOptions bad = TestOptions();
  bad.threads_per_request = 0;
  EXPECT_THAT(server::ResolveOptions(bad).status().message(), HasSubstr("--threads-per-request"));
  bad.threads_per_request = 2048;
  EXPECT_THAT(server::ResolveOptions(bad).status().message(), HasSubstr("--threads-per-request"));
  bad.threads_per_request = 2;
  bad.workers = 4096;  // x 2 is beyond any machine's CPUs here... and beyond --workers' range
  EXPECT_FALSE(server::ResolveOptions(bad).ok());
  bad.workers = 0;  // derived: CPUs / threads per request, at least 1
  bad.threads_per_request = 1;
  const absl::StatusOr<server::ServerOptions> derived = server::ResolveOptions(bad);
  ASSERT_TRUE(derived.ok()) << derived.status();
  EXPECT_GE(derived->workers, 1);
}

TEST(ServiceTest, MeshOver20MegabytesRoundTrips) {
  TestServer server;
  auto stub = server.Stub();
  const core::Mesh mesh = QuadGrid(760, 760);
  const auto requests = RequestStream(mesh, nullptr, 1, /*dry_run=*/true);
  size_t wire_bytes = 0;
  for (const auto& r : requests) {
    wire_bytes += r.ByteSizeLong();
    EXPECT_LE(r.ByteSizeLong(), size_t{1} << 20);
  }
  ASSERT_GT(wire_bytes, size_t{20} << 20);
  const auto start = Clock::now();
  const CallResult result = RunCall(stub.get(), requests);
  const double ms = MsSince(start);
  ASSERT_TRUE(result.status.ok()) << result.status.error_message();
  EXPECT_EQ(result.mesh, mesh);
  EXPECT_EQ(result.summary()->bytes_received(), wire_bytes);
  std::printf("[ figures ] %.1f MB dry_run round trip (%zu request messages): %.0f ms\n", wire_bytes / 1e6,
              requests.size(), ms);
}

// --- bad requests: every one is INVALID_ARGUMENT naming the problem ---

struct BadCase {
  const char* name;
  std::function<std::vector<v1::CoarsenRequest>()> requests;
  grpc::StatusCode code;
  const char* message;
};

std::vector<v1::CoarsenRequest> Good(const core::Mesh& mesh, const core::Region* region, size_t chunk = 1024) {
  return RequestStream(mesh, region, 1, false, chunk);
}

TEST(ServiceTest, EveryBadRequestIsRefusedNamingTheProblem) {
  TestServer server;
  auto stub = server.Stub();
  const core::Mesh mesh = QuadGrid(12, 10);
  const core::Region region = Box(2, 2, 9, 8);
  const std::vector<BadCase> cases = {
      {"chunk before the header",
       [&] {
         auto r = Good(mesh, &region);
         r.erase(r.begin());
         return r;
       },
       grpc::StatusCode::INVALID_ARGUMENT, "before the header"},
      {"second header",
       [&] {
         auto r = Good(mesh, &region);
         r.insert(r.begin() + 1, r[0]);
         return r;
       },
       grpc::StatusCode::INVALID_ARGUMENT, "second header"},
      {"empty message",
       [&] {
         auto r = Good(mesh, &region);
         r.insert(r.begin() + 1, v1::CoarsenRequest());
         return r;
       },
       grpc::StatusCode::INVALID_ARGUMENT, "neither a header nor a chunk"},
      {"chunk out of order",
       [&] {
         auto r = Good(mesh, &region);
         std::swap(r[1], r[2]);
         return r;
       },
       grpc::StatusCode::INVALID_ARGUMENT, "chunk out of order: chunk 1 arrived where chunk 0"},
      {"offset does not follow",
       [&] {
         auto r = Good(mesh, &region);
         r[2].mutable_chunk()->set_coordinates_offset(r[2].chunk().coordinates_offset() + 3);
         return r;
       },
       grpc::StatusCode::INVALID_ARGUMENT, "chunk out of order: chunk 1 has coordinates at offset"},
      {"more values than the header announces",
       [&] {
         auto r = Good(mesh, &region);
         r[0].mutable_header()->mutable_mesh()->set_node_count(mesh.nverts() - 1);
         return r;
       },
       grpc::StatusCode::INVALID_ARGUMENT, "counts do not match the header"},
      {"truncated stream",
       [&] {
         auto r = Good(mesh, &region);
         r.pop_back();
         return r;
       },
       grpc::StatusCode::INVALID_ARGUMENT, "truncated stream"},
      {"no header at all", [] { return std::vector<v1::CoarsenRequest>{}; }, grpc::StatusCode::INVALID_ARGUMENT,
       "ended before the header"},
      {"node id out of range",
       [&] {
         core::Mesh bad = mesh;
         bad.cell2verts[4 * 17 + 2] = bad.nverts() + 5;
         return Good(bad, &region);
       },
       grpc::StatusCode::INVALID_ARGUMENT, "invalid mesh: cell 17 corner 2 references node 148"},
      {"node id beyond 32 bits",
       [&] {
         auto r = Good(mesh, &region, 1 << 20);
         r[1].mutable_chunk()->set_connectivity(9, 4'000'000'000u);
         return r;
       },
       grpc::StatusCode::INVALID_ARGUMENT, "cell 2 references node 4000000000"},
      {"NaN coordinate",
       [&] {
         core::Mesh bad = mesh;
         bad.coords[3 * 40 + 1] = std::numeric_limits<double>::quiet_NaN();
         return Good(bad, &region);
       },
       grpc::StatusCode::INVALID_ARGUMENT, "node 40 has a non-finite coordinate"},
      {"unknown cell type",
       [&] {
         auto r = Good(mesh, &region);
         r[0].mutable_header()->mutable_mesh()->set_cell_type(static_cast<v1::CellType>(9));
         return r;
       },
       grpc::StatusCode::INVALID_ARGUMENT, "cell_type 9 is not a known cell type"},
      {"cell type not set",
       [&] {
         auto r = Good(mesh, &region);
         r[0].mutable_header()->mutable_mesh()->set_cell_type(v1::CELL_TYPE_UNSPECIFIED);
         return r;
       },
       grpc::StatusCode::INVALID_ARGUMENT, "CELL_TYPE_UNSPECIFIED"},
      {"empty mesh",
       [&] {
         auto r = Good(mesh, &region);
         r[0].mutable_header()->mutable_mesh()->set_cell_count(0);
         return r;
       },
       grpc::StatusCode::INVALID_ARGUMENT, "cell_count is 0"},
      {"region selecting nothing",
       [&] {
         const core::Region far = Box(100, 100, 200, 200);
         return Good(mesh, &far);
       },
       grpc::StatusCode::INVALID_ARGUMENT, "the region selects no cells"},
      {"region the core refuses",
       [&] {
         core::Region sphere;
         sphere.kind = core::Region::Kind::kSphere;
         sphere.radius = -1;
         return Good(mesh, &sphere);
       },
       grpc::StatusCode::INVALID_ARGUMENT, "region.radius = -1 must be positive"},
      {"cell id out of range",
       [&] {
         core::Region cells;
         cells.kind = core::Region::Kind::kCells;
         cells.cells = {3, 500};
         return Good(mesh, &cells);
       },
       grpc::StatusCode::INVALID_ARGUMENT, "500"},
      {"no region", [&] { return Good(mesh, nullptr); }, grpc::StatusCode::INVALID_ARGUMENT, "no region given"},
      {"levels out of range",
       [&] {
         auto r = Good(mesh, &region);
         r[0].mutable_header()->mutable_options()->set_levels(65);
         return r;
       },
       grpc::StatusCode::INVALID_ARGUMENT, "levels is 65"},
      {"feature angle out of range",
       [&] {
         auto r = Good(mesh, &region);
         r[0].mutable_header()->mutable_options()->set_feature_angle_deg(200);
         return r;
       },
       grpc::StatusCode::INVALID_ARGUMENT, "feature_angle_deg is 200"},
      {"negative hausd",
       [&] {
         auto r = Good(mesh, &region);
         r[0].mutable_header()->mutable_options()->set_hausd(-1);
         return r;
       },
       grpc::StatusCode::INVALID_ARGUMENT, "hausd is -1"},
      {"inverted cell",
       [&] {
         core::Mesh bad = mesh;
         bad.coords[3 * 14] += 3;  // an interior node pulled across its neighbours
         return Good(bad, &region);
       },
       grpc::StatusCode::INVALID_ARGUMENT, "invalid mesh:"},
      {"provenance in a request",
       [&] {
         auto r = Good(mesh, &region);
         r[0].mutable_header()->mutable_mesh()->set_provenance(true);
         return r;
       },
       grpc::StatusCode::INVALID_ARGUMENT, "responses only"},
      {"smoothing switched off",
       [&] {
         auto r = Good(mesh, &region);
         r[0].mutable_header()->mutable_options()->set_smoothing(false);
         return r;
       },
       grpc::StatusCode::UNIMPLEMENTED, "always smooths"},
  };
  for (const BadCase& c : cases) {
    SCOPED_TRACE(c.name);
    const CallResult result = RunCall(stub.get(), c.requests());
    EXPECT_CALL_STATUS(result, c.code, c.message);
    EXPECT_EQ(result.summary(), nullptr);
  }
  // The server is still fine.
  EXPECT_TRUE(RunCall(stub.get(), Good(mesh, &region)).status.ok());
  EXPECT_EQ(Health(server.address()), grpc::health::v1::HealthCheckResponse::SERVING);
}

TEST(ServiceTest, OverLimitIsResourceExhausted) {
  server::ServerOptions options = TestOptions();
  options.max_cells = 100;
  options.max_request_bytes = 200'000;
  options.max_message_bytes = 64 * 1024;
  options.max_memory_bytes = 1'000'000;
  TestServer server(options);
  auto stub = server.Stub();
  const core::Region region = Box(0, 0, 1000, 1000);
  {
    const core::Mesh mesh = QuadGrid(11, 10);
    const auto start = Clock::now();
    const CallResult result = RunCall(stub.get(), RequestStream(mesh, &region, 1, false));
    EXPECT_CALL_STATUS(result, grpc::StatusCode::RESOURCE_EXHAUSTED, "110 cells; this server accepts at most 100");
    EXPECT_LT(MsSince(start), 2000);
  }
  {
    // Refused on the header: the mesh cannot fit in --max-request-bytes.
    v1::CoarsenRequest header = Header(QuadGrid(10, 10), &region, 1, false);
    header.mutable_header()->mutable_mesh()->set_node_count(20000);
    const CallResult result = RunCall(stub.get(), {header});
    EXPECT_CALL_STATUS(result, grpc::StatusCode::RESOURCE_EXHAUSTED, "--max-request-bytes");
  }
  {
    // Refused on the header: the estimated memory is over --max-memory.
    v1::CoarsenRequest header = Header(QuadGrid(10, 10), &region, 1, false);
    header.mutable_header()->mutable_mesh()->set_node_count(8000);
    const CallResult result = RunCall(stub.get(), {header});
    EXPECT_CALL_STATUS(result, grpc::StatusCode::RESOURCE_EXHAUSTED, "--max-memory");
  }
  {
    // One message over --max-message-bytes: gRPC itself refuses it.
    const core::Mesh mesh = QuadGrid(9, 9);
    auto requests = RequestStream(mesh, &region, 1, false, 1 << 20);
    requests[1].mutable_chunk()->mutable_coordinates()->Resize(20000, 0.0);
    const CallResult result = RunCall(stub.get(), requests);
    EXPECT_EQ(result.status.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED) << result.status.error_message();
  }
  EXPECT_EQ(Health(server.address()), grpc::health::v1::HealthCheckResponse::SERVING);
}

TEST(ServiceTest, StreamPastMaxRequestBytesIsResourceExhausted) {
  server::ServerOptions options = TestOptions();
  const core::Mesh mesh = QuadGrid(60, 60);
  const core::Region region = Box(0, 0, 1000, 1000);
  auto requests = RequestStream(mesh, &region, 1, false, 8192);
  size_t total = 0;
  for (const auto& r : requests) total += r.ByteSizeLong();
  options.max_request_bytes = static_cast<int64_t>(total) - 100;  // the header's lower bound still fits
  TestServer server(options);
  auto stub = server.Stub();
  const CallResult result = RunCall(stub.get(), requests);
  EXPECT_CALL_STATUS(result, grpc::StatusCode::RESOURCE_EXHAUSTED, "(--max-request-bytes)");
}

// A 400 x 400 grid coarsened over most of its area: each pass takes a few hundred ms, so a cancel or a
// deadline arrives while the core runs.
core::Mesh SlowMesh() { return QuadGrid(400, 400); }
core::Region SlowRegion() { return Box(20, 20, 380, 380); }

TEST(ServiceTest, ClientCancelStopsTheCoreAndFreesTheWorker) {
  server::ServerOptions options = TestOptions();
  options.workers = 1;
  options.queue = 0;
  TestServer server(options);
  auto stub = server.Stub();
  const core::Mesh mesh = SlowMesh();
  const core::Region region = SlowRegion();
  CallSettings settings;
  // Cancelled once the first pass is done, so the core is in the middle of the second.
  settings.cancel_at = v1::STAGE_COARSENING;
  settings.cancel_above_fraction = 0;
  const CallResult result = RunCall(stub.get(), RequestStream(mesh, &region, 3, false), settings);
  const auto cancelled_at = Clock::now();
  EXPECT_EQ(result.status.error_code(), grpc::StatusCode::CANCELLED) << result.status.error_message();
  // The worker comes free once the core polls should_stop (between passes).
  ASSERT_TRUE(WaitFor([&] { return server.server().service().open_calls() == 0; }, std::chrono::seconds(5)));
  const double latency = MsSince(cancelled_at);
  EXPECT_EQ(server.server().service().pool().running(), 0);
  std::printf("[ figures ] cancel -> worker free: %.0f ms\n", latency);
  EXPECT_LT(latency, 3000);
  EXPECT_THAT(server.server().metrics().Text(),
              HasSubstr(R"(meshadapt_requests_total{code="CANCELLED",method="Coarsen"} 1)"));
  // The single worker takes the next job at once.
  const core::Mesh small = QuadGrid(10, 10);
  const core::Region small_region = Box(2, 2, 8, 8);
  EXPECT_TRUE(RunCall(stub.get(), RequestStream(small, &small_region, 1, false)).status.ok());
}

TEST(ServiceTest, DeadlineStopsTheCoreAndFreesTheWorker) {
  server::ServerOptions options = TestOptions();
  options.workers = 1;
  options.queue = 0;
  TestServer server(options);
  auto stub = server.Stub();
  const core::Mesh mesh = SlowMesh();
  const core::Region region = SlowRegion();
  CallSettings settings;
  settings.deadline = std::chrono::milliseconds(400);
  const auto start = Clock::now();
  const CallResult result = RunCall(stub.get(), RequestStream(mesh, &region, 3, false), settings);
  EXPECT_EQ(result.status.error_code(), grpc::StatusCode::DEADLINE_EXCEEDED) << result.status.error_message();
  const double client_ms = MsSince(start);
  ASSERT_TRUE(WaitFor([&] { return server.server().service().open_calls() == 0; }, std::chrono::seconds(5)));
  std::printf("[ figures ] deadline 400 ms: client status after %.0f ms, worker free after %.0f ms\n", client_ms,
              MsSince(start));
  EXPECT_LT(MsSince(start), 3400);
  EXPECT_THAT(server.server().metrics().Text(),
              HasSubstr(R"(meshadapt_requests_total{code="DEADLINE_EXCEEDED",method="Coarsen"} 1)"));
  const core::Mesh small = QuadGrid(10, 10);
  const core::Region small_region = Box(2, 2, 8, 8);
  EXPECT_TRUE(RunCall(stub.get(), RequestStream(small, &small_region, 1, false)).status.ok());
}

TEST(ServiceTest, SaturatedServerRefusesAtOnceAndStaysHealthy) {
  server::ServerOptions options = TestOptions();
  options.workers = 1;
  options.queue = 1;
  TestServer server(options);
  auto stub = server.Stub();
  const core::Mesh mesh = QuadGrid(20, 20);
  const core::Region region = Box(3, 3, 17, 17);
  const auto requests = RequestStream(mesh, &region, 1, false, 2048);
  // Two calls hold the two admission slots (workers + queue) mid-upload.
  OpenCall a(stub.get()), b(stub.get());
  ASSERT_TRUE(a.Send(requests[0]) && a.Send(requests[1]));
  ASSERT_TRUE(b.Send(requests[0]));
  ASSERT_TRUE(WaitFor([&] { return server.server().service().admission().admitted() == 2; }, std::chrono::seconds(5)));
  const auto start = Clock::now();
  const CallResult refused = RunCall(stub.get(), requests);
  EXPECT_CALL_STATUS(refused, grpc::StatusCode::RESOURCE_EXHAUSTED, "server busy: 2 requests in flight");
  EXPECT_LT(MsSince(start), 1000);
  EXPECT_EQ(Health(server.address()), grpc::health::v1::HealthCheckResponse::SERVING);
  EXPECT_EQ(Health(server.address(), "meshadapt.v1.MeshAdaptService"), grpc::health::v1::HealthCheckResponse::SERVING);
  // The held calls complete normally, and the slots come back.
  for (size_t i = 2; i < requests.size(); ++i) ASSERT_TRUE(a.Send(requests[i]));
  for (size_t i = 1; i < requests.size(); ++i) ASSERT_TRUE(b.Send(requests[i]));
  const CallResult ra = a.Close(mesh.nverts());
  const CallResult rb = b.Close(mesh.nverts());
  EXPECT_TRUE(ra.status.ok()) << ra.status.error_message();
  EXPECT_TRUE(rb.status.ok()) << rb.status.error_message();
  EXPECT_EQ(ra.mesh, rb.mesh);
  EXPECT_TRUE(RunCall(stub.get(), requests).status.ok());
  EXPECT_THAT(server.server().metrics().Text(),
              HasSubstr(R"(meshadapt_requests_total{code="RESOURCE_EXHAUSTED",method="Coarsen"} 1)"));
}

// Slow clients: streams that send a header and then nothing end after --idle-timeout and free their slots,
// so they cannot lock the server (workers 1 + queue 1: two such streams would hold every slot for ever).
TEST(ServiceTest, StalledUploadsEndAfterTheIdleTimeoutAndFreeTheirSlots) {
  server::ServerOptions options = TestOptions();
  options.workers = 1;
  options.queue = 1;
  options.idle_timeout_s = 0.5;
  TestServer server(options);
  auto stub = server.Stub();
  const core::Mesh mesh = QuadGrid(20, 20);
  const core::Region region = Box(3, 3, 17, 17);
  const auto requests = RequestStream(mesh, &region, 1, false, 2048);
  OpenCall a(stub.get()), b(stub.get());
  ASSERT_TRUE(a.Send(requests[0]));
  ASSERT_TRUE(b.Send(requests[0]) && b.Send(requests[1]));
  ASSERT_TRUE(WaitFor([&] { return server.server().service().admission().admitted() == 2; }, std::chrono::seconds(5)));
  const CallResult refused = RunCall(stub.get(), requests);
  EXPECT_CALL_STATUS(refused, grpc::StatusCode::RESOURCE_EXHAUSTED, "server busy");
  const auto start = Clock::now();
  ASSERT_TRUE(WaitFor([&] { return server.server().service().admission().admitted() == 0; }, std::chrono::seconds(5)));
  const double freed_ms = MsSince(start);
  std::printf("[ figures ] idle timeout 500 ms: both slots free after %.0f ms more\n", freed_ms);
  EXPECT_LT(freed_ms, 2000);
  const CallResult ra = a.Close(mesh.nverts());
  const CallResult rb = b.Close(mesh.nverts());
  EXPECT_CALL_STATUS(ra, grpc::StatusCode::UNAVAILABLE, "--idle-timeout");
  EXPECT_CALL_STATUS(rb, grpc::StatusCode::UNAVAILABLE, "--idle-timeout");
  // A client that keeps sending is never cut off, however long the whole upload takes.
  OpenCall slow(stub.get());
  for (const auto& request : requests) {
    ASSERT_TRUE(slow.Send(request));
    std::this_thread::sleep_for(std::chrono::milliseconds(150));
  }
  const CallResult slow_result = slow.Close(mesh.nverts());
  EXPECT_TRUE(slow_result.status.ok()) << slow_result.status.error_message();
  EXPECT_TRUE(RunCall(stub.get(), requests).status.ok());
}

TEST(ServiceTest, NonFiniteDurationsAreRefusedAtStart) {
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  for (const double bad : {nan, inf, -1.0}) {
    SCOPED_TRACE(bad);
    server::ServerOptions idle = TestOptions();
    idle.idle_timeout_s = bad;
    EXPECT_THAT(server::MeshAdaptServer::Start(idle).status().message(), HasSubstr("--idle-timeout"));
    server::ServerOptions grace = TestOptions();
    grace.grace_period_s = bad;
    EXPECT_THAT(server::MeshAdaptServer::Start(grace).status().message(), HasSubstr("--grace-period"));
  }
}

TEST(ServiceTest, LevelsZeroIsRefusedByTheClientAsInProcess) {
  TestServer server;
  client::ClientOptions options;
  options.target = server.address();
  auto client = client::CoarsenClient::Create(options);
  ASSERT_TRUE(client.ok()) << client.status();
  core::CoarsenOptions coarsen;
  coarsen.region = Box(2, 2, 6, 6);
  coarsen.levels = 0;
  const absl::StatusOr<client::CoarsenReply> remote = (*client)->Coarsen(QuadGrid(8, 8), coarsen);
  const absl::StatusOr<core::CoarsenResult> local = core::Coarsen(QuadGrid(8, 8), coarsen);
  ASSERT_FALSE(local.ok());
  EXPECT_EQ(remote.status(), local.status());
}

TEST(ServiceTest, MemoryIsReservedAsDataArrivesNotByTheHeader) {
  server::ServerOptions options = TestOptions();
  options.max_message_bytes = 64 * 1024;  // a header then reserves 6 x 4 x 64 KiB = 1.5 MiB
  options.max_memory_bytes = int64_t{8} << 20;
  TestServer server(options);
  auto stub = server.Stub();
  const server::Admission& admission = server.server().service().admission();
  const core::Region everywhere = Box(0, 0, 1000, 1000);
  // A header declaring a mesh whose estimate (6.9 MiB) nearly fills the budget, then nothing.
  v1::CoarsenRequest huge = Header(QuadGrid(10, 10), &everywhere, 1, false);
  huge.mutable_header()->mutable_mesh()->set_node_count(50000);
  OpenCall stalled(stub.get());
  ASSERT_TRUE(stalled.Send(huge));
  ASSERT_TRUE(WaitFor([&] { return admission.admitted() == 1; }, std::chrono::seconds(5)));
  EXPECT_LE(admission.memory_in_use(), int64_t{3} << 19);
  // A normal request (2.5 MiB) still fits beside it.
  const core::Mesh normal = QuadGrid(100, 100);
  const CallResult ok = RunCall(stub.get(), RequestStream(normal, &everywhere, 1, false, 32 * 1024));
  EXPECT_TRUE(ok.status.ok()) << ok.status.error_message();
  stalled.Cancel();
  stalled.Close(-1);
  ASSERT_TRUE(WaitFor([&] { return admission.admitted() == 0; }, std::chrono::seconds(5)));
  // Two uploads that really send 5.7 MiB each: the second is refused once its data passes the budget.
  const core::Mesh big = QuadGrid(150, 150);
  const auto requests = RequestStream(big, &everywhere, 1, false, 32 * 1024);
  OpenCall first(stub.get());
  for (const auto& request : requests) ASSERT_TRUE(first.Send(request));
  const int64_t eventual = server::kMemoryPerArrayByte * static_cast<int64_t>(wire::MeshArrayBytes(
                                                             core::CellType::kQuad4, big.nverts(), big.ncells()));
  ASSERT_TRUE(WaitFor([&] { return admission.memory_in_use() == eventual; }, std::chrono::seconds(5)));
  OpenCall second(stub.get());
  size_t sent = 0;
  while (sent < requests.size() && second.Send(requests[sent])) ++sent;
  const CallResult refused = second.Close(big.nverts());
  EXPECT_CALL_STATUS(refused, grpc::StatusCode::RESOURCE_EXHAUSTED, "the data received so far needs about");
  EXPECT_CALL_STATUS(refused, grpc::StatusCode::RESOURCE_EXHAUSTED, "--max-memory");
  const CallResult done = first.Close(big.nverts());
  EXPECT_TRUE(done.status.ok()) << done.status.error_message();
  EXPECT_EQ(admission.memory_in_use(), 0);
  EXPECT_TRUE(RunCall(stub.get(), requests).status.ok());
}

TEST(ServiceTest, EightConcurrentRequestsEqualInProcess) {
  TestServer server;
  const core::Mesh mesh = Perturb(QuadGrid(48, 40), 0.15, 21);
  std::vector<core::Region> regions;
  for (int i = 0; i < 8; ++i) regions.push_back(Box(2 + i, 3, 26 + 2 * i, 20 + i));
  std::vector<std::future<CallResult>> calls;
  for (int i = 0; i < 8; ++i) {
    calls.push_back(std::async(std::launch::async, [&, i] {
      auto stub = server.Stub();
      return RunCall(stub.get(), RequestStream(mesh, &regions[i], 1 + i % 2, false, 4096 << (i % 3)));
    }));
  }
  for (int i = 0; i < 8; ++i) {
    SCOPED_TRACE(i);
    const CallResult result = calls[i].get();
    ASSERT_TRUE(result.status.ok()) << result.status.error_message();
    const core::CoarsenResult expected = CoarsenInProcess(mesh, regions[i], 1 + i % 2);
    EXPECT_EQ(result.mesh, expected.mesh);
    EXPECT_EQ(result.old2new, expected.old_verts2new_verts);
    EXPECT_EQ(result.summary()->output_sha256(), Sha(expected.mesh));
  }
}

TEST(ServiceTest, HealthAndReflectionAreRegistered) {
  TestServer server;
  EXPECT_EQ(Health(server.address()), grpc::health::v1::HealthCheckResponse::SERVING);
  EXPECT_EQ(Health(server.address(), "meshadapt.v1.MeshAdaptService"), grpc::health::v1::HealthCheckResponse::SERVING);
  namespace reflection = ::meshadapt::testing::reflection;
  // The real method, with wire-compatible messages (see protos/meshadapt_testing/reflection.proto).
  std::shared_ptr<grpc::Channel> channel = Channel(server.address());
  const grpc::internal::RpcMethod method("/grpc.reflection.v1alpha.ServerReflection/ServerReflectionInfo",
                                         grpc::internal::RpcMethod::BIDI_STREAMING, channel);
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(5));
  std::unique_ptr<grpc::ClientReaderWriter<reflection::ServerReflectionRequest, reflection::ServerReflectionResponse>>
      stream(grpc::internal::ClientReaderWriterFactory<reflection::ServerReflectionRequest,
                                                       reflection::ServerReflectionResponse>::Create(channel.get(),
                                                                                                     method, &context));
  reflection::ServerReflectionRequest request;
  request.set_list_services("");
  ASSERT_TRUE(stream->Write(request));
  stream->WritesDone();
  reflection::ServerReflectionResponse response;
  std::vector<std::string> services;
  while (stream->Read(&response)) {
    for (const auto& s : response.list_services_response().service()) services.push_back(s.name());
  }
  EXPECT_TRUE(stream->Finish().ok());
  EXPECT_THAT(services, ::testing::IsSupersetOf({"meshadapt.v1.MeshAdaptService", "grpc.health.v1.Health"}));
}

TEST(ServiceTest, MetricsEndpointServesPrometheusText) {
  server::ServerOptions options = TestOptions();
  options.metrics_listen = "127.0.0.1:0";
  TestServer server(options);
  ASSERT_GT(server.server().metrics_port(), 0);
  auto stub = server.Stub();
  const core::Mesh mesh = QuadGrid(10, 10);
  const core::Region region = Box(2, 2, 8, 8);
  ASSERT_TRUE(RunCall(stub.get(), RequestStream(mesh, &region, 1, false)).status.ok());
  const core::Region nothing = Box(50, 50, 60, 60);
  RunCall(stub.get(), RequestStream(mesh, &nothing, 1, false));
  ASSERT_TRUE(WaitFor([&] { return server.server().service().open_calls() == 0; }, std::chrono::seconds(5)));
  const std::string text = HttpGet(server.server().metrics_port(), "/metrics");
  EXPECT_THAT(text, HasSubstr("200 OK"));
  for (const char* line : {R"(meshadapt_requests_total{code="OK",method="Coarsen"} 1)",
                           R"(meshadapt_requests_total{code="INVALID_ARGUMENT",method="Coarsen"} 1)",
                           R"(meshadapt_request_duration_seconds_count{method="Coarsen"} 2)",
                           R"(meshadapt_cells_total{direction="in"} 100)", R"(meshadapt_bytes_total{direction="in"})",
                           R"(meshadapt_bytes_total{direction="out"})", "meshadapt_in_flight_requests 0",
                           "meshadapt_queue_depth 0", "meshadapt_workers_busy 0"}) {
    EXPECT_THAT(text, HasSubstr(line));
  }
}

}  // namespace
}  // namespace meshadapt::testing
