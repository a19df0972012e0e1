// SPDX-License-Identifier: Apache-2.0
// VTU reader / writer: round trips in every encoding, hand-written files, every error path, truncation,
// meshio files, and a disabled read-speed measurement.
#include "core/io/vtu.h"

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "absl/strings/escaping.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_replace.h"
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
using ::testing::Not;

constexpr absl::StatusCode kInvalid = absl::StatusCode::kInvalidArgument;

// The first byte after <AppendedData>'s '_'.
size_t AppendedStart(const std::string& bytes) { return bytes.find('_', bytes.find("<AppendedData")) + 1; }

MeshFile TestFile(bool hex) {
  MeshFile f;
  f.mesh = hex ? testing::HexGrid(4, 3, 2, 0.5) : testing::QuadGrid(6, 4, 0.25);
  f.mesh = testing::Permute(testing::Perturb(f.mesh, 0.2, 13), 9);
  testing::SplitBlocks(&f.mesh, hex ? 1.0 : 0.75, -2, 40000);
  const core::Id* c0 = f.mesh.cell(0);
  f.lower.Add(core::LowerCellType::kVertex, c0, 101);
  f.lower.Add(core::LowerCellType::kLine, c0 + 1, 102);
  if (hex) {
    f.lower.Add(core::LowerCellType::kTriangle, c0, 103);
    const core::Id face[4] = {c0[0], c0[3], c0[2], c0[1]};
    f.lower.Add(core::LowerCellType::kQuad, face, 104);
  }
  return f;
}

absl::StatusOr<std::string> Format(const MeshFile& f, Encoding encoding, bool compress) {
  WriteOptions o;
  o.encoding = encoding;
  o.vtu_compress = compress;
  return FormatVtu(f, o);
}

struct RoundTripCase {
  bool hex;
  Encoding encoding;
  bool compress;
};

class VtuRoundTripTest : public ::testing::TestWithParam<RoundTripCase> {};

TEST_P(VtuRoundTripTest, BitForBit) {
  const RoundTripCase& p = GetParam();
  const MeshFile f = TestFile(p.hex);
  ASSERT_OK_AND_ASSIGN(const std::string bytes, Format(f, p.encoding, p.compress));
  ASSERT_OK_AND_ASSIGN(const MeshFile back, ParseVtu(bytes, "rt.vtu"));
  EXPECT_TRUE(back.mesh == f.mesh);
  EXPECT_TRUE(back.lower == f.lower);
  ASSERT_OK_AND_ASSIGN(const MeshFile sniffed, ParseMeshFile(bytes, "rt.vtu"));
  EXPECT_TRUE(sniffed.mesh == f.mesh);
  ASSERT_OK_AND_ASSIGN(const std::string again, Format(back, p.encoding, p.compress));
  EXPECT_EQ(again, bytes);  // deterministic

  EXPECT_THAT(bytes, HasSubstr("header_type=\"UInt64\""));
  const bool compressed = p.compress && p.encoding != Encoding::kAscii;
  EXPECT_EQ(bytes.find("compressor=\"vtkZLibDataCompressor\"") != std::string::npos, compressed);
  switch (p.encoding) {
    case Encoding::kAscii:
      EXPECT_THAT(bytes, HasSubstr("format=\"ascii\""));
      break;
    case Encoding::kBase64:
      EXPECT_THAT(bytes, HasSubstr("format=\"binary\""));
      EXPECT_THAT(bytes, Not(HasSubstr("AppendedData")));
      break;
    case Encoding::kBinary:
      EXPECT_THAT(bytes, HasSubstr("format=\"appended\" offset=\"0\""));
      EXPECT_THAT(bytes, HasSubstr("<AppendedData encoding=\"raw\">"));
      break;
  }
  EXPECT_THAT(bytes, HasSubstr("<DataArray type=\"Int32\" Name=\"block_id\""));
}

std::vector<RoundTripCase> AllCases() {
  std::vector<RoundTripCase> cases;
  for (bool hex : {false, true}) {
    for (Encoding e : {Encoding::kAscii, Encoding::kBase64, Encoding::kBinary}) {
      for (bool compress : {false, true}) cases.push_back({hex, e, compress});
    }
  }
  return cases;
}

std::string CaseName(const ::testing::TestParamInfo<RoundTripCase>& info) {
  const absl::string_view enc = info.param.encoding == Encoding::kAscii    ? "Ascii"
                                : info.param.encoding == Encoding::kBase64 ? "Base64"
                                                                           : "Appended";
  return absl::StrCat(info.param.hex ? "Hex" : "Quad", enc, info.param.compress ? "Zlib" : "");
}

INSTANTIATE_TEST_SUITE_P(Vtu, VtuRoundTripTest, ::testing::ValuesIn(AllCases()), CaseName);

// Several zlib blocks, and data that fills its last block exactly (VTK writes last-block size 0 then).
TEST(VtuTest, RoundTripsMultiBlockCompression) {
  for (const core::Mesh& mesh : {testing::QuadGrid(100, 60), testing::QuadGrid(32, 32)}) {
    MeshFile f;
    f.mesh = testing::Perturb(mesh, 0.2, 3);
    for (Encoding e : {Encoding::kBase64, Encoding::kBinary}) {
      ASSERT_OK_AND_ASSIGN(const std::string bytes, Format(f, e, true));
      ASSERT_OK_AND_ASSIGN(const MeshFile back, ParseVtu(bytes, "big.vtu"));
      EXPECT_TRUE(back.mesh == f.mesh);
    }
  }
}

TEST(VtuTest, RoundTripsAwkwardDoubles) {
  MeshFile f;
  f.mesh = testing::QuadGrid(1, 1);
  f.mesh.coords = {0.1, 1e-300, -0.0, 1.0 / 3.0, 2.5e17, 0.0, 123456789.123456789, -7e-12, 0.0, 5e-324, 0.3, 0.0};
  ASSERT_OK_AND_ASSIGN(const std::string bytes, Format(f, Encoding::kAscii, false));
  ASSERT_OK_AND_ASSIGN(const MeshFile back, ParseVtu(bytes, "d.vtu"));
  EXPECT_EQ(std::memcmp(back.mesh.coords.data(), f.mesh.coords.data(), f.mesh.coords.size() * sizeof(double)), 0);
}

TEST(VtuTest, WritesExactAscii) {
  MeshFile f;
  f.mesh = testing::QuadGrid(1, 1, 0.5);
  f.mesh.cell_blocks = {4};
  const core::Id line[2] = {0, 1};
  f.lower.Add(core::LowerCellType::kLine, line, 9);
  ASSERT_OK_AND_ASSIGN(const std::string bytes, Format(f, Encoding::kAscii, true));
  EXPECT_EQ(bytes, R"(<?xml version="1.0"?>
<VTKFile type="UnstructuredGrid" version="1.0" byte_order="LittleEndian" header_type="UInt64">
  <UnstructuredGrid>
    <Piece NumberOfPoints="4" NumberOfCells="2">
      <Points>
        <DataArray type="Float64" Name="Points" NumberOfComponents="3" format="ascii">
0 0 0
0.5 0 0
0 0.5 0
0.5 0.5 0
        </DataArray>
      </Points>
      <Cells>
        <DataArray type="Int64" Name="connectivity" format="ascii">
0 1 3 2
0 1
        </DataArray>
        <DataArray type="Int64" Name="offsets" format="ascii">
4 6
        </DataArray>
        <DataArray type="UInt8" Name="types" format="ascii">
9 3
        </DataArray>
      </Cells>
      <CellData Scalars="block_id">
        <DataArray type="Int32" Name="block_id" format="ascii">
4 9
        </DataArray>
      </CellData>
    </Piece>
  </UnstructuredGrid>
</VTKFile>
)");
}

TEST(VtuTest, WritesAppendedLayout) {
  MeshFile f;
  f.mesh = testing::QuadGrid(1, 1);
  ASSERT_OK_AND_ASSIGN(const std::string bytes, Format(f, Encoding::kBinary, false));
  // Offsets: points 8 + 96, connectivity 8 + 32, offsets 8 + 8, types 8 + 1, block ids.
  EXPECT_THAT(bytes, HasSubstr("Name=\"connectivity\" format=\"appended\" offset=\"104\"/>"));
  EXPECT_THAT(bytes, HasSubstr("Name=\"offsets\" format=\"appended\" offset=\"144\"/>"));
  EXPECT_THAT(bytes, HasSubstr("Name=\"types\" format=\"appended\" offset=\"160\"/>"));
  EXPECT_THAT(bytes, HasSubstr("Name=\"block_id\" format=\"appended\" offset=\"169\"/>"));
  const size_t data = AppendedStart(bytes);
  EXPECT_EQ(bytes.substr(data, 8), std::string("\x60\0\0\0\0\0\0\0", 8));                    // 96 bytes of points
  constexpr char kTail[] = "\x04\0\0\0\0\0\0\0\x01\0\0\0\n  </AppendedData>\n</VTKFile>\n";  // types, block ids
  EXPECT_TRUE(absl::EndsWith(bytes, absl::string_view(kTail, sizeof kTail - 1)));
}

// ---- Hand-written files ----

constexpr char kTwoQuads[] = R"(<?xml version="1.0"?>
<!-- two quads, written by hand -->
<VTKFile type="UnstructuredGrid" version="1.0" byte_order="LittleEndian" header_type="UInt64">
  <UnstructuredGrid>
    <FieldData>
      <DataArray type="Float64" Name="TimeValue" NumberOfTuples="1" format="ascii">1.5</DataArray>
    </FieldData>
    <Piece NumberOfPoints="6" NumberOfCells="2">
      <PointData Scalars="temperature">
        <DataArray type="Float32" Name="temperature" format="ascii">1 2 3 4 5 6</DataArray>
      </PointData>
      <Points>
        <DataArray type="Float64" Name="Points" NumberOfComponents="3" format="ascii">
          <InformationKey name="L2_NORM_RANGE" location="vtkDataArray" length="2">
            <Value index="0">0</Value>
            <Value index="1">2.2</Value>
          </InformationKey>
          0 0 0 1 0 0 2 0 0
          0 1 0 1 1 0 2 1 0
        </DataArray>
      </Points>
      <Cells>
        <DataArray type="Int64" Name="connectivity" format="ascii">
          0 1 4 3 1 2 5 4
        </DataArray>
        <DataArray type="Int64" Name="offsets" format="ascii">
          4 8
        </DataArray>
        <DataArray type="UInt8" Name="types" format="ascii">
          9 9
        </DataArray>
      </Cells>
      <CellData>
        <DataArray type="Int32" Name="MaterialIds" format="ascii">5 6</DataArray>
      </CellData>
    </Piece>
  </UnstructuredGrid>
</VTKFile>
)";

TEST(VtuTest, ReadsTwoQuads) {
  ASSERT_OK_AND_ASSIGN(MeshFile f, ParseVtu(kTwoQuads, "two.vtu"));
  EXPECT_EQ(f.mesh.cell_type, core::CellType::kQuad4);
  EXPECT_EQ(f.mesh.coords, (std::vector<double>{0, 0, 0, 1, 0, 0, 2, 0, 0, 0, 1, 0, 1, 1, 0, 2, 1, 0}));
  EXPECT_EQ(f.mesh.cell2verts, (std::vector<core::Id>{0, 1, 4, 3, 1, 2, 5, 4}));
  EXPECT_EQ(f.mesh.cell_blocks, (std::vector<int32_t>{5, 6}));
  EXPECT_OK(core::Validate(&f.mesh));
}

// Float32 points, Int32 connectivity, no format attribute (ascii), float block ids, single quotes, an
// entity in a name, and two pieces.
constexpr char kHexPieces[] = R"(<VTKFile type='UnstructuredGrid' version='0.1'>
<UnstructuredGrid>
<Piece NumberOfPoints="8" NumberOfCells="1">
<Points><DataArray type="Float32" NumberOfComponents="3">
0 0 0 1 0 0 1 1 0 0 1 0 0 0 1 1 0 1 1 1 1 0 1 1
</DataArray></Points>
<Cells>
<DataArray type="Int32" Name="connectivity">0 1 2 3 4 5 6 7</DataArray>
<DataArray type="Int32" Name="offsets">8</DataArray>
<DataArray type="Int8" Name="types">12</DataArray>
</Cells>
<CellData>
<DataArray type="Int32" Name="block_id">77</DataArray>
<DataArray type="Float64" Name="gmsh&#58;physical">5.0</DataArray>
</CellData>
</Piece>
<Piece NumberOfPoints="4" NumberOfCells="2">
<Points><DataArray type="Float64" NumberOfComponents="3">2 0 0 2 1 0 2 0 1 2 1 1</DataArray></Points>
<Cells>
<DataArray type="UInt16" Name="connectivity">0 1 3 2 3</DataArray>
<DataArray type="UInt64" Name="offsets">4 5</DataArray>
<DataArray type="UInt8" Name="types">9 1</DataArray>
</Cells>
</Piece>
</UnstructuredGrid>
</VTKFile>)";

TEST(VtuTest, ReadsHexWithTwoPieces) {
  ASSERT_OK_AND_ASSIGN(MeshFile f, ParseVtu(kHexPieces, "hex.vtu"));
  EXPECT_EQ(f.mesh.cell_type, core::CellType::kHex8);
  EXPECT_EQ(f.mesh.nverts(), 12);
  EXPECT_EQ(f.mesh.coords[3 * 9 + 1], 1.0);
  EXPECT_EQ(f.mesh.cell2verts, (std::vector<core::Id>{0, 1, 2, 3, 4, 5, 6, 7}));
  EXPECT_EQ(f.mesh.cell_blocks, (std::vector<int32_t>{5}));
  EXPECT_EQ(f.lower.verts, (std::vector<core::Id>{8, 9, 11, 10, 11}));  // shifted by the first piece's 8 points
  EXPECT_EQ(f.lower.tags, (std::vector<int32_t>{0, 0}));
}

template <typename T>
std::string Bytes(std::initializer_list<T> values, bool big_endian = false) {
  std::string s;
  for (T v : values) {
    unsigned char b[sizeof(T)];
    std::memcpy(b, &v, sizeof(T));
    for (size_t i = 0; i < sizeof(T); ++i) s.push_back(static_cast<char>(b[big_endian ? sizeof(T) - 1 - i : i]));
  }
  return s;
}

// One array's appended block: a header of `header_size` bytes with the byte count, then the data.
std::string Block(const std::string& data, size_t header_size, bool big_endian) {
  return absl::StrCat(header_size == 4 ? Bytes<uint32_t>({static_cast<uint32_t>(data.size())}, big_endian)
                                       : Bytes<uint64_t>({data.size()}, big_endian),
                      data);
}

// A unit quad (block 7) as raw appended data, with point data whose bytes look like markup.
std::string AppendedQuad(size_t header_size, bool big_endian, bool base64) {
  const bool be = big_endian;
  const std::vector<std::pair<std::string, std::string>> arrays = {
      {"<DataArray type=\"Float64\" Name=\"Points\" NumberOfComponents=\"3\" format=\"appended\" offset=\"%\"/>",
       Block(Bytes<double>({0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0}, be), header_size, be)},
      {"<DataArray type=\"Int32\" Name=\"connectivity\" format=\"appended\" offset=\"%\"/>",
       Block(Bytes<int32_t>({0, 1, 2, 3}, be), header_size, be)},
      {"<DataArray type=\"Int32\" Name=\"offsets\" format=\"appended\" offset=\"%\"/>",
       Block(Bytes<int32_t>({4}, be), header_size, be)},
      {"<DataArray type=\"UInt8\" Name=\"types\" format=\"appended\" offset=\"%\"/>",
       Block(Bytes<uint8_t>({9}, be), header_size, be)},
      {"<DataArray type=\"UInt16\" Name=\"CellEntityIds\" format=\"appended\" offset=\"%\"/>",
       Block(Bytes<uint16_t>({7}, be), header_size, be)},
      {"<DataArray type=\"UInt8\" Name=\"junk\" format=\"appended\" offset=\"%\"/>",
       Block("<<>>&</VTKFile></AppendedData>", header_size, be)},
  };
  std::vector<std::string> tags;
  std::string appended;
  for (const auto& [tag, block] : arrays) {
    tags.push_back(absl::StrReplaceAll(tag, {{"%", absl::StrCat(appended.size())}}));
    if (base64) {
      // VTK encodes the header and the data separately.
      appended += absl::Base64Escape(block.substr(0, header_size)) + absl::Base64Escape(block.substr(header_size));
    } else {
      appended += block;
    }
  }
  return absl::StrCat("<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"",
                      be ? "BigEndian" : "LittleEndian", "\" header_type=\"", header_size == 4 ? "UInt32" : "UInt64",
                      "\">\n<UnstructuredGrid>\n<Piece NumberOfPoints=\"4\" NumberOfCells=\"1\">\n<PointData>", tags[5],
                      "</PointData>\n<Points>", tags[0], "</Points>\n<Cells>\n", tags[1], "\n", tags[2], "\n", tags[3],
                      "\n</Cells>\n<CellData>", tags[4],
                      "</CellData>\n</Piece>\n</UnstructuredGrid>\n<AppendedData encoding=\"",
                      base64 ? "base64" : "raw", "\">\n  _", appended, "\n</AppendedData>\n</VTKFile>\n");
}

TEST(VtuTest, ReadsHandBuiltAppended) {
  for (size_t header : {4, 8}) {
    for (bool be : {false, true}) {
      for (bool base64 : {false, true}) {
        SCOPED_TRACE(absl::StrCat("header ", header, " big-endian ", be, " base64 ", base64));
        ASSERT_OK_AND_ASSIGN(MeshFile f, ParseVtu(AppendedQuad(header, be, base64), "app.vtu"));
        EXPECT_EQ(f.mesh.coords, (std::vector<double>{0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0}));
        EXPECT_EQ(f.mesh.cell2verts, (std::vector<core::Id>{0, 1, 2, 3}));
        EXPECT_EQ(f.mesh.cell_blocks, (std::vector<int32_t>{7}));
      }
    }
  }
}

// Inline base64 with the header and the data encoded as one chunk (not VTK's way, but some writers do it).
TEST(VtuTest, ReadsJointlyEncodedBase64) {
  auto inline_array = [](absl::string_view attrs, const std::string& data) {
    return absl::StrCat("<DataArray ", attrs, " format=\"binary\">\n   ", absl::Base64Escape(Block(data, 4, false)),
                        "\n</DataArray>");
  };
  const std::string text = absl::StrCat(
      "<VTKFile type=\"UnstructuredGrid\" byte_order=\"LittleEndian\">\n<UnstructuredGrid>\n"
      "<Piece NumberOfPoints=\"4\" NumberOfCells=\"1\">\n<Points>",
      inline_array("type=\"Float32\" NumberOfComponents=\"3\"", Bytes<float>({0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0})),
      "</Points>\n<Cells>", inline_array("type=\"Int64\" Name=\"connectivity\"", Bytes<int64_t>({0, 1, 2, 3})),
      inline_array("type=\"Int64\" Name=\"offsets\"", Bytes<int64_t>({4})),
      inline_array("type=\"UInt8\" Name=\"types\"", Bytes<uint8_t>({9})), "</Cells>\n<CellData>",
      inline_array("type=\"Float32\" Name=\"MaterialIds\"", Bytes<float>({-4})),
      "</CellData>\n</Piece>\n</UnstructuredGrid>\n</VTKFile>\n");
  ASSERT_OK_AND_ASSIGN(MeshFile f, ParseVtu(text, "joint.vtu"));
  EXPECT_EQ(f.mesh.cell2verts, (std::vector<core::Id>{0, 1, 2, 3}));
  EXPECT_EQ(f.mesh.cell_blocks, (std::vector<int32_t>{-4}));
}

// ---- Errors ----

struct ErrorCase {
  const char* label;
  std::string from, to;
  const char* message;
};

void ExpectErrors(const std::string& base, absl::Span<const ErrorCase> cases, absl::string_view where) {
  for (const ErrorCase& c : cases) {
    SCOPED_TRACE(c.label);
    const std::string text = absl::StrReplaceAll(base, {{c.from, c.to}});
    ASSERT_NE(text, base);
    const absl::StatusOr<MeshFile> r = ParseVtu(text, "bad.vtu");
    EXPECT_THAT(r, StatusIs(kInvalid, c.message));
    EXPECT_THAT(std::string(r.status().message()), HasSubstr(std::string(where)));
  }
}

TEST(VtuErrorTest, AsciiErrorsNameFileLineAndWhat) {
  const ErrorCase cases[] = {
      {"dataset", "type=\"UnstructuredGrid\"", "type=\"PolyData\"",
       "<VTKFile type=\"PolyData\">: meshadapt reads only type=\"UnstructuredGrid\""},
      {"root", "<VTKFile ", "<VTKFIle ", "end tag </VTKFile> does not match <VTKFIle>"},
      {"npoints more", "NumberOfPoints=\"6\"", "NumberOfPoints=\"7\"",
       "<DataArray Name=\"Points\">: found 18 values, expected 21"},
      {"npoints fewer", "NumberOfPoints=\"6\"", "NumberOfPoints=\"5\"",
       "<DataArray Name=\"Points\">: more than the expected 15 values"},
      {"npoints attr", "NumberOfPoints=\"6\"", "NumberOfPoints=\"six\"",
       "<Piece NumberOfPoints=\"six\">: expected an integer"},
      {"ncells missing", "NumberOfCells=\"2\"", "", "<Piece>: missing attribute NumberOfCells"},
      {"offsets decrease", "4 8\n", "8 4\n",
       "<DataArray Name=\"offsets\">: offset 1 (4) is less than the one before (8)"},
      {"offsets negative", "4 8\n", "-1 8\n", "offset 0 (-1) is negative"},
      {"offsets past", "4 8\n", "4 9\n", "<DataArray Name=\"connectivity\">: found 8 values, expected 9"},
      {"offsets short", "4 8\n", "4 7\n", "<DataArray Name=\"connectivity\">: more than the expected 7 values"},
      {"offsets float", "type=\"Int64\" Name=\"offsets\"", "type=\"Float32\" Name=\"offsets\"",
       "<DataArray Name=\"offsets\">: type=\"Float32\", expected an integer type"},
      {"poly-vertex", "9 9", "9 2", "<DataArray Name=\"types\">: cell 1 has VTK cell type 2 (poly-vertex)"},
      {"poly-line", "9 9", "4 9", "cell 0 has VTK cell type 4 (poly-line)"},
      {"unknown type", "9 9", "9 200", "cell 1 has VTK cell type 200 (unknown)"},
      {"point count", "9 9", "9 12", "cell 1 has 4 points, but VTK cell type 12 (hexahedron) has 8"},
      {"tet", "9 9", "9 10",
       "bad.vtu:30: <DataArray Name=\"types\">: cell 1 is a tetrahedron (VTK type 10), but "
       "meshadapt handles all-hexahedral meshes only"},
      {"point id", "1 2 5 4", "1 2 6 4", "cell 1 of the piece references point 6, but the piece has 6 points"},
      {"block id", "5 6<", "5 6.5<", "<DataArray Name=\"MaterialIds\">: value 6.5 of cell 1 is not an integral"},
      {"block comps", "Name=\"MaterialIds\"", "Name=\"MaterialIds\" NumberOfComponents=\"2\"",
       "block ids must have 1 component"},
      {"garbage value", "2 1 0\n", "2 x 0\n", "<DataArray Name=\"Points\">: expected a number, found 'x'"},
      {"components", "NumberOfComponents=\"3\"", "NumberOfComponents=\"2\"", "NumberOfComponents=\"2\", expected 3"},
      {"no cells", "<Cells>", "<Cellz>", "end tag </Cells> does not match <Cellz>"},
      {"no offsets", "Name=\"offsets\"", "Name=\"offset\"", "<Cells> has no <DataArray Name=\"offsets\">"},
      {"no points", "<Points>", "<Point>", "end tag </Points> does not match <Point>"},
      {"mismatch", "</Cells>", "</Cell>", "end tag </Cell> does not match <Cells> opened on line 22"},
      {"comment", "<!-- two quads, written by hand -->", "<!-- two quads", "file ends inside an XML comment"},
      {"header type", "header_type=\"UInt64\"", "header_type=\"UInt16\"", "expected UInt32 or UInt64"},
      {"byte order", "byte_order=\"LittleEndian\"", "byte_order=\"Middle\"", "expected LittleEndian or BigEndian"},
      {"format", "Name=\"types\" format=\"ascii\"", "Name=\"types\" format=\"hex\"", "unknown format=\"hex\""},
      {"type", "type=\"UInt8\"", "type=\"Float16\"", "<DataArray Name=\"types\">: unsupported type=\"Float16\""},
      {"appended", "Name=\"types\" format=\"ascii\"", "Name=\"types\" format=\"appended\" offset=\"0\"",
       "format=\"appended\" but no <AppendedData>"},
      {"attribute", "Name=\"types\"", "Name=types", "<DataArray Name>: expected a quoted value"},
      {"text outside", "</VTKFile>\n", "</VTKFile>\nmore\n", "text outside the root element"},
      {"second root", "</VTKFile>\n", "</VTKFile>\n<VTKFile/>", "markup after the end of the root element"},
      {"unclosed", "</VTKFile>\n", "", "file ends inside <VTKFile> opened on line 3"},
  };
  ExpectErrors(kTwoQuads, cases, "bad.vtu:");
}

TEST(VtuErrorTest, MessagesCarryTheLine) {
  const ErrorCase cases[] = {
      {"types", "9 9", "9 2", "bad.vtu:30: <DataArray Name=\"types\">"},
      {"offsets", "4 8\n", "8 4\n", "bad.vtu:27: <DataArray Name=\"offsets\">"},
      {"block", "5 6<", "5 6.5<", "bad.vtu:34: <DataArray Name=\"MaterialIds\">"},
      {"conn", "1 2 5 4", "1 2 5 -4", "bad.vtu:24: <DataArray Name=\"connectivity\">"},
      {"dataset", "type=\"UnstructuredGrid\"", "type=\"ImageData\"", "bad.vtu:3: <VTKFile type=\"ImageData\">"},
  };
  ExpectErrors(kTwoQuads, cases, "bad.vtu:");
}

TEST(VtuErrorTest, BinaryErrorsNameTheByteOffset) {
  const std::string good = AppendedQuad(4, false, false);
  const size_t data = AppendedStart(good);
  const ErrorCase cases[] = {
      {"offset past end", "offset=\"0\"", "offset=\"99999\"", "offset=\"99999\" is past the end of the appended data"},
      {"npoints", "NumberOfPoints=\"4\"", "NumberOfPoints=\"5\"",
       "<DataArray Name=\"Points\">: the data header says 96 bytes, but 15 values of Float64 (NumberOfPoints x 3 "
       "components) need 120"},
      {"lz4", "header_type=\"UInt32\"", "header_type=\"UInt32\" compressor=\"vtkLZ4DataCompressor\"",
       "compressor=\"vtkLZ4DataCompressor\" is not supported"},
      {"lzma", "header_type=\"UInt32\"", "header_type=\"UInt32\" compressor=\"vtkLZMADataCompressor\"",
       "compressor=\"vtkLZMADataCompressor\" is not supported"},
      {"encoding", "encoding=\"raw\"", "encoding=\"hex\"", "<AppendedData encoding=\"hex\">: expected raw or base64"},
      {"underscore", "\n  _", "\n  ", "<AppendedData>: expected '_' before the data"},
      {"truncated", "\n</AppendedData>\n</VTKFile>\n", "", "file ends inside <AppendedData>"},
      {"float conn", "type=\"Int32\" Name=\"connectivity\"", "type=\"Float32\" Name=\"connectivity\"",
       "type=\"Float32\", expected an integer type"},
  };
  ExpectErrors(good, cases, "bad.vtu");
  // A connectivity value out of range points at its byte.
  std::string bad = good;
  const size_t conn = data + std::stoul(good.substr(good.find("offset=\"", good.find("connectivity")) + 8)) + 4;
  bad[conn + 8] = 9;
  EXPECT_THAT(
      ParseVtu(bad, "b.vtu"),
      StatusIs(kInvalid, absl::StrCat("b.vtu: byte offset ", conn + 8,
                                      ": <DataArray Name=\"connectivity\">: cell 0 of the piece references point 9")));
  // A header claiming more bytes than the file has.
  bad = good;
  const size_t points = data + std::stoul(good.substr(good.find("offset=\"", good.find("\"Points\"")) + 8));
  bad[points + 3] = 0x40;
  EXPECT_THAT(ParseVtu(bad, "b.vtu"), StatusIs(kInvalid, absl::StrCat("b.vtu: byte offset ", points, ":")));
  bad = absl::StrReplaceAll(good, {{"NumberOfPoints=\"4\"", "NumberOfPoints=\"2000000000\""}});
  EXPECT_THAT(ParseVtu(bad, "b.vtu"), StatusIs(kInvalid, "the data header says 96 bytes"));
}

TEST(VtuErrorTest, BadBase64AndZlib) {
  MeshFile f = TestFile(false);
  ASSERT_OK_AND_ASSIGN(const std::string b64, Format(f, Encoding::kBase64, false));
  const size_t start = b64.find("format=\"binary\">") + 16;
  const size_t first = b64.find_first_not_of(" \n", start);
  std::string bad = b64;
  bad[first + 13] = '*';
  EXPECT_THAT(ParseVtu(bad, "b.vtu"), StatusIs(kInvalid, absl::StrCat("b.vtu: byte offset ", first + 13,
                                                                      ": <DataArray Name=\"Points\">: invalid base64 "
                                                                      "character 0x2a")));
  bad = b64;
  bad[first + 1] = '=';
  EXPECT_THAT(ParseVtu(bad, "b.vtu"), StatusIs(kInvalid, "invalid base64 padding"));
  bad = b64;
  bad.erase(first + 20, 40);  // the data runs out before the header's byte count
  EXPECT_THAT(ParseVtu(bad, "b.vtu"), StatusIs(kInvalid, "base64 data ends inside <DataArray Name=\"Points\">"));

  ASSERT_OK_AND_ASSIGN(const std::string z, Format(f, Encoding::kBinary, true));
  const size_t data = AppendedStart(z);
  bad = z;
  bad[data + 32 + 10] ^= 0x55;  // inside the first compressed block (after the 4-word header)
  EXPECT_THAT(ParseVtu(bad, "z.vtu"), StatusIs(kInvalid,
                                               "<DataArray Name=\"Points\">: zlib data of compressed block 0 "
                                               "is corrupt"));
  EXPECT_THAT(ParseVtu(bad, "z.vtu"), StatusIs(kInvalid, absl::StrCat("z.vtu: byte offset ", data + 32, ":")));
  bad = z;
  bad[data] = 2;  // 2 blocks: the sizes no longer add up
  EXPECT_THAT(ParseVtu(bad, "z.vtu"), StatusIs(kInvalid, "<DataArray Name=\"Points\">: the data header says"));
  bad = z;
  bad[data + 5] = 0x7f;  // 2^40 blocks: the header cannot hold their sizes
  EXPECT_THAT(ParseVtu(bad, "z.vtu"), StatusIs(kInvalid, "compressed blocks cannot fit"));
  bad = z;
  bad[data + 18] = 0x7f;  // the last block bigger than the block size
  EXPECT_THAT(ParseVtu(bad, "z.vtu"), StatusIs(kInvalid, "invalid compression header"));
  bad = z;
  bad[data + 28] = 0x7f;  // an absurd compressed size
  EXPECT_THAT(ParseVtu(bad, "z.vtu"), StatusIs(kInvalid, "compressed block 0 of"));
}

TEST(VtuErrorTest, Garbage) {
  EXPECT_THAT(ParseVtu("", "g.vtu"), StatusIs(kInvalid, "g.vtu:1: no XML element"));
  EXPECT_THAT(ParseVtu("hello", "g.vtu"), StatusIs(kInvalid, "g.vtu:1: text outside the root element"));
  EXPECT_THAT(ParseVtu("<?xml version=\"1.0\"?>\n<Mesh/>", "g.vtu"),
              StatusIs(kInvalid, "g.vtu:2: expected the root element <VTKFile>, found <Mesh>"));
  EXPECT_THAT(ParseVtu("<VTKFile type=\"UnstructuredGrid\"/>", "g.vtu"),
              StatusIs(kInvalid, "has no <UnstructuredGrid> element"));
  EXPECT_THAT(ParseVtu("<VTKFile type=\"UnstructuredGrid\"><UnstructuredGrid/></VTKFile>", "g.vtu"),
              StatusIs(kInvalid, "<UnstructuredGrid> has no <Piece>"));
  EXPECT_THAT(ParseVtu("<VTKFile type=\"UnstructuredGrid\"><UnstructuredGrid><Piece NumberOfPoints=\"0\" "
                       "NumberOfCells=\"0\"/></UnstructuredGrid></VTKFile>",
                       "g.vtu"),
              StatusIs(kInvalid, "<Piece> has no <Points><DataArray>"));
  std::string noise = "<VTKFile type=\"UnstructuredGrid\">";
  for (int i = 0; i < 3000; ++i) noise.push_back(static_cast<char>((i * 7919) % 256));
  EXPECT_THAT(ParseVtu(noise, "g.vtu"), StatusIs(kInvalid, "g.vtu:"));
}

// Every prefix fails (only the final newline may go): the XML must close, appended data must be followed by
// its closing tags.
TEST(VtuTruncationTest, EveryPrefixFails) {
  MeshFile f;
  f.mesh = testing::QuadGrid(2, 1);
  const core::Id line[2] = {0, 1};
  f.lower.Add(core::LowerCellType::kLine, line, 7);
  for (Encoding e : {Encoding::kAscii, Encoding::kBase64, Encoding::kBinary}) {
    for (bool compress : {false, true}) {
      if (e == Encoding::kAscii && compress) continue;
      ASSERT_OK_AND_ASSIGN(const std::string bytes, Format(f, e, compress));
      for (size_t n = 0; n + 1 < bytes.size(); ++n) {
        EXPECT_THAT(ParseVtu(absl::string_view(bytes).substr(0, n), "cut.vtu"), StatusIs(kInvalid, "cut.vtu"))
            << "prefix of " << n << " bytes, " << EncodingName(e) << " compress " << compress;
      }
      EXPECT_OK(ParseVtu(absl::string_view(bytes).substr(0, bytes.size() - 1), "cut.vtu"));
    }
  }
  for (bool base64 : {false, true}) {
    const std::string bytes = AppendedQuad(8, true, base64);
    for (size_t n = 0; n + 1 < bytes.size(); ++n) {
      EXPECT_THAT(ParseVtu(absl::string_view(bytes).substr(0, n), "cut.vtu"), StatusIs(kInvalid, "cut.vtu"));
    }
  }
}

// Read speed of a 1M-hex file in each VTU encoding (run with --gtest_also_run_disabled_tests). MB/s are of
// file bytes; the first (cold) and the best of three runs.
TEST(VtuSpeedTest, DISABLED_Read1MHex) {
  MeshFile f;
  f.mesh = testing::HexGrid(100, 100, 100);
  for (Encoding e : {Encoding::kBinary, Encoding::kBase64, Encoding::kAscii}) {
    for (bool compress : {false, true}) {
      if (e == Encoding::kAscii && compress) continue;
      ASSERT_OK_AND_ASSIGN(const std::string bytes, Format(f, e, compress));
      double first = 0, best = 1e30;
      for (int rep = 0; rep < 3; ++rep) {
        const auto t0 = std::chrono::steady_clock::now();
        const absl::StatusOr<MeshFile> r = ParseVtu(bytes, "speed.vtu");
        const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        ASSERT_OK(r);
        ASSERT_EQ(r->mesh.ncells(), 1000000);
        if (rep == 0) first = s;
        best = std::min(best, s);
      }
      std::printf("VTU %s%s: %.1f MB, first %.3f s (%.0f MB/s), best %.3f s (%.0f MB/s)\n", EncodingName(e).data(),
                  compress ? " zlib" : "", bytes.size() / 1e6, first, bytes.size() / 1e6 / first, best,
                  bytes.size() / 1e6 / best);
    }
  }
}

}  // namespace
}  // namespace meshadapt::io
