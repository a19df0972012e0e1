// SPDX-License-Identifier: Apache-2.0
// VTK legacy reader / writer: round trips, hand-written files, every error path, truncation, meshio files.
#include "core/io/vtk_legacy.h"

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_replace.h"
#include "core/io/io_util.h"
#include "core/io/mesh_file.h"
#include "core/validate.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "tests/testing/mesh_builders.h"
#include "tests/testing/status_matchers.h"

namespace meshadapt::io {
namespace {

using ::meshadapt::testing::StatusIs;
using ::testing::HasSubstr;
using ::testing::MatchesRegex;

constexpr absl::StatusCode kInvalid = absl::StatusCode::kInvalidArgument;

// A mesh with two blocks and lower cells of every kind the mesh's dimension allows.
MeshFile TestFile(bool hex) {
  MeshFile f;
  f.mesh = hex ? testing::HexGrid(4, 3, 2, 0.5) : testing::QuadGrid(6, 4, 0.25);
  f.mesh = testing::Permute(testing::Perturb(f.mesh, 0.2, 11), 5);
  testing::SplitBlocks(&f.mesh, hex ? 1.0 : 0.75, 3, 17);
  const core::Id* c0 = f.mesh.cell(0);
  f.lower.Add(core::LowerCellType::kVertex, c0, 101);
  f.lower.Add(core::LowerCellType::kLine, c0 + 1, 102);
  if (hex) {
    f.lower.Add(core::LowerCellType::kTriangle, c0, -5);
    const core::Id face[4] = {c0[0], c0[3], c0[2], c0[1]};
    f.lower.Add(core::LowerCellType::kQuad, face, 104);
  }
  f.lower.Add(core::LowerCellType::kLine, c0 + 2, 7);
  return f;
}

absl::StatusOr<std::string> Format(const MeshFile& f, Encoding encoding) {
  WriteOptions o;
  o.encoding = encoding;
  return FormatVtkLegacy(f, o);
}

struct RoundTripCase {
  bool hex;
  Encoding encoding;
};

class VtkLegacyRoundTripTest : public ::testing::TestWithParam<RoundTripCase> {};

TEST_P(VtkLegacyRoundTripTest, BitForBit) {
  const MeshFile f = TestFile(GetParam().hex);
  ASSERT_OK_AND_ASSIGN(const std::string bytes, Format(f, GetParam().encoding));
  ASSERT_OK_AND_ASSIGN(const MeshFile back, ParseVtkLegacy(bytes, "rt.vtk"));
  EXPECT_TRUE(back.mesh == f.mesh);
  EXPECT_TRUE(back.lower == f.lower);
  // Through the format sniffing entry point too, and deterministically.
  ASSERT_OK_AND_ASSIGN(const MeshFile sniffed, ParseMeshFile(bytes, "rt.vtk"));
  EXPECT_TRUE(sniffed.mesh == f.mesh);
  ASSERT_OK_AND_ASSIGN(const std::string again, Format(back, GetParam().encoding));
  EXPECT_EQ(again, bytes);
}

INSTANTIATE_TEST_SUITE_P(VtkLegacy, VtkLegacyRoundTripTest,
                         ::testing::Values(RoundTripCase{false, Encoding::kAscii},
                                           RoundTripCase{false, Encoding::kBinary},
                                           RoundTripCase{true, Encoding::kAscii},
                                           RoundTripCase{true, Encoding::kBinary}),
                         [](const ::testing::TestParamInfo<RoundTripCase>& info) {
                           return absl::StrCat(info.param.hex ? "Hex" : "Quad",
                                               info.param.encoding == Encoding::kAscii ? "Ascii" : "Binary");
                         });

TEST(VtkLegacyTest, RoundTripsAwkwardDoubles) {
  MeshFile f;
  f.mesh = testing::QuadGrid(1, 1);
  f.mesh.coords = {0.1, 1e-300, -0.0, 1.0 / 3.0, 2.5e17, 0.0, 123456789.123456789, -7e-12, 0.0, 5e-324, 0.3, 0.0};
  for (Encoding e : {Encoding::kAscii, Encoding::kBinary}) {
    ASSERT_OK_AND_ASSIGN(const std::string bytes, Format(f, e));
    ASSERT_OK_AND_ASSIGN(const MeshFile back, ParseVtkLegacy(bytes, "d.vtk"));
    ASSERT_EQ(back.mesh.coords.size(), f.mesh.coords.size());
    EXPECT_EQ(std::memcmp(back.mesh.coords.data(), f.mesh.coords.data(), f.mesh.coords.size() * sizeof(double)), 0);
  }
}

TEST(VtkLegacyTest, WritesExactAscii) {
  MeshFile f;
  f.mesh = testing::QuadGrid(1, 1, 0.5);
  f.mesh.cell_blocks = {4};
  const core::Id line[2] = {0, 1};
  f.lower.Add(core::LowerCellType::kLine, line, 9);
  ASSERT_OK_AND_ASSIGN(const std::string bytes, Format(f, Encoding::kAscii));
  EXPECT_EQ(bytes,
            "# vtk DataFile Version 4.2\n"
            "meshadapt QUAD4 mesh\n"
            "ASCII\n"
            "DATASET UNSTRUCTURED_GRID\n"
            "POINTS 4 double\n"
            "0 0 0\n0.5 0 0\n0 0.5 0\n0.5 0.5 0\n"
            "CELLS 2 8\n"
            "4 0 1 3 2\n"
            "2 0 1\n"
            "CELL_TYPES 2\n9\n3\n"
            "CELL_DATA 2\n"
            "SCALARS block_id int 1\n"
            "LOOKUP_TABLE default\n"
            "4\n9\n");
}

TEST(VtkLegacyTest, WritesBigEndianBinary) {
  MeshFile f;
  f.mesh = testing::QuadGrid(1, 1);
  ASSERT_OK_AND_ASSIGN(const std::string bytes, Format(f, Encoding::kBinary));
  const std::string head =
      "# vtk DataFile Version 4.2\nmeshadapt QUAD4 mesh\nBINARY\nDATASET UNSTRUCTURED_GRID\n"
      "POINTS 4 double\n";
  ASSERT_EQ(bytes.substr(0, head.size()), head);
  // Point 1 is (1, 0, 0): 1.0 big-endian is 3f f0 00 .. 00.
  EXPECT_EQ(bytes.substr(head.size() + 24, 2), std::string("\x3f\xf0", 2));
  const size_t cells = bytes.find("\nCELLS 1 5\n");
  ASSERT_NE(cells, std::string::npos);
  EXPECT_EQ(bytes[head.size() + 96], '\n');  // the newline after the binary block
  EXPECT_EQ(bytes.substr(cells + 11, 8), std::string("\0\0\0\x04\0\0\0\0", 8));
  EXPECT_THAT(bytes, HasSubstr("SCALARS block_id int 1\nLOOKUP_TABLE default\n"));
  EXPECT_EQ(bytes.substr(bytes.size() - 5), std::string("\0\0\0\x01\n", 5));
}

TEST(VtkLegacyTest, RejectsBase64) {
  WriteOptions o;
  o.encoding = Encoding::kBase64;
  EXPECT_THAT(FormatVtkLegacy(TestFile(false), o), StatusIs(kInvalid, "base64"));
}

// ---- Hand-written files ----

constexpr char kTwoQuads[] = R"(# vtk DataFile Version 3.0
two quads
ASCII
DATASET UNSTRUCTURED_GRID
POINTS 6 float
0 0 0  1 0 0  2 0 0
0 1 0  1 1 0  2 1 0
CELLS 2 10
4 0 1 4 3
4 1 2 5 4
CELL_TYPES 2
9
9
CELL_DATA 2
SCALARS MaterialIds int
LOOKUP_TABLE default
5 6
)";

TEST(VtkLegacyTest, ReadsTwoQuads) {
  ASSERT_OK_AND_ASSIGN(MeshFile f, ParseVtkLegacy(kTwoQuads, "two.vtk"));
  EXPECT_EQ(f.mesh.cell_type, core::CellType::kQuad4);
  EXPECT_EQ(f.mesh.coords, (std::vector<double>{0, 0, 0, 1, 0, 0, 2, 0, 0, 0, 1, 0, 1, 1, 0, 2, 1, 0}));
  EXPECT_EQ(f.mesh.cell2verts, (std::vector<core::Id>{0, 1, 4, 3, 1, 2, 5, 4}));
  EXPECT_EQ(f.mesh.cell_blocks, (std::vector<int32_t>{5, 6}));
  EXPECT_EQ(f.lower.ncells(), 0);
  EXPECT_OK(core::Validate(&f.mesh));
}

constexpr char kOneHex[] = R"(# vtk DataFile Version 2.0
one hex, no cell data

ASCII

DATASET UNSTRUCTURED_GRID
POINTS 8 double
0 0 0 1 0 0 1 1 0 0 1 0
0 0 1 1 0 1 1 1 1 0 1 1
CELLS 1 9
8 0 1 2 3 4 5 6 7
CELL_TYPES 1
12
)";

TEST(VtkLegacyTest, ReadsOneHexWithoutCellData) {
  ASSERT_OK_AND_ASSIGN(MeshFile f, ParseVtkLegacy(kOneHex, "hex.vtk"));
  EXPECT_EQ(f.mesh.cell_type, core::CellType::kHex8);
  EXPECT_EQ(f.mesh.nverts(), 8);
  EXPECT_EQ(f.mesh.cell2verts, (std::vector<core::Id>{0, 1, 2, 3, 4, 5, 6, 7}));
  EXPECT_EQ(f.mesh.cell_blocks, (std::vector<int32_t>{0}));
  EXPECT_OK(core::Validate(&f.mesh));
}

// 5.1 form with a vertex and a line beside the quads, and 32-bit offsets.
constexpr char kVersion51[] = R"(# vtk DataFile Version 5.1
vtk output
ASCII
DATASET UNSTRUCTURED_GRID
POINTS 6 double
0 0 0 1 0 0 2 0 0 0 1 0 1 1 0 2 1 0
METADATA
INFORMATION 2
NAME L2_NORM_RANGE LOCATION vtkDataArray
DATA 2 0 2.23607
NAME L2_NORM_FINITE_RANGE LOCATION vtkDataArray
DATA 2 0 2.23607

CELLS 5 11
OFFSETS vtktypeint32
0 4 8 9 11
CONNECTIVITY vtktypeint64
0 1 4 3 1 2 5 4
5
0 1
CELL_TYPES 4
9 9 1 3
CELL_DATA 4
FIELD FieldData 1
CellEntityIds 1 4 int
1 2 30 40
)";

TEST(VtkLegacyTest, ReadsVersion51OffsetsConnectivity) {
  ASSERT_OK_AND_ASSIGN(MeshFile f, ParseVtkLegacy(kVersion51, "v51.vtk"));
  EXPECT_EQ(f.mesh.cell2verts, (std::vector<core::Id>{0, 1, 4, 3, 1, 2, 5, 4}));
  EXPECT_EQ(f.mesh.cell_blocks, (std::vector<int32_t>{1, 2}));
  ASSERT_EQ(f.lower.ncells(), 2);
  EXPECT_EQ(f.lower.types,
            (std::vector<core::LowerCellType>{core::LowerCellType::kVertex, core::LowerCellType::kLine}));
  EXPECT_EQ(f.lower.verts, (std::vector<core::Id>{5, 0, 1}));
  EXPECT_EQ(f.lower.tags, (std::vector<int32_t>{30, 40}));
}

// FIELD block with other arrays before the block ids, float block ids, a NULL_ARRAY, a string array, and a
// lower-priority SCALARS block_id that must lose against gmsh:physical.
constexpr char kField[] = R"(# vtk DataFile Version 4.2
field data
ASCII
DATASET UNSTRUCTURED_GRID
FIELD FieldData 1
TIME 1 1 double
3.5
POINTS 4 float
0 0 0 1 0 0 1 1 0 0 1 0
CELLS 1 5
4 0 1 2 3
CELL_TYPES 1
9
CELL_DATA 1
SCALARS block_id int 1
LOOKUP_TABLE default
99
FIELD FieldData 4
quality 2 1 double
0.5 0.25
NULL_ARRAY
names 1 1 string
first name
gmsh:physical 1 1 double
12.0
)";

TEST(VtkLegacyTest, ReadsFieldDataAndPrefersGmshPhysical) {
  ASSERT_OK_AND_ASSIGN(MeshFile f, ParseVtkLegacy(kField, "field.vtk"));
  EXPECT_EQ(f.mesh.cell_blocks, (std::vector<int32_t>{12}));
}

// POINT_DATA with every attribute kind, METADATA blocks, before and after CELL_DATA.
constexpr char kPointData[] = R"(# vtk DataFile Version 5.1
point data to skip
ASCII
DATASET UNSTRUCTURED_GRID
POINTS 4 double
0 0 0 1 0 0 1 1 0 0 1 0
CELLS 2 4
OFFSETS vtktypeint64
0 4
CONNECTIVITY vtktypeint64
0 1 2 3
CELL_TYPES 1
9
POINT_DATA 4
SCALARS temperature float 2
LOOKUP_TABLE default
1 2 3 4 5 6 7 8
METADATA
INFORMATION 1
NAME L2_NORM_RANGE LOCATION vtkDataArray
DATA 2 1 8

VECTORS velocity double
1 0 0 0 1 0 0 0 1 1 1 1
NORMALS n float
0 0 1 0 0 1 0 0 1 0 0 1
TEXTURE_COORDINATES uv 2 float
0 0 1 0 1 1 0 1
TENSORS stress double
1 0 0 0 1 0 0 0 1
1 0 0 0 1 0 0 0 1
1 0 0 0 1 0 0 0 1
1 0 0 0 1 0 0 0 1
COLOR_SCALARS rgb 3
1 0 0 0 1 0 0 0 1 1 1 1
LOOKUP_TABLE my_table 2
0 0 0 1 1 1 1 1
FIELD FieldData 2
MaterialIds 1 4 int
9 9 9 9
GlobalIds 1 4 vtkIdType
0 1 2 3
CELL_DATA 1
SCALARS MaterialIds int 1
LOOKUP_TABLE default
8
VECTORS cellvec float
1 2 3
)";

TEST(VtkLegacyTest, SkipsPointDataAndMetadata) {
  ASSERT_OK_AND_ASSIGN(MeshFile f, ParseVtkLegacy(kPointData, "pd.vtk"));
  EXPECT_EQ(f.mesh.cell2verts, (std::vector<core::Id>{0, 1, 2, 3}));
  EXPECT_EQ(f.mesh.cell_blocks, (std::vector<int32_t>{8}));  // not the POINT_DATA MaterialIds
}

// Big-endian helpers for hand-built BINARY files.
template <typename T>
std::string Be(std::initializer_list<T> values) {
  std::string s;
  for (T v : values) {
    unsigned char b[sizeof(T)];
    std::memcpy(b, &v, sizeof(T));
    for (size_t i = 0; i < sizeof(T); ++i) s.push_back(static_cast<char>(b[sizeof(T) - 1 - i]));
  }
  return s;
}

TEST(VtkLegacyTest, ReadsHandBuiltBinary51) {
  const std::string bytes =
      absl::StrCat("# vtk DataFile Version 5.1\nbinary\nBINARY\nDATASET UNSTRUCTURED_GRID\nPOINTS 4 float\n",
                   Be<float>({0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0}), "\nCELLS 3 6\nOFFSETS vtktypeint32\n",
                   Be<int32_t>({0, 4, 6}), "\nCONNECTIVITY vtktypeint64\n", Be<int64_t>({0, 1, 2, 3, 3, 0}),
                   "\nCELL_TYPES 2\n", Be<int32_t>({9, 3}), "\nPOINT_DATA 4\nSCALARS p double\nLOOKUP_TABLE default\n",
                   Be<double>({1, 2, 3, 4}), "\nCELL_DATA 2\nFIELD FieldData 2\nbits 1 2 bit\n", std::string(1, '\xc0'),
                   "\ngmsh:physical 1 2 short\n", Be<int16_t>({-3, 1000}), "\n");
  ASSERT_OK_AND_ASSIGN(MeshFile f, ParseVtkLegacy(bytes, "b.vtk"));
  EXPECT_EQ(f.mesh.coords, (std::vector<double>{0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0}));
  EXPECT_EQ(f.mesh.cell2verts, (std::vector<core::Id>{0, 1, 2, 3}));
  EXPECT_EQ(f.mesh.cell_blocks, (std::vector<int32_t>{-3}));
  EXPECT_EQ(f.lower.verts, (std::vector<core::Id>{3, 0}));
  EXPECT_EQ(f.lower.tags, (std::vector<int32_t>{1000}));
}

TEST(VtkLegacyTest, KeywordsAreCaseInsensitiveAndCrlfWorks) {
  std::string text = absl::StrReplaceAll(kTwoQuads, {{"\n", "\r\n"}, {"CELL_TYPES", "cell_types"}});
  ASSERT_OK_AND_ASSIGN(MeshFile f, ParseVtkLegacy(text, "crlf.vtk"));
  EXPECT_EQ(f.mesh.cell_blocks, (std::vector<int32_t>{5, 6}));
}

// ---- Errors ----

struct ErrorCase {
  const char* label;
  std::string from, to;  // edit applied to `base`
  const char* message;
};

void ExpectError(absl::string_view text, absl::string_view message, absl::string_view where) {
  const absl::StatusOr<MeshFile> r = ParseVtkLegacy(text, "bad.vtk");
  EXPECT_THAT(r, StatusIs(kInvalid, std::string(message)));
  EXPECT_THAT(std::string(r.status().message()), HasSubstr(std::string(where)));
}

TEST(VtkLegacyErrorTest, AsciiErrorsNameFileLineAndWhat) {
  const std::string base = kTwoQuads;
  const ErrorCase cases[] = {
      {"magic", "# vtk DataFile Version 3.0", "# vtk DataFile 3.0", "'# vtk DataFile Version x.y'"},
      {"version", "Version 3.0", "Version 6.0", "unsupported VTK legacy version '6.0'"},
      {"format", "ASCII", "ASCIIX", "expected ASCII or BINARY"},
      {"point data count", "CELL_DATA 2", "POINT_DATA 5", "POINT_DATA has 5 values, but POINTS has 6 points"},
      {"dataset", "UNSTRUCTURED_GRID", "POLYDATA", "meshadapt reads only DATASET UNSTRUCTURED_GRID"},
      {"no dataset", "DATASET UNSTRUCTURED_GRID", "POINTS 6 float", "expected 'DATASET UNSTRUCTURED_GRID'"},
      {"poly-vertex", "CELL_TYPES 2\n9\n9", "CELL_TYPES 2\n9\n2", "cell 1 has VTK cell type 2 (poly-vertex)"},
      {"poly-line", "CELL_TYPES 2\n9\n9", "CELL_TYPES 2\n4\n9", "cell 0 has VTK cell type 4 (poly-line)"},
      {"unknown type", "CELL_TYPES 2\n9\n9", "CELL_TYPES 2\n9\n99", "cell 1 has VTK cell type 99 (unknown)"},
      {"higher-order", "CELL_TYPES 2\n9\n9", "CELL_TYPES 2\n9\n72", "cell 1 has VTK cell type 72 (higher-order)"},
      {"tet", "CELL_TYPES 2\n9\n9", "CELL_TYPES 2\n10\n10", "cell 0 is a tetrahedron (VTK type 10)"},
      {"triangle", "CELL_TYPES 2\n9\n9", "CELL_TYPES 2\n9\n5", "cell 1 has 4 points, but VTK cell type 5"},
      {"point count", "CELL_TYPES 2\n9\n9", "CELL_TYPES 2\n9\n12", "cell 1 has 4 points, but VTK cell type 12"},
      {"type count", "CELL_TYPES 2\n9\n9", "CELL_TYPES 1\n9", "CELL_TYPES has 1 entries, but CELLS has 2"},
      {"point id", "4 1 2 5 4", "4 1 2 6 4", "cell 1 references point 6, but there are 6 points"},
      {"negative id", "4 1 2 5 4", "4 1 2 -1 4", "references point -1"},
      {"cells size", "CELLS 2 10", "CELLS 1 10", "CELLS: the cells use 5 values, but the cell list size is 10"},
      {"cells short", "CELLS 2 10", "CELLS 2 11", "CELLS: expected an integer, found 'CELL_TYPES'"},
      {"cells count", "CELLS 2 10", "CELLS 3 10",
       "CELLS: cell 1 has 4 points; the cell list (size 10) is too short for 3 cells"},
      {"cells fit", "CELLS 2 10", "CELLS 2000000000 10", "2000000000 cells cannot fit in a cell list of size 10"},
      {"cells npts", "4 1 2 5 4", "9 1 2 5 4", "cell 1 has 9 points; the cell list (size 10) is too short"},
      {"block id", "5 6", "5 6.5", "value 6.5 of cell 1 is not an integral block id"},
      {"block id range", "5 6", "5 3e10", "not an integral block id"},
      {"garbage number", "1 1 0  2 1 0", "1 1 0  2 x 0", "POINTS: expected a number, found 'x'"},
      {"bad count", "POINTS 6 float", "POINTS six float", "POINTS: expected the number of points"},
      {"type", "POINTS 6 float", "POINTS 6 quaternion", "unknown data type 'quaternion'"},
      {"short points", "POINTS 6 float", "POINTS 7 float", "POINTS: expected a number, found 'CELLS'"},
      {"keyword", "CELL_DATA 2", "CELL_DATUM 2", "unknown keyword 'CELL_DATUM'"},
      {"cell data count", "CELL_DATA 2", "CELL_DATA 3", "CELL_DATA has 3 values, but CELLS has 2 cells"},
      {"no cells", "CELLS 2 10\n4 0 1 4 3\n4 1 2 5 4\n", "", "no CELLS section"},
      {"huge", "POINTS 6 float", "POINTS 600000000 float", "the rest of the file cannot hold them"},
      {"scalars outside", "CELL_DATA 2\n", "", "SCALARS outside POINT_DATA / CELL_DATA"},
  };
  for (const ErrorCase& c : cases) {
    SCOPED_TRACE(c.label);
    const std::string text = absl::StrReplaceAll(base, {{c.from, c.to}});
    ASSERT_NE(text, base);
    ExpectError(text, c.message, "bad.vtk:");
  }
}

TEST(VtkLegacyErrorTest, MessagesCarryTheLine) {
  ExpectError(absl::StrReplaceAll(kTwoQuads, {{"9\n9", "9\n2"}}), "poly-vertex", "bad.vtk:13:");
  ExpectError(absl::StrReplaceAll(kTwoQuads, {{"5 6\n", "5 6.5\n"}}), "integral", "bad.vtk:17:");
  ExpectError(absl::StrReplaceAll(kTwoQuads, {{"4 1 2 5 4", "4 1 2 5 44"}}), "point 44", "bad.vtk:10:");
  ExpectError(absl::StrReplaceAll(kTwoQuads, {{"DATASET UNSTRUCTURED_GRID", "DATASET STRUCTURED_POINTS"}}),
              "UNSTRUCTURED_GRID", "bad.vtk:4:");
}

TEST(VtkLegacyErrorTest, Version51Errors) {
  const std::string base = kVersion51;
  const ErrorCase cases[] = {
      {"decreasing", "0 4 8 9 11", "0 4 3 9 11", "OFFSETS: offset 2 (3) is less than the one before (4)"},
      {"last", "0 4 8 9 11", "0 4 8 9 10", "OFFSETS: the last offset is 10, but CELLS announces 11"},
      {"first", "0 4 8 9 11", "1 4 8 9 11", "the first offset must be 0"},
      {"no connectivity", "CONNECTIVITY vtktypeint64", "CONNECT vtktypeint64", "expected CONNECTIVITY"},
      {"float offsets", "OFFSETS vtktypeint32", "OFFSETS float", "OFFSETS: must be an integer type"},
      {"point count", "9 9 1 3", "9 9 3 3", "cell 2 has 1 points, but VTK cell type 3 (line) has 2"},
      {"field tuples", "CellEntityIds 1 4 int", "CellEntityIds 1 3 int", "3 tuples, but CELL_DATA has 4"},
      {"field components", "CellEntityIds 1 4 int", "CellEntityIds 2 2 int", "block ids must have 1 component"},
  };
  for (const ErrorCase& c : cases) {
    SCOPED_TRACE(c.label);
    const std::string text = absl::StrReplaceAll(base, {{c.from, c.to}});
    ASSERT_NE(text, base);
    ExpectError(text, c.message, "bad.vtk:");
  }
  ExpectError(absl::StrReplaceAll(base, {{"0 4 8 9 11", "0 4 3 9 11"}}), "less than", "bad.vtk:16:");
}

TEST(VtkLegacyErrorTest, BinaryErrorsCarryTheByteOffset) {
  MeshFile f = TestFile(false);
  ASSERT_OK_AND_ASSIGN(const std::string good, Format(f, Encoding::kBinary));
  // Cut inside POINTS.
  const size_t points = good.find("POINTS");
  const std::string cut = good.substr(0, points + 40);
  const absl::StatusOr<MeshFile> r = ParseVtkLegacy(cut, "cut.vtk");
  EXPECT_THAT(r, StatusIs(kInvalid, "file ends inside POINTS"));
  EXPECT_THAT(std::string(r.status().message()), MatchesRegex("cut\\.vtk: byte offset [0-9]+: .*"));
  // A bad cell type: CELL_TYPES' first value set to 2.
  std::string bad = good;
  const size_t types = bad.find("CELL_TYPES ");
  const size_t data = bad.find('\n', types) + 1;
  bad.replace(data, 4, std::string("\0\0\0\x02", 4));
  EXPECT_THAT(
      ParseVtkLegacy(bad, "t.vtk"),
      StatusIs(kInvalid, absl::StrCat("t.vtk: byte offset ", data, ": cell 0 has VTK cell type 2 (poly-vertex)")));
  // A count far beyond the file.
  const std::string huge =
      absl::StrReplaceAll(good, {{absl::StrCat("POINTS ", f.mesh.nverts(), " "), "POINTS 900000000 "}});
  EXPECT_THAT(ParseVtkLegacy(huge, "h.vtk"), StatusIs(kInvalid, "file ends inside POINTS: need 21600000000 bytes"));
  // Binary string arrays are not supported.
  const std::string strings = absl::StrCat(good, "FIELD FieldData 1\nnames 1 1 string\nabc\n");
  EXPECT_THAT(ParseVtkLegacy(strings, "s.vtk"), StatusIs(kInvalid, "binary string arrays are not supported"));
}

TEST(VtkLegacyErrorTest, EmptyAndGarbage) {
  EXPECT_THAT(ParseVtkLegacy("", "e.vtk"), StatusIs(kInvalid, "e.vtk:1:"));
  EXPECT_THAT(ParseVtkLegacy("# vtk DataFile Version 3.0\n", "e.vtk"), StatusIs(kInvalid, "before the title"));
  EXPECT_THAT(ParseVtkLegacy("# vtk DataFile Version 3.0\nt\nASCII\n", "e.vtk"),
              StatusIs(kInvalid, "e.vtk:4: file ends where 'DATASET UNSTRUCTURED_GRID' was expected"));
  EXPECT_THAT(ParseVtkLegacy("# vtk DataFile Version 3.0\nt\nASCII\nDATASET UNSTRUCTURED_GRID\n", "e.vtk"),
              StatusIs(kInvalid, "no POINTS section"));
  std::string garbage(2000, '\0');
  for (size_t i = 0; i < garbage.size(); ++i) garbage[i] = static_cast<char>((i * 7919) % 251);
  EXPECT_THAT(ParseVtkLegacy(
                  absl::StrCat("# vtk DataFile Version 3.0\nt\nBINARY\nDATASET UNSTRUCTURED_GRID\n", garbage), "g.vtk"),
              StatusIs(kInvalid, "g.vtk: byte offset"));
}

// Every prefix of a file fails cleanly. The legacy format has no end marker, so two kinds of prefix are
// themselves valid files: the whole file less its final newline, and the file cut before its optional
// CELL_DATA section (which then reads with block ids 0, the geometry intact).
TEST(VtkLegacyTruncationTest, EveryPrefixFails) {
  MeshFile f;
  f.mesh = testing::QuadGrid(2, 1);
  f.mesh.cell_blocks = {3, 4};
  const core::Id line[2] = {0, 1};
  f.lower.Add(core::LowerCellType::kLine, line, 7);
  for (Encoding e : {Encoding::kAscii, Encoding::kBinary}) {
    ASSERT_OK_AND_ASSIGN(const std::string bytes, Format(f, e));
    ASSERT_EQ(bytes.back(), '\n');
    const size_t cell_data = bytes.find("\nCELL_DATA");
    ASSERT_NE(cell_data, std::string::npos);
    int valid = 0;
    for (size_t n = 0; n + 1 < bytes.size(); ++n) {
      const absl::StatusOr<MeshFile> r = ParseVtkLegacy(absl::string_view(bytes).substr(0, n), "cut.vtk");
      if (r.ok()) {
        ++valid;
        EXPECT_GE(n, cell_data) << EncodingName(e);
        EXPECT_LE(n, bytes.find("SCALARS")) << EncodingName(e);
        EXPECT_EQ(r->mesh.coords, f.mesh.coords);
        EXPECT_EQ(r->mesh.cell2verts, f.mesh.cell2verts);
        EXPECT_EQ(r->mesh.cell_blocks, (std::vector<int32_t>{0, 0}));
        continue;
      }
      EXPECT_THAT(r, StatusIs(kInvalid, "cut.vtk")) << "prefix of " << n << " bytes, " << EncodingName(e);
    }
    EXPECT_LE(valid, 4);
    EXPECT_OK(ParseVtkLegacy(absl::string_view(bytes).substr(0, bytes.size() - 1), "cut.vtk"));
  }
}

// Read speed of a 1M-hex file (run with --gtest_also_run_disabled_tests); best of three.
TEST(VtkLegacySpeedTest, DISABLED_Read1MHex) {
  MeshFile f;
  f.mesh = testing::HexGrid(100, 100, 100);
  for (Encoding e : {Encoding::kBinary, Encoding::kAscii}) {
    ASSERT_OK_AND_ASSIGN(const std::string bytes, Format(f, e));
    double best = 1e30;
    for (int rep = 0; rep < 3; ++rep) {
      const auto t0 = std::chrono::steady_clock::now();
      const absl::StatusOr<MeshFile> r = ParseVtkLegacy(bytes, "speed.vtk");
      best = std::min(best, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
      ASSERT_OK(r);
      ASSERT_EQ(r->mesh.ncells(), 1000000);
    }
    std::printf("VTK legacy %s: %.1f MB in %.3f s (%.0f MB/s)\n", EncodingName(e).data(), bytes.size() / 1e6, best,
                bytes.size() / 1e6 / best);
  }
}

}  // namespace
}  // namespace meshadapt::io
