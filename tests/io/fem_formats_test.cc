// SPDX-License-Identifier: Apache-2.0
// MFEM, MEDIT and Abaqus readers and writers: round trips, files made by meshio (an independent writer) from
// gmsh meshes, our files read back by meshio, hand-written MFEM samples, and malformed or unsupported input.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>
#include <string>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"
#include "core/io/abaqus.h"
#include "core/io/io_util.h"
#include "core/io/medit.h"
#include "core/io/mesh_file.h"
#include "core/io/mfem.h"
#include "core/validate.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "tests/testing/mesh_builders.h"
#include "tests/testing/set_checks.h"
#include "tests/testing/shell.h"
#include "tests/testing/status_matchers.h"

namespace meshadapt::io {
namespace {

using core::Id;
using P = std::array<double, 3>;
using ::meshadapt::testing::NodeSetWhere;
using ::meshadapt::testing::SideSetWhere;
using ::meshadapt::testing::StatusIs;
using ::testing::HasSubstr;

constexpr auto kInvalid = absl::StatusCode::kInvalidArgument;

bool Near(double a, double b) { return std::abs(a - b) < 1e-9; }

std::string TempPath(const std::string& name) {
  return ::testing::TempDir() + "/" + ::testing::UnitTest::GetInstance()->current_test_info()->name() + "_" + name;
}

// Two blocks, three side sets (two named), two node sets (one named; the corner node is in both).
MeshFile Fixture(bool hex) {
  MeshFile f;
  f.mesh = hex ? testing::HexGrid(4, 3, 3, 0.5) : testing::QuadGrid(8, 6, 0.25);
  testing::SplitBlocks(&f.mesh, 1.0, 3, 7);
  const int up = hex ? 2 : 1;
  const double top = 1.5;
  f.sets.side_sets.push_back(SideSetWhere(f.mesh, 1, "bottom", [up](const P& c) { return Near(c[up], 0); }));
  f.sets.side_sets.push_back(SideSetWhere(f.mesh, 2, "top", [up, top](const P& c) { return Near(c[up], top); }));
  f.sets.side_sets.push_back(SideSetWhere(f.mesh, 5, "", [](const P& c) { return Near(c[0], 0); }));
  f.sets.node_sets.push_back(NodeSetWhere(f.mesh, 1, "origin", [](const P& x) { return Near(x[0] + x[1] + x[2], 0); }));
  f.sets.node_sets.push_back(NodeSetWhere(f.mesh, 9, "", [](const P& x) { return Near(x[0], 0); }));
  return f;
}

core::MeshSets Normalized(core::MeshSets sets, bool keep_names) {
  core::NormalizeSets(&sets);
  if (!keep_names) {
    sets.block_names.clear();
    for (core::SideSet& s : sets.side_sets) s.name.clear();
    for (core::NodeSet& s : sets.node_sets) s.name.clear();
  }
  return sets;
}

// Writes `f` in `format`, reads it back (format from the content) and checks mesh and sets against `want`.
void ExpectRoundTrip(const MeshFile& f, FileFormat format, const core::MeshSets& want, bool names,
                     int64_t want_warnings) {
  std::vector<std::string> warnings;
  WriteOptions options;
  options.warnings = &warnings;
  ASSERT_OK_AND_ASSIGN(const std::string bytes, FormatMeshFile(f, format, options));
  EXPECT_EQ(static_cast<int64_t>(warnings.size()), want_warnings) << absl::StrJoin(warnings, "\n");
  ASSERT_OK_AND_ASSIGN(const MeshFile back, ParseMeshFile(bytes, format == FileFormat::kAbaqus ? "x.inp" : "x.mesh"));
  EXPECT_EQ(back.mesh, f.mesh);  // coordinates bit for bit, cells in order, block ids
  core::LowerDimCells rest;
  const core::MeshSets sets = CollectSets(back, &rest);
  EXPECT_EQ(rest.ncells(), 0);
  const core::MeshSets got = Normalized(sets, names);
  EXPECT_EQ(got.side_sets, want.side_sets);
  EXPECT_EQ(got.node_sets, want.node_sets);
  EXPECT_EQ(got.block_names, want.block_names);
  EXPECT_OK(core::ValidateSets(back.mesh, sets));
  // Written again, the same bytes: the reader loses nothing the writer put.
  ASSERT_OK_AND_ASSIGN(const std::string again, FormatMeshFile(back, format, {}));
  EXPECT_EQ(again, bytes);
}

TEST(FemFormatsTest, AbaqusRoundTripKeepsBlocksAndSets) {
  for (bool hex : {false, true}) {
    SCOPED_TRACE(hex ? "HEX8" : "QUAD4");
    const MeshFile f = Fixture(hex);
    ExpectRoundTrip(f, FileFormat::kAbaqus, Normalized(f.sets, true), true, 0);
  }
}

TEST(FemFormatsTest, MeditRoundTripKeepsBlocksAndSets) {
  for (bool hex : {false, true}) {
    SCOPED_TRACE(hex ? "HEX8" : "QUAD4");
    const MeshFile f = Fixture(hex);
    // A vertex has one reference: the corner stays in node set 1 only (a warning says so), and names go.
    core::MeshSets want = Normalized(f.sets, false);
    std::erase(want.node_sets[1].nodes, want.node_sets[0].nodes[0]);
    ExpectRoundTrip(f, FileFormat::kMedit, want, false, 2);
  }
}

TEST(FemFormatsTest, MfemRoundTripKeepsBlocksAndSideSets) {
  for (bool hex : {false, true}) {
    SCOPED_TRACE(hex ? "HEX8" : "QUAD4");
    const MeshFile f = Fixture(hex);
    core::MeshSets want = Normalized(f.sets, false);
    want.node_sets.clear();  // MFEM has none: a warning says so
    ExpectRoundTrip(f, FileFormat::kMfem, want, false, 2);
  }
}

// Names that are no Abaqus label are made one that still reads as a block (found by abaqus_fuzzer: a name
// made "_..." was no block when read back).
TEST(FemFormatsTest, AbaqusLabelsOfOddNames) {
  MeshFile f = Fixture(true);
  f.sets.block_names = {{3, "\xf9lock"}, {7, "2nd part"}};
  ASSERT_OK_AND_ASSIGN(const std::string bytes, FormatMeshFile(f, FileFormat::kAbaqus, {}));
  EXPECT_THAT(bytes, HasSubstr("*ELSET, ELSET=set_lock\n"));
  EXPECT_THAT(bytes, HasSubstr("*ELSET, ELSET=set2nd_part\n"));
  ASSERT_OK_AND_ASSIGN(const MeshFile back, ParseMeshFile(bytes, "x.inp"));
  EXPECT_EQ(core::CountBlocks(back.mesh).size(), 2u);
  EXPECT_EQ(back.physical_names.at({3, 1}), "set_lock");
}

TEST(FemFormatsTest, ExtensionsAndContentDecide) {
  EXPECT_EQ(FormatFromPath("a/b.MESH").value(), FileFormat::kMedit);
  EXPECT_EQ(FormatFromPath("b.inp").value(), FileFormat::kAbaqus);
  EXPECT_EQ(OutputFormatFromPath("b.mesh", {.mesh_format = FileFormat::kMfem}).value(), FileFormat::kMfem);
  EXPECT_EQ(OutputFormatFromPath("b.mesh", {}).value(), FileFormat::kMedit);
  EXPECT_EQ(OutputFormatFromPath("b.inp", {.mesh_format = FileFormat::kMfem}).value(), FileFormat::kAbaqus);
  const MeshFile f = Fixture(false);
  // A .mesh file is read as what its first line says; a misnamed one too.
  for (FileFormat format : {FileFormat::kMfem, FileFormat::kMedit, FileFormat::kAbaqus}) {
    ASSERT_OK_AND_ASSIGN(const std::string bytes, FormatMeshFile(f, format, {}));
    for (const char* name : {"x.mesh", "x.inp", "x.msh"}) {
      ASSERT_OK_AND_ASSIGN(const MeshFile back, ParseMeshFile(bytes, name));
      EXPECT_EQ(back.mesh, f.mesh) << name;
    }
  }
  // Content that matches nothing: the extension's reader says what is wrong.
  EXPECT_THAT(ParseMeshFile("Vertices 3\n", "x.mesh"), StatusIs(kInvalid, "x.mesh:1: expected 'MeshVersionFormatted'"));
  EXPECT_THAT(ParseMeshFile("1, 0, 0\n", "x.inp"), StatusIs(kInvalid, "no *NODE data"));
  EXPECT_THAT(ParseMeshFile("hello\n", "x.stl"), StatusIs(kInvalid, "'MFEM mesh v1.0' for MFEM"));
}

// --- MFEM samples written from the documented format (meshio does not read or write MFEM) ---

TEST(FemFormatsTest, MfemHandWrittenQuadsWithBoundaryAttributes) {
  // Two squares side by side (attributes 1 and 2), the outer boundary in 3 attributes; comments anywhere.
  const std::string text =
      "MFEM mesh v1.0\n# two squares\n\ndimension\n2\n\nelements\n2\n1 3 0 1 4 3\n2 3 1 2 5 4\n\n"
      "boundary\n6\n1 1 0 1\n1 1 1 2\n2 1 2 5\n3 1 5 4\n3 1 4 3\n2 1 3 0  # left\n\n"
      "vertices\n6\n2\n0 0\n1 0\n2 0\n0 1\n1 1\n2 1\n";
  ASSERT_OK_AND_ASSIGN(const MeshFile f, ParseMeshFile(text, "two.mesh"));
  EXPECT_EQ(f.mesh.cell_type, core::CellType::kQuad4);
  EXPECT_EQ(f.mesh.nverts(), 6);
  EXPECT_EQ(f.mesh.cell_blocks, (std::vector<int32_t>{1, 2}));
  EXPECT_EQ(f.mesh.cell2verts, (std::vector<Id>{0, 1, 4, 3, 1, 2, 5, 4}));
  EXPECT_OK(core::CheckValid(f.mesh));
  core::LowerDimCells rest;
  const core::MeshSets sets = CollectSets(f, &rest);
  ASSERT_EQ(sets.side_sets.size(), 3u);
  EXPECT_EQ(sets.side_sets[0].size(), 2);
  EXPECT_EQ(sets.side_sets[1].size(), 2);
  EXPECT_EQ(sets.side_sets[2].size(), 2);
  EXPECT_EQ(rest.ncells(), 0);
}

TEST(FemFormatsTest, MfemHandWrittenCube) {
  const std::string text =
      "MFEM mesh v1.0\n\ndimension\n3\n\nelements\n1\n4 5 0 1 2 3 4 5 6 7\n\nboundary\n2\n"
      "1 3 0 3 2 1\n6 3 4 5 6 7\n\nvertices\n8\n3\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n0 0 1\n1 0 1\n1 1 1\n0 1 1\n";
  ASSERT_OK_AND_ASSIGN(const MeshFile f, ParseMeshFile(text, "cube.mesh"));
  EXPECT_EQ(f.mesh.cell_type, core::CellType::kHex8);
  EXPECT_EQ(f.mesh.cell_blocks, (std::vector<int32_t>{4}));
  EXPECT_OK(core::CheckValid(f.mesh));  // MFEM's cube order is VTK's: positive Jacobian as read
  core::LowerDimCells rest;
  const core::MeshSets sets = CollectSets(f, &rest);
  ASSERT_EQ(sets.side_sets.size(), 2u);
  EXPECT_EQ(sets.side_sets[0].local_facets, (std::vector<int8_t>{0}));  // bottom
  EXPECT_EQ(sets.side_sets[1].id, 6);
  EXPECT_EQ(sets.side_sets[1].local_facets, (std::vector<int8_t>{1}));  // top
}

TEST(FemFormatsTest, MfemInlineQuadAndHex) {
  ASSERT_OK_AND_ASSIGN(const MeshFile q,
                       ParseMeshFile("MFEM INLINE mesh v1.0\n\ntype = quad\nnx = 4\nny = 3\nsx = 2.0\nsy=1.5\n", "q.mesh"));
  EXPECT_EQ(q.mesh.ncells(), 12);
  EXPECT_EQ(q.mesh.nverts(), 20);
  EXPECT_OK(core::CheckValid(q.mesh));
  core::LowerDimCells rest;
  core::MeshSets sets = CollectSets(q, &rest);
  ASSERT_EQ(sets.side_sets.size(), 4u);
  std::map<int32_t, Id> sizes;
  for (const core::SideSet& s : sets.side_sets) sizes[s.id] = s.size();
  EXPECT_EQ(sizes, (std::map<int32_t, Id>{{1, 4}, {2, 3}, {3, 4}, {4, 3}}));  // bottom right top left
  EXPECT_EQ(q.mesh.coords[3 * 19], 2.0);
  EXPECT_EQ(q.mesh.coords[3 * 19 + 1], 1.5);
  ASSERT_OK_AND_ASSIGN(const MeshFile h, ParseMeshFile("MFEM INLINE mesh v1.0\ntype = hex\nnx = 2\nny = 3\nnz = 4\n"
                                                       "sx = 1\nsy = 1\nsz = 2\n",
                                                       "h.mesh"));
  EXPECT_EQ(h.mesh.ncells(), 24);
  EXPECT_OK(core::CheckValid(h.mesh));
  sets = CollectSets(h, &rest);
  sizes.clear();
  for (const core::SideSet& s : sets.side_sets) sizes[s.id] = s.size();
  // bottom, front, right, back, left, top as MFEM's MakeCartesian3D numbers them.
  EXPECT_EQ(sizes, (std::map<int32_t, Id>{{1, 6}, {2, 8}, {3, 12}, {4, 8}, {5, 12}, {6, 6}}));
  EXPECT_THAT(ParseMeshFile("MFEM INLINE mesh v1.0\ntype = tet\nnx = 2\nny = 2\nnz = 2\n", "t.mesh"),
              StatusIs(kInvalid, "INLINE mesh type 'tet'"));
  EXPECT_THAT(ParseMeshFile("MFEM INLINE mesh v1.0\ntype = quad\nnx = 100000\nny = 100000\n", "big.mesh"),
              StatusIs(kInvalid, "more than 20000000 cells"));
  EXPECT_THAT(ParseMeshFile("MFEM INLINE mesh v1.0\ntype = quad\nnx = 2\n", "q.mesh"), StatusIs(kInvalid, "ny missing"));
}

TEST(FemFormatsTest, MfemRefusesWhatItCannotRead) {
  const std::string head = "MFEM mesh v1.0\ndimension\n2\nelements\n";
  EXPECT_THAT(ParseMeshFile(head + "1\n1 2 0 1 2\nboundary\n0\nvertices\n3\n2\n0 0\n1 0\n0 1\n", "t.mesh"),
              StatusIs(kInvalid, "t.mesh:6: element 0 is a triangle (geometry 2)"));
  EXPECT_THAT(ParseMeshFile(head + "1\n1 3 0 1 2 3\nboundary\n0\nvertices\n4\n\nnodes\nFiniteElementSpace\n", "c.mesh"),
              StatusIs(kInvalid, "curved or high-order"));
  EXPECT_THAT(ParseMeshFile("MFEM mesh v1.2\n", "v.mesh"), StatusIs(kInvalid, "'MFEM mesh v1.2'"));
  EXPECT_THAT(ParseMeshFile("MFEM NC mesh v1.0\n", "v.mesh"), StatusIs(kInvalid, "reads 'MFEM mesh v1.0'"));
  EXPECT_THAT(ParseMeshFile(head + "1\n1 3 0 1 2 9\nvertices\n4\n2\n0 0\n1 0\n1 1\n0 1\n", "r.mesh"),
              StatusIs(kInvalid, "r.mesh:6: quadrilateral 0 references vertex 9"));
  EXPECT_THAT(ParseMeshFile(head + "2000000000\n1 3 0 1 2 3\n", "n.mesh"), StatusIs(kInvalid, "bytes are left"));
  EXPECT_THAT(ParseMeshFile(head + "1\n1 3 0 1 2\n", "e.mesh"), StatusIs(kInvalid, "file ends"));
}

// --- MEDIT and Abaqus specifics ---

TEST(FemFormatsTest, MeditRefusesWhatItCannotRead) {
  const std::string head = "MeshVersionFormatted 2\nDimension 2\nVertices\n4\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n";
  EXPECT_THAT(ParseMeshFile(head + "Quadrilaterals\n1\n1 2 3 4 1\nTriangles\n1\n1 2 3 1\nEnd\n", "m.mesh"),
              StatusIs(kInvalid, "m.mesh:14: cell 2 is a triangle, but meshadapt handles all-quadrilateral"));
  EXPECT_THAT(ParseMeshFile(head + "QuadrilateralsQ2\n1\n", "q2.mesh"), StatusIs(kInvalid, "second- or higher-order"));
  EXPECT_THAT(ParseMeshFile(head + "Quadrilaterals\n1\n1 2 3 5 1\n", "r.mesh"),
              StatusIs(kInvalid, "r.mesh:11: cell 1 (quadrilateral) references vertex 5"));
  EXPECT_THAT(ParseMeshFile(head + "Quadrilaterals\n900000000\n1 2 3 4 1\n", "n.mesh"), StatusIs(kInvalid, "bytes are left"));
  // Corners and Ridges are skipped with a warning; the mesh reads.
  ASSERT_OK_AND_ASSIGN(const MeshFile f,
                       ParseMeshFile(head + "Corners\n2\n1 3\nRidges\n1\n1\nQuadrilaterals\n1\n1 2 3 4 7\nEnd\n", "c.mesh"));
  EXPECT_EQ(f.mesh.cell_blocks, (std::vector<int32_t>{7}));
  EXPECT_EQ(f.warnings.size(), 2u);
}

TEST(FemFormatsTest, AbaqusPartsGenerateAndCaseInsensitiveKeywords) {
  // One part, one translated instance, sets by GENERATE and by name, a surface on an element set, lower-case
  // keywords, ** comments, a continued element line and Fortran exponents.
  const std::string text =
      "** made by hand\n*Heading\nplate\n*part, name=Plate\n*node\n 1, 0., 0.\n2, 1., 0.\n3, 2.0D0, 0.\n4, 0, 1\n"
      "5, 1, 1\n6, 2, 1\n*Element, type=CPE4R, elset=Left\n1, 1, 2, 5,\n 4\n*ELEMENT, TYPE=CPS4\n2, 2, 3, 6, 5\n"
      "*Elset, elset=RIGHT\n2\n*Elset, elset=all, generate\n1, 2, 1\n*Nset, nset=Bottom, generate\n1, 3\n"
      "*Nset, nset=corner\n1\n*Elset, elset=_bot\n left, right\n*Surface, type=ELEMENT, name=BotSurf\n_bot, S1\n"
      "*Solid Section, elset=Right, material=steel\n*end part\n*Assembly, name=A\n*Instance, name=Plate-1, part=Plate\n"
      "10., 0., 0.\n*End Instance\n*Nset, nset=tip, instance=Plate-1\n6\n*End Assembly\n*Material, name=steel\n"
      "*Elastic\n2e11, 0.3\n*Step\n*Static\n*End Step\n";
  ASSERT_OK_AND_ASSIGN(const MeshFile f, ParseMeshFile(text, "plate.inp"));
  EXPECT_EQ(f.mesh.ncells(), 2);
  EXPECT_EQ(f.mesh.coords[0], 10.0);  // translated
  EXPECT_EQ(f.mesh.coords[6], 12.0);
  EXPECT_OK(core::CheckValid(f.mesh));
  core::LowerDimCells rest;
  const core::MeshSets sets = CollectSets(f, &rest);
  // Left from ELSET= (id 1), Right from its section (id 2); "all" is no block (a warning says so).
  EXPECT_EQ(f.mesh.cell_blocks, (std::vector<int32_t>{1, 2}));
  EXPECT_EQ(sets.block_names, (std::map<int32_t, std::string>{{1, "Left"}, {2, "RIGHT"}}));
  ASSERT_EQ(sets.side_sets.size(), 1u);
  EXPECT_EQ(sets.side_sets[0].name, "BotSurf");
  EXPECT_EQ(sets.side_sets[0].size(), 2);
  ASSERT_EQ(sets.node_sets.size(), 3u);
  EXPECT_EQ(sets.node_sets[0].name, "Bottom");
  EXPECT_EQ(sets.node_sets[0].nodes, (std::vector<Id>{0, 1, 2}));
  EXPECT_EQ(sets.node_sets[2].name, "tip");
  EXPECT_THAT(f.warnings, ::testing::Contains(HasSubstr("element set all: 2 of its 2 elements are in earlier")));
}

TEST(FemFormatsTest, AbaqusRefusesWhatItCannotRead) {
  const std::string nodes = "*NODE\n1,0,0,0\n2,1,0,0\n3,1,1,0\n4,0,1,0\n5,0,0,1\n6,1,0,1\n7,1,1,1\n8,0,1,1\n";
  EXPECT_THAT(ParseMeshFile(nodes + "*ELEMENT, TYPE=C3D20R\n1,1,2,3,4,5,6,7,8,1,2,3,4,5,6,7,\n8,1,2,3,4\n", "a.inp"),
              StatusIs(kInvalid, "a.inp:11: element 1 is C3D20R, a 20-node second-order hexahedron"));
  EXPECT_THAT(ParseMeshFile(nodes + "*ELEMENT, TYPE=C3D8\n1,1,2,3,4,5,6,7,8\n*ELEMENT, TYPE=C3D4\n2,1,2,3,5\n", "m.inp"),
              StatusIs(kInvalid, "m.inp:13: cell 2 is a tetrahedron, but meshadapt handles all-quadrilateral or "
                                 "all-hexahedral meshes only"));
  EXPECT_THAT(ParseMeshFile(nodes + "*ELEMENT, TYPE=XYZ8\n1,1,2,3,4,5,6,7,8\n", "t.inp"),
              StatusIs(kInvalid, "t.inp:10: element type XYZ8 is not one meshadapt knows"));
  EXPECT_THAT(ParseMeshFile(nodes + "*ELEMENT, TYPE=C3D8\n1,1,2,3,4,5,6,7,9\n", "n.inp"),
              StatusIs(kInvalid, "n.inp:11: element 1 references node 9, which no *NODE defines"));
  EXPECT_THAT(ParseMeshFile(nodes + "*ELEMENT, TYPE=C3D8\n1,1,2,3,4,5,6,7,8,9\n", "x.inp"),
              StatusIs(kInvalid, "lists 9 nodes; the type has 8"));
  EXPECT_THAT(ParseMeshFile("*PART, NAME=A\n*END PART\n*PART, NAME=B\n", "p.inp"), StatusIs(kInvalid, "p.inp:3: a second *PART"));
  EXPECT_THAT(ParseMeshFile("*INSTANCE, NAME=A, PART=P\n1,0,0\n0,0,0,0,0,1,90\n", "r.inp"), StatusIs(kInvalid, "rotated"));
  EXPECT_THAT(ParseMeshFile("*INCLUDE, INPUT=mesh.inp\n", "i.inp"), StatusIs(kInvalid, "*INCLUDE (mesh.inp)"));
  EXPECT_THAT(ParseMeshFile(nodes + "*ELSET, ELSET=a, GENERATE\n1, 9000000000000000000\n", "g.inp"),
              StatusIs(kInvalid, "GENERATE"));
}

// --- meshio, an independent reader and writer ---

// "key value" lines a script printed.
std::map<std::string, int64_t> Counts(const std::string& output) {
  std::map<std::string, int64_t> out;
  for (absl::string_view line : absl::StrSplit(output, '\n')) {
    std::vector<std::string> f = absl::StrSplit(line, ' ');
    if (f.size() == 2) out[f[0]] = std::atoll(f[1].c_str());
  }
  return out;
}

// A gmsh mesh with two physical surfaces / volumes and a physical boundary group, written by meshio as
// Abaqus and MEDIT files; meshio's counts and ours must agree.
TEST(FemFormatsTest, MeshioFilesOfGmshMeshesRead) {
  for (bool hex : {false, true}) {
    SCOPED_TRACE(hex ? "HEX8" : "QUAD4");
    const std::string base = TempPath(hex ? "hex" : "quad");
    {
      std::ofstream geo(base + ".geo");
      geo << "SetFactory(\"OpenCASCADE\");\nRectangle(1) = {0, 0, 0, 2, 1};\nRectangle(2) = {2, 0, 0, 1, 1};\n"
             "BooleanFragments{ Surface{1,2}; Delete; }{}\nMesh.Algorithm = 11;\nMesh.RecombineAll = 1;\n"
             "Mesh.CharacteristicLengthMax = 0.25;\n";
      if (hex) {
        geo << "Extrude {0, 0, 0.5} { Surface{1, 2}; Layers{2}; Recombine; }\n"
               "Physical Volume(\"left\", 10) = {1};\nPhysical Volume(\"right\", 20) = {2};\n"
               "Physical Surface(\"bottom\", 1) = {1, 2};\n";
      } else {
        geo << "Physical Surface(\"left\", 10) = {1};\nPhysical Surface(\"right\", 20) = {2};\n"
               "Physical Curve(\"bottom\", 1) = {1, 5};\n";
      }
    }
    const testing::CommandResult gmsh = testing::RunCommand(absl::StrCat("gmsh -", hex ? 3 : 2, " '", base, ".geo' -format msh41 -o '", base, ".msh'"));
    ASSERT_EQ(gmsh.code, 0) << "gmsh must be on PATH: " << gmsh.output;
    const std::string top = hex ? "hexahedron" : "quad", facet = hex ? "quad" : "line";
    const testing::CommandResult meshio = testing::RunCommand(absl::StrCat(
        "/usr/bin/python3 -c '\nimport meshio\nm = meshio.read(\"", base, ".msh\")\nm.point_data = {}\n",
        "m.cell_data = {\"ref\": m.cell_data[\"gmsh:physical\"]}\n",
        "print(\"points\", len(m.points))\n",
        "print(\"cells\", sum(len(c.data) for c in m.cells if c.type == \"", top, "\"))\n",
        "print(\"facets\", sum(len(c.data) for c in m.cells if c.type == \"", facet, "\"))\n",
        "for k in (\"left\", \"right\"): print(k, sum(len(x) for x in m.cell_sets[k]))\n",
        "meshio.write(\"", base, ".inp\", m)\nm.cell_sets = {}\nmeshio.write(\"", base, ".mesh\", m)\n'"));
    ASSERT_EQ(meshio.code, 0) << meshio.output;
    const std::map<std::string, int64_t> want = Counts(meshio.output);
    ASSERT_GT(want.at("cells"), 40);
    for (const char* ext : {".inp", ".mesh"}) {
      SCOPED_TRACE(ext);
      ASSERT_OK_AND_ASSIGN(const MeshFile f, ReadMeshFile(base + ext));
      EXPECT_EQ(f.mesh.nverts(), want.at("points"));
      EXPECT_EQ(f.mesh.ncells(), want.at("cells"));
      EXPECT_OK(core::CheckValid(f.mesh));
      core::LowerDimCells rest;
      const core::MeshSets sets = CollectSets(f, &rest);
      const std::map<int32_t, int64_t> blocks = core::CountBlocks(f.mesh);
      ASSERT_EQ(blocks.size(), 2u);
      ASSERT_EQ(sets.side_sets.size(), 1u);
      EXPECT_EQ(sets.side_sets[0].size(), want.at("facets"));
      EXPECT_EQ(rest.ncells(), 0);
      if (std::string(ext) == ".inp") {
        // Blocks from the element sets, by name (meshio's gmsh:bounding_entities set is ignored, with a warning).
        EXPECT_EQ(sets.block_names.size(), 2u);
        for (const auto& [id, name] : sets.block_names) EXPECT_EQ(blocks.at(id), want.at(name)) << name;
        EXPECT_EQ(sets.side_sets[0].name, "bottom");
      } else {
        // MEDIT references are the gmsh physical tags.
        EXPECT_EQ(blocks.at(10), want.at("left"));
        EXPECT_EQ(blocks.at(20), want.at("right"));
        EXPECT_EQ(sets.side_sets[0].id, 1);
      }
    }
  }
}

// Our Abaqus and MEDIT files read by meshio: the same points, cells, facets and element-set sizes.
TEST(FemFormatsTest, MeshioReadsOurFiles) {
  for (bool hex : {false, true}) {
    SCOPED_TRACE(hex ? "HEX8" : "QUAD4");
    const MeshFile f = Fixture(hex);
    const std::string base = TempPath(hex ? "hex" : "quad");
    ASSERT_OK(WriteMeshFile(base + ".inp", f));
    ASSERT_OK(WriteMeshFile(base + ".mesh", f));
    const std::string top = hex ? "hexahedron" : "quad", facet = hex ? "quad" : "line";
    const testing::CommandResult meshio = testing::RunCommand(absl::StrCat(
        "/usr/bin/python3 -c '\nimport meshio\nfor ext in (\".inp\", \".mesh\"):\n",
        "  m = meshio.read(\"", base, "\" + ext)\n", "  print(ext + \"points\", len(m.points))\n",
        "  print(ext + \"cells\", sum(len(c.data) for c in m.cells if c.type == \"", top, "\"))\n",
        "  print(ext + \"facets\", sum(len(c.data) for c in m.cells if c.type == \"", facet, "\"))\n",
        "  for k, v in m.cell_sets.items(): print(ext + k, sum(len(x) for x in v))\n",
        "  for k, v in m.point_sets.items(): print(ext + k, len(v))\n'"));
    ASSERT_EQ(meshio.code, 0) << meshio.output;
    const std::map<std::string, int64_t> got = Counts(meshio.output);
    const std::map<int32_t, int64_t> blocks = core::CountBlocks(f.mesh);
    int64_t facets = 0;
    for (const core::SideSet& s : f.sets.side_sets) facets += s.size();
    for (const char* ext : {".inp", ".mesh"}) {
      EXPECT_EQ(got.at(absl::StrCat(ext, "points")), f.mesh.nverts()) << ext;
      EXPECT_EQ(got.at(absl::StrCat(ext, "cells")), f.mesh.ncells()) << ext;
    }
    EXPECT_EQ(got.at(".meshfacets"), facets);  // MEDIT: side-set facets as Edges / Quadrilaterals
    EXPECT_EQ(got.at(".inpblock3"), blocks.at(3));
    EXPECT_EQ(got.at(".inpblock7"), blocks.at(7));
    EXPECT_EQ(got.at(".inporigin"), 1);
    EXPECT_EQ(got.at(".inpnodeset9"), f.sets.node_sets[1].size());
  }
}

}  // namespace
}  // namespace meshadapt::io
