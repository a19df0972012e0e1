// SPDX-License-Identifier: Apache-2.0
// Gmsh MSH reader / writer: round trips in every version and encoding, exact hand-written files, files written
// by gmsh 4.8.4 (tests/data/gmsh), and every error path, with the line or byte offset each message names.
#include "core/io/gmsh.h"

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <random>
#include <set>
#include <string>
#include <tuple>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_replace.h"
#include "absl/strings/string_view.h"
#include "core/adjacency.h"
#include "core/io/io_util.h"
#include "core/io/mesh_file.h"
#include "core/mesh.h"
#include "core/validate.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "tests/testing/mesh_builders.h"
#include "tests/testing/status_matchers.h"

namespace meshadapt::io {
namespace {

using core::Id;
using core::LowerCellType;
using ::meshadapt::testing::StatusIs;
using ::testing::ElementsAre;
using ::testing::HasSubstr;

constexpr absl::StatusCode kInvalid = absl::StatusCode::kInvalidArgument;

// 1-based line of the first occurrence of `needle` in `text` (for the "name:LINE:" a message must carry).
int LineOf(absl::string_view text, absl::string_view needle) {
  const size_t at = text.find(needle);
  EXPECT_NE(at, absl::string_view::npos) << needle;
  return 1 + static_cast<int>(std::count(text.begin(), text.begin() + static_cast<ptrdiff_t>(at), '\n'));
}

std::string At(absl::string_view text, absl::string_view needle) {
  return absl::StrCat("t.msh:", LineOf(text, needle), ": ");
}

// Boundary facets of `mesh` as lower cells, tagged by the axis-aligned side they lie on (tag_base + side,
// side in 0..5 for -x +x -y +y -z +z), plus one vertex and one untagged edge / line so every lower kind and
// the zero tag appear.
MeshFile WithBoundary(core::Mesh mesh, int32_t tag_base) {
  MeshFile file;
  const std::vector<Id> facet2opp = core::BuildFacetAdjacency(mesh).value();
  const int nfv = core::VertsPerFacet(mesh.cell_type);
  double lo[3] = {1e300, 1e300, 1e300}, hi[3] = {-1e300, -1e300, -1e300};
  for (size_t i = 0; i < mesh.coords.size(); ++i) {
    lo[i % 3] = std::min(lo[i % 3], mesh.coords[i]);
    hi[i % 3] = std::max(hi[i % 3], mesh.coords[i]);
  }
  Id fv[4];
  for (Id f = 0; f < static_cast<Id>(facet2opp.size()); ++f) {
    if (facet2opp[f] != core::kNone) continue;
    core::FacetVerts(mesh, f, fv);
    int side = 0;
    for (int d = 0; d < 3; ++d) {
      bool all_lo = true, all_hi = true;
      for (int j = 0; j < nfv; ++j) {
        all_lo = all_lo && mesh.coords[3 * fv[j] + d] == lo[d];
        all_hi = all_hi && mesh.coords[3 * fv[j] + d] == hi[d];
      }
      if (all_lo) side = 2 * d;
      if (all_hi) side = 2 * d + 1;
    }
    file.lower.Add(nfv == 2 ? LowerCellType::kLine : LowerCellType::kQuad, fv, tag_base + side);
  }
  const Id* c0 = mesh.cell(0);
  file.lower.Add(LowerCellType::kVertex, c0, 99);
  const Id edge[2] = {c0[0], c0[1]};
  file.lower.Add(LowerCellType::kLine, edge, 0);
  if (mesh.cell_type == core::CellType::kHex8) {
    const Id tri[3] = {c0[0], c0[1], c0[2]};
    file.lower.Add(LowerCellType::kTriangle, tri, 7);
  }
  file.mesh = std::move(mesh);
  return file;
}

MeshFile QuadCase() {
  core::Mesh m = testing::QuadGrid(6, 4);
  testing::SplitBlocks(&m, 2.5, 1, 2);
  return WithBoundary(std::move(m), 10);
}

MeshFile HexCase() {
  core::Mesh m = testing::HexGrid(3, 3, 2);
  testing::SplitBlocks(&m, 1.5, 0, 5);  // block 0 must survive too (an entity with no physical tag)
  return WithBoundary(std::move(m), 20);
}

MeshFile PermutedHexCase() {
  core::Mesh m = testing::Permute(testing::Perturb(testing::HexGrid(4, 3, 3, 0.1), 0.2, 7), 11);
  testing::SplitBlocks(&m, 0.2, 3, 4);
  return WithBoundary(std::move(m), 30);
}

MeshFile PermutedQuadCase() {
  core::Mesh m = testing::Permute(testing::Perturb(testing::QuadGrid(7, 5, 0.3), 0.2, 3), 5);
  testing::SplitBlocks(&m, 1.0, -2, 6);
  return WithBoundary(std::move(m), 40);
}

WriteOptions Options(absl::string_view version, Encoding encoding) {
  WriteOptions o;
  o.gmsh_version = std::string(version);
  o.encoding = encoding;
  return o;
}

// ---------------------------------------------------------------------------------------------------------
// Round trips in each version x encoding.

using Format = std::tuple<std::string, Encoding>;

class GmshRoundTripTest : public ::testing::TestWithParam<Format> {
 protected:
  WriteOptions options() const { return Options(std::get<0>(GetParam()), std::get<1>(GetParam())); }

  void ExpectRoundTrip(const MeshFile& in) {
    ASSERT_OK_AND_ASSIGN(std::string bytes, FormatGmsh(in, options()));
    ASSERT_OK_AND_ASSIGN(MeshFile out, ParseGmsh(bytes, "t.msh"));
    EXPECT_TRUE(out.mesh == in.mesh);
    EXPECT_EQ(out.mesh.coords, in.mesh.coords);
    EXPECT_EQ(out.mesh.cell2verts, in.mesh.cell2verts);
    EXPECT_EQ(out.mesh.cell_blocks, in.mesh.cell_blocks);
    EXPECT_TRUE(out.lower == in.lower);
    EXPECT_EQ(out.lower.tags, in.lower.tags);
    EXPECT_THAT(out.warnings, ::testing::IsEmpty());
    // Through the generic entry point too (content sniffing).
    ASSERT_OK_AND_ASSIGN(MeshFile again, ParseMeshFile(bytes, "t.msh"));
    EXPECT_TRUE(again.mesh == in.mesh && again.lower == in.lower);
  }
};

TEST_P(GmshRoundTripTest, QuadGridWithBlocksAndBoundary) { ExpectRoundTrip(QuadCase()); }
TEST_P(GmshRoundTripTest, HexGridWithBlocksAndBoundary) { ExpectRoundTrip(HexCase()); }
TEST_P(GmshRoundTripTest, PermutedPerturbedHex) { ExpectRoundTrip(PermutedHexCase()); }
TEST_P(GmshRoundTripTest, PermutedPerturbedQuad) {
  MeshFile in = PermutedQuadCase();  // has block -2
  if (std::get<0>(GetParam()) == "4.1") {
    EXPECT_THAT(FormatGmsh(in, options()), StatusIs(absl::StatusCode::kInvalidArgument, "block id -2 is negative"));
    for (int32_t& b : in.mesh.cell_blocks) b = std::abs(b);
  }
  ExpectRoundTrip(in);
}

TEST_P(GmshRoundTripTest, MeshWithoutLowerCells) {
  MeshFile in;
  in.mesh = testing::Perturb(testing::HexGrid(2, 3, 2), 0.1, 1);
  ExpectRoundTrip(in);
}

TEST_P(GmshRoundTripTest, AwkwardCoordinatesRoundTripExactly) {
  MeshFile in;
  in.mesh = testing::QuadGrid(2, 1);
  const double odd[] = {0.1, 1.0 / 3.0, -0.0, 5e-324, 1.7976931348623157e308, -2.2250738585072014e-308};
  for (size_t i = 0; i < std::size(odd); ++i) in.mesh.coords[3 * i + 2] = odd[i];
  ASSERT_OK_AND_ASSIGN(std::string bytes, FormatGmsh(in, options()));
  ASSERT_OK_AND_ASSIGN(MeshFile out, ParseGmsh(bytes, "t.msh"));
  ASSERT_EQ(out.mesh.coords.size(), in.mesh.coords.size());
  EXPECT_EQ(0, std::memcmp(out.mesh.coords.data(), in.mesh.coords.data(), 8 * in.mesh.coords.size()));
}

TEST_P(GmshRoundTripTest, OutputIsDeterministic) {
  const MeshFile in = PermutedHexCase();
  ASSERT_OK_AND_ASSIGN(std::string a, FormatGmsh(in, options()));
  ASSERT_OK_AND_ASSIGN(std::string b, FormatGmsh(PermutedHexCase(), options()));
  EXPECT_EQ(a, b);
}

// Every prefix of a small file fails cleanly, until the prefix holds all of $EndElements.
TEST_P(GmshRoundTripTest, TruncationSweep) {
  MeshFile in;
  in.mesh = testing::HexGrid(1, 1, 2);
  testing::SplitBlocks(&in.mesh, 0.5, 1, 2);
  const Id quad[4] = {0, 3, 2, 1};
  in.lower.Add(LowerCellType::kQuad, quad, 8);
  ASSERT_OK_AND_ASSIGN(std::string bytes, FormatGmsh(in, options()));
  const size_t complete = bytes.find("$EndElements") + std::strlen("$EndElements");
  for (size_t len = 0; len < bytes.size(); ++len) {
    absl::StatusOr<MeshFile> r = ParseGmsh(absl::string_view(bytes).substr(0, len), "t.msh");
    if (len < complete) {
      ASSERT_THAT(r, StatusIs(kInvalid, "t.msh")) << "prefix of " << len << " bytes";
    } else {
      ASSERT_TRUE(r.ok()) << len << ": " << r.status();
    }
  }
}

// Random byte corruption must give a status, never a crash (or an id out of range).
TEST_P(GmshRoundTripTest, RandomCorruptionNeverCrashes) {
  MeshFile in = QuadCase();
  ASSERT_OK_AND_ASSIGN(const std::string bytes, FormatGmsh(in, options()));
  std::mt19937_64 rng(42);
  const char kBytes[] = {'0', '9', '-', ' ', '\n', '$', 'e', '.', '\0', '\x7f', '\xff', '\x01'};
  for (int trial = 0; trial < 1500; ++trial) {
    std::string bad = bytes;
    const int flips = 1 + static_cast<int>(rng() % 4);
    for (int f = 0; f < flips; ++f) {
      const size_t at = rng() % bad.size();
      bad[at] = (rng() % 2) ? kBytes[rng() % sizeof kBytes] : static_cast<char>(rng());
    }
    absl::StatusOr<MeshFile> r = ParseGmsh(bad, "t.msh");
    if (r.ok()) {
      for (Id v : r->mesh.cell2verts) ASSERT_TRUE(v >= 0 && v < r->mesh.nverts());
      for (Id v : r->lower.verts) ASSERT_TRUE(v >= 0 && v < r->mesh.nverts());
    } else {
      ASSERT_EQ(r.status().code(), kInvalid) << r.status();
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Gmsh, GmshRoundTripTest,
                         ::testing::Values(Format{"4.1", Encoding::kAscii}, Format{"4.1", Encoding::kBinary},
                                           Format{"2.2", Encoding::kAscii}, Format{"2.2", Encoding::kBinary}),
                         [](const ::testing::TestParamInfo<Format>& info) {
                           return absl::StrCat("v", std::get<0>(info.param) == "4.1" ? "41" : "22",
                                               std::get<1>(info.param) == Encoding::kAscii ? "Ascii" : "Binary");
                         });

// ---------------------------------------------------------------------------------------------------------
// Exact small files.

// Two quads side by side (nodes 1 2 3 along y=0, 4 5 6 along y=1) and three boundary lines.
constexpr absl::string_view kTwoQuads22 = R"($MeshFormat
2.2 0 8
$EndMeshFormat
$PhysicalNames
3
1 5 "bottom wall"
1 6 "right"
2 3 "plate"
$EndPhysicalNames
$Nodes
6
1 0 0 0
2 1 0 0
3 2.5 0 0
4 0 1 0
5 1 1 0
6 2.5 1.25 0
$EndNodes
$Elements
5
1 1 2 5 1 1 2
2 1 2 5 1 2 3
3 1 2 6 2 3 6
4 3 2 3 1 1 2 5 4
5 3 3 4 1 7 2 3 6 5
$EndElements
)";

// The same mesh in 4.1, nodes listed out of order in two blocks; the second surface entity has two
// physical tags (the first one counts), and unknown sections are skipped.
constexpr absl::string_view kTwoQuads41 = R"($MeshFormat
4.1 0 8
$EndMeshFormat
$PhysicalNames
3
1 5 "bottom wall"
1 6 "right"
2 3 "plate"
$EndPhysicalNames
$Comments
$Nodes are not here
$EndComments
$Entities
0 2 2 0
1 0 0 0 2.5 0 0 1 5 0
2 2.5 0 0 2.5 1.25 0 1 6 2 2 -3
1 0 0 0 1 1 0 1 3 0
2 1 0 0 2.5 1.25 0 2 4 9 0
$EndEntities
$Nodes
2 6 1 6
2 1 0 4
1
2
4
5
0 0 0
1 0 0
0 1 0
1 1 0
2 2 0 2
3
6
2.5 0 0
2.5 1.25 0
$EndNodes
$Elements
4 5 1 5
1 1 1 2
1 1 2
2 2 3
1 2 1 1
3 3 6
2 1 3 1
4 1 2 5 4
2 2 3 1
5 2 3 6 5
$EndElements
$NodeData
1
"temperature"
1
0.0
3
0
1
6
1 20
2 20
3 20
4 20
5 20
6 20
$EndNodeData
)";

TEST(GmshReaderTest, ExactTwoQuads22Ascii) {
  ASSERT_OK_AND_ASSIGN(MeshFile f, ParseGmsh(kTwoQuads22, "t.msh"));
  EXPECT_EQ(f.mesh.cell_type, core::CellType::kQuad4);
  EXPECT_THAT(f.mesh.coords, ElementsAre(0, 0, 0, 1, 0, 0, 2.5, 0, 0, 0, 1, 0, 1, 1, 0, 2.5, 1.25, 0));
  EXPECT_THAT(f.mesh.cell2verts, ElementsAre(0, 1, 4, 3, 1, 2, 5, 4));
  EXPECT_THAT(f.mesh.cell_blocks, ElementsAre(3, 4));
  EXPECT_THAT(f.lower.types, ElementsAre(LowerCellType::kLine, LowerCellType::kLine, LowerCellType::kLine));
  EXPECT_THAT(f.lower.offsets, ElementsAre(0, 2, 4, 6));
  EXPECT_THAT(f.lower.verts, ElementsAre(0, 1, 1, 2, 2, 5));
  EXPECT_THAT(f.lower.tags, ElementsAre(5, 5, 6));
  EXPECT_OK(core::Validate(&f.mesh));
}

TEST(GmshReaderTest, ExactTwoQuads41Ascii) {
  ASSERT_OK_AND_ASSIGN(MeshFile f, ParseGmsh(kTwoQuads41, "t.msh"));
  EXPECT_EQ(f.mesh.cell_type, core::CellType::kQuad4);
  // Dense ids follow file order: tags 1 2 4 5 3 6.
  EXPECT_THAT(f.mesh.coords, ElementsAre(0, 0, 0, 1, 0, 0, 0, 1, 0, 1, 1, 0, 2.5, 0, 0, 2.5, 1.25, 0));
  EXPECT_THAT(f.mesh.cell2verts, ElementsAre(0, 1, 3, 2, 1, 4, 5, 3));
  EXPECT_THAT(f.mesh.cell_blocks, ElementsAre(3, 4));
  EXPECT_THAT(f.lower.verts, ElementsAre(0, 1, 1, 4, 4, 5));
  EXPECT_THAT(f.lower.tags, ElementsAre(5, 5, 6));
  EXPECT_THAT(f.warnings, ::testing::IsEmpty());
  EXPECT_OK(core::Validate(&f.mesh));
}

TEST(GmshReaderTest, BothVersionsGiveTheSameGeometry) {
  ASSERT_OK_AND_ASSIGN(MeshFile a, ParseGmsh(kTwoQuads22, "a.msh"));
  ASSERT_OK_AND_ASSIGN(MeshFile b, ParseGmsh(kTwoQuads41, "b.msh"));
  EXPECT_DOUBLE_EQ(testing::Measure(a.mesh), testing::Measure(b.mesh));
  EXPECT_EQ(a.mesh.cell_blocks, b.mesh.cell_blocks);
  EXPECT_EQ(a.lower.tags, b.lower.tags);
}

TEST(GmshReaderTest, NegativePhysicalTagMeansReversedMembership) {
  // Gmsh writes -6 for a curve in physical group 6 whose orientation is reversed (Boundary{...} does that).
  const std::string text =
      absl::StrReplaceAll(kTwoQuads41, {{"2 2.5 0 0 2.5 1.25 0 1 6 2 2 -3", "2 2.5 0 0 2.5 1.25 0 1 -6 2 2 -3"}});
  ASSERT_NE(text, kTwoQuads41);
  ASSERT_OK_AND_ASSIGN(MeshFile f, ParseGmsh(text, "t.msh"));
  EXPECT_THAT(f.lower.tags, ElementsAre(5, 5, 6));
}

TEST(GmshReaderTest, Msh41WithoutEntitiesGivesBlockZero) {
  std::string text(kTwoQuads41);
  const size_t from = text.find("$Entities"), to = text.find("$EndEntities\n") + 13;
  text.erase(from, to - from);
  ASSERT_OK_AND_ASSIGN(MeshFile f, ParseGmsh(text, "t.msh"));
  EXPECT_THAT(f.mesh.cell_blocks, ElementsAre(0, 0));
  EXPECT_THAT(f.lower.tags, ElementsAre(0, 0, 0));
}

TEST(GmshReaderTest, Msh41EntityMissingFromEntitiesWarns) {
  const std::string text = absl::StrReplaceAll(kTwoQuads41, {{"2 2 3 1\n5 2 3 6 5", "2 8 3 1\n5 2 3 6 5"}});
  ASSERT_OK_AND_ASSIGN(MeshFile f, ParseGmsh(text, "t.msh"));
  EXPECT_THAT(f.mesh.cell_blocks, ElementsAre(3, 0));
  EXPECT_THAT(f.warnings, ElementsAre(HasSubstr("entity (dimension 2, tag 8)")));
}

TEST(GmshReaderTest, SparseOutOfOrderNodeTags22) {
  // Tags spread far apart (the sorted-table path of NodeTagMap) and listed out of order.
  constexpr absl::string_view kText = R"($MeshFormat
2.2 0 8
$EndMeshFormat
$Nodes
4
900000000 1 1 0
7 0 0 0
123456789012 1 0 0
42 0 1 0
$EndNodes
$Elements
2
10 3 1 1 7 123456789012 900000000 42
3 1 0 42 7
$EndElements
)";
  ASSERT_OK_AND_ASSIGN(MeshFile f, ParseGmsh(kText, "t.msh"));
  EXPECT_THAT(f.mesh.coords, ElementsAre(1, 1, 0, 0, 0, 0, 1, 0, 0, 0, 1, 0));
  EXPECT_THAT(f.mesh.cell2verts, ElementsAre(1, 2, 0, 3));
  EXPECT_THAT(f.mesh.cell_blocks, ElementsAre(1));
  EXPECT_THAT(f.lower.verts, ElementsAre(3, 1));
  EXPECT_THAT(f.lower.tags, ElementsAre(0));
}

TEST(GmshReaderTest, SparseOutOfOrderNodeTags41AndParametricNodes) {
  // Moderately sparse tags (the dense-table path), three blocks, two of them parametric: a curve node
  // carries u, a surface node u v after x y z.
  constexpr absl::string_view kText = R"($MeshFormat
4.1 0 8
$EndMeshFormat
$Nodes
3 4 3 60
1 4 1 1
60
1 0 0 0.5
2 1 1 2
30
3
1 1 0 0.25 0.75
0 1 0 0.5 0.5
0 2 0 1
21
0 0 0
$EndNodes
$Elements
1 1 21 21
2 1 3 1
21 21 60 30 3
$EndElements
)";
  ASSERT_OK_AND_ASSIGN(MeshFile f, ParseGmsh(kText, "t.msh"));
  EXPECT_THAT(f.mesh.coords, ElementsAre(1, 0, 0, 1, 1, 0, 0, 1, 0, 0, 0, 0));
  EXPECT_THAT(f.mesh.cell2verts, ElementsAre(3, 0, 1, 2));
}

// A hand-built binary file, optionally in the other byte order.
class BinBuilder {
 public:
  explicit BinBuilder(bool swap) : swap_(swap) {}
  BinBuilder& Text(absl::string_view s) {
    bytes_.append(s.data(), s.size());
    return *this;
  }
  template <typename T>
  BinBuilder& Put(T v) {
    if (swap_) BinaryCursor::SwapBytes(&v);
    bytes_.append(reinterpret_cast<const char*>(&v), sizeof v);
    return *this;
  }
  BinBuilder& I(int32_t v) { return Put(v); }
  BinBuilder& S(uint64_t v) { return Put(v); }
  BinBuilder& D(double v) { return Put(v); }
  size_t size() const { return bytes_.size(); }
  const std::string& bytes() const { return bytes_; }

 private:
  bool swap_;
  std::string bytes_;
};

// kTwoQuads41 in binary. *element_block_at gets the offset of the quad block header, *node_ref_at that of the
// last node tag of the last element.
std::string TwoQuads41Binary(bool swap, int32_t quad_type = 3, uint64_t last_node = 5,
                             size_t* element_block_at = nullptr, size_t* node_ref_at = nullptr) {
  BinBuilder b(swap);
  b.Text("$MeshFormat\n4.1 1 8\n").I(1).Text("\n$EndMeshFormat\n");
  b.Text("$Entities\n").S(0).S(2).S(2).S(0);
  b.I(1).D(0).D(0).D(0).D(2.5).D(0).D(0).S(1).I(5).S(0);
  b.I(2).D(2.5).D(0).D(0).D(2.5).D(1.25).D(0).S(1).I(6).S(2).I(2).I(-3);
  b.I(1).D(0).D(0).D(0).D(1).D(1).D(0).S(1).I(3).S(0);
  b.I(2).D(1).D(0).D(0).D(2.5).D(1.25).D(0).S(2).I(4).I(9).S(0);
  b.Text("\n$EndEntities\n$Nodes\n").S(2).S(6).S(1).S(6);
  b.I(2).I(1).I(0).S(4).S(1).S(2).S(4).S(5);
  for (double x : {0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 1.0, 1.0, 0.0}) b.D(x);
  b.I(2).I(2).I(0).S(2).S(3).S(6);
  for (double x : {2.5, 0.0, 0.0, 2.5, 1.25, 0.0}) b.D(x);
  b.Text("\n$EndNodes\n$Elements\n").S(4).S(5).S(1).S(5);
  b.I(1).I(1).I(1).S(2).S(1).S(1).S(2).S(2).S(2).S(3);
  b.I(1).I(2).I(1).S(1).S(3).S(3).S(6);
  if (element_block_at) *element_block_at = b.size();
  b.I(2).I(1).I(quad_type).S(1).S(4).S(1).S(2).S(5).S(4);
  b.I(2).I(2).I(3).S(1).S(5).S(2).S(3).S(6);
  if (node_ref_at) *node_ref_at = b.size();
  b.S(last_node);
  b.Text("\n$EndElements\n");
  return b.bytes();
}

std::string TwoQuads22Binary(bool swap, int32_t quad_type = 3, size_t* element_block_at = nullptr) {
  BinBuilder b(swap);
  b.Text("$MeshFormat\n2.2 1 8\n").I(1).Text("\n$EndMeshFormat\n$Nodes\n6\n");
  const double xyz[6][3] = {{0, 0, 0}, {1, 0, 0}, {2.5, 0, 0}, {0, 1, 0}, {1, 1, 0}, {2.5, 1.25, 0}};
  for (int i = 0; i < 6; ++i) b.I(i + 1).D(xyz[i][0]).D(xyz[i][1]).D(xyz[i][2]);
  b.Text("\n$EndNodes\n$Elements\n5\n");
  b.I(1).I(2).I(2).I(1).I(5).I(1).I(1).I(2).I(2).I(5).I(1).I(2).I(3);
  b.I(1).I(1).I(2).I(3).I(6).I(2).I(3).I(6);
  if (element_block_at) *element_block_at = b.size();
  b.I(quad_type).I(1).I(2).I(4).I(3).I(1).I(1).I(2).I(5).I(4);
  b.I(3).I(1).I(3).I(5).I(4).I(1).I(7).I(2).I(3).I(6).I(5);
  b.Text("\n$EndElements\n");
  return b.bytes();
}

TEST(GmshReaderTest, HandBuiltBinaryMatchesAsciiInBothByteOrders) {
  ASSERT_OK_AND_ASSIGN(MeshFile ascii41, ParseGmsh(kTwoQuads41, "a.msh"));
  ASSERT_OK_AND_ASSIGN(MeshFile ascii22, ParseGmsh(kTwoQuads22, "a.msh"));
  for (bool swap : {false, true}) {
    SCOPED_TRACE(swap ? "swapped" : "native");
    ASSERT_OK_AND_ASSIGN(MeshFile b41, ParseGmsh(TwoQuads41Binary(swap), "b.msh"));
    EXPECT_TRUE(b41.mesh == ascii41.mesh);
    EXPECT_TRUE(b41.lower == ascii41.lower);
    ASSERT_OK_AND_ASSIGN(MeshFile b22, ParseGmsh(TwoQuads22Binary(swap), "b.msh"));
    EXPECT_TRUE(b22.mesh == ascii22.mesh);
    EXPECT_TRUE(b22.lower == ascii22.lower);
  }
}

// ---------------------------------------------------------------------------------------------------------
// Errors: INVALID_ARGUMENT naming the file, the line or byte offset, and what was expected.

TEST(GmshErrorTest, UnsupportedVersions) {
  EXPECT_THAT(ParseGmsh("$MeshFormat\n3.0 0 8\n$EndMeshFormat\n", "t.msh"),
              StatusIs(kInvalid, "t.msh:2: unsupported MSH version '3.0'"));
  EXPECT_THAT(ParseGmsh("$MeshFormat\n4.2 0 8\n$EndMeshFormat\n", "t.msh"),
              StatusIs(kInvalid, "t.msh:2: unsupported MSH version '4.2'; meshadapt reads versions 2.2, 4.0 and 4.1"));
  // MSH 1.0 has no $MeshFormat at all.
  EXPECT_THAT(ParseGmsh("$NOD\n1\n1 0 0 0\n$ENDNOD\n", "t.msh"),
              StatusIs(kInvalid, "t.msh:1: expected '$MeshFormat', found '$NOD'"));
  EXPECT_THAT(ParseGmsh("$MeshFormat\n2.2 2 8\n$EndMeshFormat\n", "t.msh"),
              StatusIs(kInvalid, "t.msh:2: file type is 2"));
  EXPECT_THAT(ParseGmsh("", "t.msh"), StatusIs(kInvalid, "t.msh:1: expected '$MeshFormat', found end of file"));
}

TEST(GmshErrorTest, BinaryDataSizeMustBe8) {
  EXPECT_THAT(ParseGmsh("$MeshFormat\n4.1 1 4\n\x01\0\0\0\n$EndMeshFormat\n", "t.msh"),
              StatusIs(kInvalid, "t.msh:2: data size is 4"));
}

TEST(GmshErrorTest, BadEndiannessMarker) {
  BinBuilder b(false);
  b.Text("$MeshFormat\n4.1 1 8\n").I(7).Text("\n$EndMeshFormat\n");
  EXPECT_THAT(ParseGmsh(b.bytes(), "t.msh"),
              StatusIs(kInvalid, "t.msh: byte offset 20: expected the binary integer 1 (endianness check), found 7"));
}

TEST(GmshErrorTest, TruncatedAscii) {
  const absl::string_view text = kTwoQuads22.substr(0, kTwoQuads22.find("1 7 2 3 6 5") + 9);
  EXPECT_THAT(ParseGmsh(text, "t.msh"),
              StatusIs(kInvalid, absl::StrCat(At(text, "1 7 2 3 6"), "file ends where element node tag")));
  // Cut inside $Nodes, the count alone shows the file is too short.
  const absl::string_view nodes = kTwoQuads22.substr(0, kTwoQuads22.find("3 2.5 0 0") + 7);
  EXPECT_THAT(ParseGmsh(nodes, "t.msh"),
              StatusIs(kInvalid, absl::StrCat("t.msh:", LineOf(nodes, "$Nodes") + 1,
                                              ": $Nodes says 6 nodes, more than the rest of the file")));
  const absl::string_view last = kTwoQuads22.substr(0, kTwoQuads22.find("6 2.5 1.25 0") + 9);
  EXPECT_THAT(ParseGmsh(last, "t.msh"),
              StatusIs(kInvalid, At(last, "6 2.5 1.2") + "file ends where node z coordinate"));
}

TEST(GmshErrorTest, FewerNodesThanCounted) {
  const std::string text = absl::StrReplaceAll(kTwoQuads22, {{"$Nodes\n6\n", "$Nodes\n10\n"}});
  EXPECT_THAT(ParseGmsh(text, "t.msh"),
              StatusIs(kInvalid, At(text, "$EndNodes") + "expected node tag (an integer), found '$EndNodes'"));
  const std::string block41 = absl::StrReplaceAll(kTwoQuads41, {{"2 2 0 2\n", "2 2 0 3\n"}});
  EXPECT_THAT(ParseGmsh(block41, "t.msh"), StatusIs(kInvalid, At(block41, "2 2 0 3") + "node block holds 3 nodes"));
}

// Gmsh 4.8 writes a too-large $Nodes total when it re-saves nodes that sit on an entity without a physical
// group; the blocks are what the data follows, so that reads, with a warning.
TEST(GmshReaderTest, Msh41NodeTotalLargerThanBlocksWarns) {
  const std::string text41 = absl::StrReplaceAll(kTwoQuads41, {{"2 6 1 6", "2 12 1 6"}});
  ASSERT_OK_AND_ASSIGN(MeshFile f, ParseGmsh(text41, "t.msh"));
  EXPECT_EQ(f.mesh.nverts(), 6);
  EXPECT_THAT(f.warnings, ElementsAre(HasSubstr("the $Nodes header says 12 nodes, but its blocks hold 6")));
  size_t block_at = 0;
  std::string binary = TwoQuads41Binary(false, 3, 5, &block_at);
  const uint64_t twelve = 12;
  std::memcpy(&binary[binary.find("$Nodes\n") + 7 + 8], &twelve, 8);
  ASSERT_OK_AND_ASSIGN(MeshFile b, ParseGmsh(binary, "t.msh"));
  EXPECT_TRUE(b.mesh == f.mesh);
  EXPECT_THAT(b.warnings, ElementsAre(HasSubstr("the $Nodes header says 12 nodes, but its blocks hold 6")));
}

TEST(GmshErrorTest, FewerElementsThanCounted) {
  const std::string text = absl::StrReplaceAll(kTwoQuads22, {{"$Elements\n5\n", "$Elements\n6\n"}});
  EXPECT_THAT(ParseGmsh(text, "t.msh"), StatusIs(kInvalid, At(text, "$EndElements") + "expected element tag"));
  const std::string text41 = absl::StrReplaceAll(kTwoQuads41, {{"4 5 1 5", "4 4 1 5"}});
  EXPECT_THAT(ParseGmsh(text41, "t.msh"),
              StatusIs(kInvalid, At(text41, "2 2 3 1") + "element block holds 1 elements, but the $Elements header"));
}

TEST(GmshErrorTest, UnknownElementTypeAscii) {
  const std::string text = absl::StrReplaceAll(kTwoQuads22, {{"4 3 2 3 1 1 2 5 4", "4 10 2 3 1 1 2 5 4"}});
  EXPECT_THAT(ParseGmsh(text, "t.msh"),
              StatusIs(kInvalid, At(text, "4 10 2") + "element 4 has Gmsh type 10 (9-node second-order quadrangle)"));
  const std::string text41 = absl::StrReplaceAll(kTwoQuads41, {{"2 1 3 1\n4", "2 1 16 1\n4"}});
  EXPECT_THAT(ParseGmsh(text41, "t.msh"),
              StatusIs(kInvalid, At(text41, "2 1 16 1") + "element 4 has Gmsh type 16 (8-node second-order"));
}

TEST(GmshErrorTest, UnknownElementTypeBinary) {
  size_t at = 0;
  const std::string b41 = TwoQuads41Binary(false, 9, 5, &at);
  EXPECT_THAT(ParseGmsh(b41, "t.msh"),
              StatusIs(kInvalid, absl::StrCat("t.msh: byte offset ", at, ": element 4 has Gmsh type 9")));
  const std::string b22 = TwoQuads22Binary(true, 37, &at);
  EXPECT_THAT(ParseGmsh(b22, "t.msh"),
              StatusIs(kInvalid, absl::StrCat("t.msh: byte offset ", at, ": element 4 has Gmsh type 37")));
}

TEST(GmshErrorTest, MeshOfTrianglesIsRejected) {
  constexpr absl::string_view kText =
      "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\n3\n1 0 0 0\n2 1 0 0\n3 0 1 0\n$EndNodes\n"
      "$Elements\n1\n8 2 0 1 2 3\n$EndElements\n";
  EXPECT_THAT(ParseGmsh(kText, "t.msh"), StatusIs(kInvalid, "t.msh: cell 8 is a triangle"));
}

TEST(GmshErrorTest, GarbageToken) {
  const std::string text = absl::StrReplaceAll(kTwoQuads22, {{"5 1 1 0", "5 1 zz 0"}});
  EXPECT_THAT(ParseGmsh(text, "t.msh"),
              StatusIs(kInvalid, At(text, "5 1 zz") + "expected node y coordinate (a number), found 'zz'"));
  const std::string text41 = absl::StrReplaceAll(kTwoQuads41, {{"4 1 2 5 4", "4 1 2 5 four"}});
  EXPECT_THAT(ParseGmsh(text41, "t.msh"),
              StatusIs(kInvalid, At(text41, "5 four") + "expected element node tag (an integer), found 'four'"));
  const std::string between = absl::StrReplaceAll(kTwoQuads22, {{"$EndNodes\n", "$EndNodes\nhello\n"}});
  EXPECT_THAT(ParseGmsh(between, "t.msh"),
              StatusIs(kInvalid, At(between, "hello") + "expected a section header such as '$Nodes', found 'hello'"));
}

TEST(GmshErrorTest, MissingEndMarkers) {
  const std::string text = absl::StrReplaceAll(kTwoQuads22, {{"$EndNodes\n", ""}});
  EXPECT_THAT(ParseGmsh(text, "t.msh"),
              StatusIs(kInvalid, At(text, "$Elements") + "expected '$EndNodes', found '$Elements'"));
  const std::string no_end = absl::StrReplaceAll(kTwoQuads41, {{"$EndNodeData\n", ""}});
  EXPECT_THAT(ParseGmsh(no_end, "t.msh"),
              StatusIs(kInvalid, At(no_end, "$NodeData") + "section $NodeData has no $EndNodeData"));
  const std::string no_end_names = absl::StrReplaceAll(kTwoQuads22, {{"$EndPhysicalNames", "$EndPhysical"}});
  EXPECT_THAT(ParseGmsh(no_end_names, "t.msh"),
              StatusIs(kInvalid, At(no_end_names, "$EndPhysical") + "expected '$EndPhysicalNames', found '$EndPhysical'"));
  std::string binary = TwoQuads41Binary(false);
  binary.replace(binary.find("$EndNodes"), 9, "$EndNodez");
  EXPECT_THAT(ParseGmsh(binary, "t.msh"),
              StatusIs(kInvalid, absl::StrCat("t.msh: byte offset ", binary.find("$EndNodez"),
                                              ": expected '$EndNodes', found '$EndNodez'")));
}

TEST(GmshErrorTest, UndefinedNodeTag) {
  const std::string text = absl::StrReplaceAll(kTwoQuads22, {{"1 7 2 3 6 5", "1 7 2 3 77 5"}});
  EXPECT_THAT(ParseGmsh(text, "t.msh"),
              StatusIs(kInvalid, At(text, "3 77 5") +
                                     "element 5 references node tag 77, which the $Nodes section does not define"));
  const std::string text41 = absl::StrReplaceAll(kTwoQuads41, {{"5 2 3 6 5", "5 2 3 6 0"}});
  EXPECT_THAT(ParseGmsh(text41, "t.msh"),
              StatusIs(kInvalid, At(text41, "5 2 3 6 0") + "element 5 references node tag 0"));
  size_t at = 0;
  const std::string binary = TwoQuads41Binary(true, 3, 1000, nullptr, &at);
  EXPECT_THAT(ParseGmsh(binary, "t.msh"),
              StatusIs(kInvalid, absl::StrCat("t.msh: byte offset ", at, ": element 5 references node tag 1000")));
}

TEST(GmshErrorTest, DuplicateNodeTag) {
  const std::string text = absl::StrReplaceAll(kTwoQuads22, {{"5 1 1 0", "2 1 1 0"}});
  EXPECT_THAT(ParseGmsh(text, "t.msh"), StatusIs(kInvalid, At(text, "$Nodes") + "node tag 2 is defined twice"));
}

TEST(GmshErrorTest, HugeCountsDoNotAllocate) {
  const std::string ascii = absl::StrReplaceAll(kTwoQuads22, {{"$Nodes\n6\n", "$Nodes\n1000000000000000000\n"}});
  EXPECT_THAT(ParseGmsh(ascii, "t.msh"),
              StatusIs(kInvalid, At(ascii, "1000000000000000000") + "$Nodes says 1000000000000000000 nodes"));
  const std::string elems = absl::StrReplaceAll(kTwoQuads41, {{"4 5 1 5", "4 1000000000000000000 1 5"}});
  EXPECT_THAT(ParseGmsh(elems, "t.msh"), StatusIs(kInvalid, "$Elements says 1000000000000000000 elements"));

  // 4.1 binary: the $Nodes header's node count, then a node block's count, then an element block's count.
  std::string b = TwoQuads41Binary(false);
  const size_t nodes_at = b.find("$Nodes\n") + 7;
  std::string huge = b;
  const uint64_t big = 1000000000000000000ull;
  std::memcpy(&huge[nodes_at + 8], &big, 8);
  EXPECT_THAT(ParseGmsh(huge, "t.msh"),
              StatusIs(kInvalid, absl::StrCat("t.msh: byte offset ", nodes_at, ": $Nodes says ", big, " nodes")));
  huge = b;
  std::memcpy(&huge[nodes_at + 32 + 12], &big, 8);
  EXPECT_THAT(ParseGmsh(huge, "t.msh"), StatusIs(kInvalid, "node block holds 1000000000000000000 nodes"));
  size_t block_at = 0;
  huge = TwoQuads41Binary(false, 3, 5, &block_at);
  const uint64_t header_total = 1ull << 62;
  std::memcpy(&huge[huge.find("$Elements\n") + 10 + 8], &header_total, 8);
  std::memcpy(&huge[block_at + 12], &big, 8);
  EXPECT_THAT(ParseGmsh(huge, "t.msh"),
              StatusIs(kInvalid, absl::StrCat("t.msh: byte offset ", huge.find("$Elements\n") + 10, ": $Elements says ",
                                              header_total, " elements")));
  // 2.2 binary: the node count line.
  std::string b22 = TwoQuads22Binary(false);
  b22.replace(b22.find("$Nodes\n6\n"), 9, "$Nodes\n99999999999999\n");
  EXPECT_THAT(ParseGmsh(b22, "t.msh"), StatusIs(kInvalid, "file ends inside $Nodes: 99999999999999 nodes"));
}

TEST(GmshErrorTest, SectionOrderAndPresence) {
  EXPECT_THAT(ParseGmsh("$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\n1\n1 0 0 0\n$EndNodes\n", "t.msh"),
              StatusIs(kInvalid, "t.msh: the file has no $Elements section"));
  EXPECT_THAT(ParseGmsh("$MeshFormat\n2.2 0 8\n$EndMeshFormat\n", "t.msh"),
              StatusIs(kInvalid, "t.msh: the file has no $Nodes section"));
  EXPECT_THAT(ParseGmsh("$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Elements\n0\n$EndElements\n", "t.msh"),
              StatusIs(kInvalid, "t.msh:4: $Elements comes before $Nodes"));
  const std::string twice = absl::StrCat(kTwoQuads22, "$Nodes\n0\n$EndNodes\n");
  EXPECT_THAT(ParseGmsh(twice, "t.msh"), StatusIs(kInvalid, "t.msh:27: second $Nodes section"));
  EXPECT_THAT(ParseGmsh("$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$EndNodes\n", "t.msh"),
              StatusIs(kInvalid, "t.msh:4: '$EndNodes' closes a section that was never opened"));
}

TEST(GmshErrorTest, TruncatedBinaryAtEveryByte) {
  for (bool swap : {false, true}) {
    for (const std::string& bytes : {TwoQuads41Binary(swap), TwoQuads22Binary(swap)}) {
      const size_t complete = bytes.find("$EndElements") + 12;
      for (size_t len = 0; len < complete; ++len) {
        ASSERT_THAT(ParseGmsh(absl::string_view(bytes).substr(0, len), "t.msh"), StatusIs(kInvalid, "t.msh")) << len;
      }
    }
  }
}

TEST(GmshWriterTest, RejectsBadOptionsAndInput) {
  const MeshFile in = QuadCase();
  EXPECT_THAT(FormatGmsh(in, Options("3.0", Encoding::kAscii)), StatusIs(kInvalid, "Gmsh version '3.0'"));
  EXPECT_THAT(FormatGmsh(in, Options("4.1", Encoding::kBase64)), StatusIs(kInvalid, "not base64"));
  MeshFile same_dim = in;
  const Id quad[4] = {0, 1, 2, 3};
  same_dim.lower.Add(LowerCellType::kQuad, quad, 1);
  EXPECT_THAT(FormatGmsh(same_dim, Options("4.1", Encoding::kBinary)),
              StatusIs(kInvalid, "not of lower dimension than the QUAD4 mesh"));
  MeshFile bad = in;
  bad.mesh.cell2verts[3] = 1000;
  EXPECT_THAT(FormatGmsh(bad, Options("2.2", Encoding::kAscii)), StatusIs(kInvalid, "vertex 1000 is out of range"));
}

TEST(GmshWriterTest, Writes41EntitiesWithPhysicalTags) {
  MeshFile in;
  in.mesh = testing::QuadGrid(2, 1);
  in.mesh.cell_blocks = {0, 4};
  const Id edge[2] = {0, 1};
  in.lower.Add(LowerCellType::kLine, edge, 9);
  ASSERT_OK_AND_ASSIGN(std::string text, FormatGmsh(in, Options("4.1", Encoding::kAscii)));
  EXPECT_EQ(text,
            "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n"
            "$Entities\n0 1 2 0\n"
            "1 0 0 0 1 0 0 1 9 0\n"
            "1 0 0 0 1 1 0 0 0\n"
            "2 1 0 0 2 1 0 1 4 0\n"
            "$EndEntities\n"
            "$Nodes\n1 6 1 6\n2 2 0 6\n1\n2\n3\n4\n5\n6\n0 0 0\n1 0 0\n2 0 0\n0 1 0\n1 1 0\n2 1 0\n$EndNodes\n"
            "$Elements\n3 3 1 3\n2 1 3 1\n1 1 2 5 4\n2 2 3 1\n2 2 3 6 5\n1 1 1 1\n3 1 2\n$EndElements\n");
}

// ---------------------------------------------------------------------------------------------------------
// Files written by gmsh 4.8.4 from the .geo files next to them.

std::string DataPath(absl::string_view file) { return absl::StrCat(MESHADAPT_TEST_DATA, "/gmsh/", file); }

struct Expected {
  core::CellType type;
  std::set<int32_t> blocks;
  LowerCellType lower_type;
  std::set<int32_t> lower_tags;
};

void ExpectGmshFile(absl::string_view file, const Expected& want) {
  SCOPED_TRACE(file);
  ASSERT_OK_AND_ASSIGN(std::string bytes, ReadFileBytes(DataPath(file)));
  ASSERT_OK_AND_ASSIGN(MeshFile f, ParseGmsh(bytes, file));
  EXPECT_EQ(f.mesh.cell_type, want.type);
  EXPECT_GT(f.mesh.ncells(), 0);
  EXPECT_LT(f.mesh.ncells(), 300);
  EXPECT_EQ(std::set<int32_t>(f.mesh.cell_blocks.begin(), f.mesh.cell_blocks.end()), want.blocks);
  EXPECT_GT(f.lower.ncells(), 0);
  EXPECT_EQ(std::set<int32_t>(f.lower.tags.begin(), f.lower.tags.end()), want.lower_tags);
  for (LowerCellType t : f.lower.types) EXPECT_EQ(t, want.lower_type);
  EXPECT_THAT(f.warnings, ::testing::IsEmpty());
  core::ValidationReport report;
  EXPECT_OK(core::Validate(&f.mesh, &report));
  EXPECT_FALSE(report.reoriented);
  // What meshadapt writes back reads back the same.
  for (const Format& format : {Format{"4.1", Encoding::kBinary}, Format{"2.2", Encoding::kAscii}}) {
    ASSERT_OK_AND_ASSIGN(std::string out, FormatGmsh(f, Options(std::get<0>(format), std::get<1>(format))));
    ASSERT_OK_AND_ASSIGN(MeshFile back, ParseGmsh(out, "back.msh"));
    EXPECT_TRUE(back.mesh == f.mesh && back.lower == f.lower);
  }
}

const Expected kPlate = {core::CellType::kQuad4, {1, 2}, LowerCellType::kLine, {10, 11}};

TEST(GmshFilesTest, PlateWithHole22Ascii) { ExpectGmshFile("plate_hole_22_ascii.msh", kPlate); }
TEST(GmshFilesTest, PlateWithHole41Ascii) { ExpectGmshFile("plate_hole_41_ascii.msh", kPlate); }
TEST(GmshFilesTest, PlateWithHole41Binary) { ExpectGmshFile("plate_hole_41_binary.msh", kPlate); }
TEST(GmshFilesTest, ExtrudedHex41Binary) {
  ExpectGmshFile("extruded_hex_41_binary.msh", {core::CellType::kHex8, {1, 2}, LowerCellType::kQuad, {20, 21}});
}

TEST(GmshFilesTest, PlateVersionsAgree) {
  std::vector<MeshFile> files;
  for (absl::string_view name : {"plate_hole_22_ascii.msh", "plate_hole_41_ascii.msh", "plate_hole_41_binary.msh"}) {
    ASSERT_OK_AND_ASSIGN(std::string bytes, ReadFileBytes(DataPath(name)));
    ASSERT_OK_AND_ASSIGN(MeshFile f, ParseGmsh(bytes, name));
    files.push_back(std::move(f));
  }
  for (size_t i = 1; i < files.size(); ++i) {
    EXPECT_EQ(files[i].mesh.cell2verts, files[0].mesh.cell2verts);
    EXPECT_EQ(files[i].mesh.cell_blocks, files[0].mesh.cell_blocks);
    EXPECT_EQ(files[i].lower, files[0].lower);
    ASSERT_EQ(files[i].mesh.coords.size(), files[0].mesh.coords.size());
    for (size_t k = 0; k < files[0].mesh.coords.size(); ++k) {
      EXPECT_NEAR(files[i].mesh.coords[k], files[0].mesh.coords[k], 1e-14);
    }
  }
}

// ---------------------------------------------------------------------------------------------------------
// Speed (run with --gtest_also_run_disabled_tests): 1M hexes, MSH 4.1 binary, about 105 MB.

TEST(GmshSpeedTest, DISABLED_Parse41Binary1MHex) {
  MeshFile in;
  in.mesh = testing::HexGrid(100, 100, 100);
  for (const Format& format :
       {Format{"4.1", Encoding::kBinary}, Format{"2.2", Encoding::kBinary}, Format{"4.1", Encoding::kAscii}}) {
    auto t0 = std::chrono::steady_clock::now();
    ASSERT_OK_AND_ASSIGN(std::string bytes, FormatGmsh(in, Options(std::get<0>(format), std::get<1>(format))));
    const double write_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    double best = 1e30;
    for (int rep = 0; rep < 3; ++rep) {
      t0 = std::chrono::steady_clock::now();
      ASSERT_OK_AND_ASSIGN(MeshFile out, ParseGmsh(bytes, "big.msh"));
      best = std::min(best, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
      ASSERT_EQ(out.mesh.ncells(), 1000000);
    }
    std::printf("MSH %s %s: %.1f MB, write %.3f s, parse %.3f s = %.0f MB/s\n", std::get<0>(format).c_str(),
                std::string(EncodingName(std::get<1>(format))).c_str(), bytes.size() / 1e6, write_s, best,
                bytes.size() / 1e6 / best);
  }
}

}  // namespace
}  // namespace meshadapt::io
