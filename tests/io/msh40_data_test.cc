// SPDX-License-Identifier: Apache-2.0
// Gmsh MSH 4.0 (ASCII from gmsh, binary by hand and from meshio), named data arrays for --size-field
// (VTU, VTK legacy, Gmsh ASCII and binary $NodeData / $ElementData, Exodus nodal / element variables at a
// time step), and Exodus keeping interface lines (msh -> exo -> msh).
#include <exodusII.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "core/io/exodus.h"
#include "core/io/gmsh.h"
#include "core/io/io_util.h"
#include "core/io/mesh_file.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "tests/testing/mesh_builders.h"
#include "tests/testing/status_matchers.h"

namespace meshadapt::io {
namespace {

using ::meshadapt::testing::StatusIs;
using ::testing::HasSubstr;

std::string Temp(const std::string& name) {
  return ::testing::TempDir() + "/" + ::testing::UnitTest::GetInstance()->current_test_info()->name() + "_" + name;
}

void Shell(const std::string& command) { ASSERT_EQ(std::system(command.c_str()), 0) << command; }

constexpr char kSquareGeo[] = R"(
Point(1)={0,0,0}; Point(2)={2,0,0}; Point(3)={2,1,0}; Point(4)={0,1,0};
Line(1)={1,2}; Line(2)={2,3}; Line(3)={3,4}; Line(4)={4,1};
Curve Loop(1)={1,2,3,4}; Plane Surface(1)={1};
Transfinite Surface{1}; Transfinite Curve{1,3}=9; Transfinite Curve{2,4}=5; Recombine Surface{1};
Physical Surface("plate",7)={1}; Physical Curve("left",3)={4}; Physical Point("corner",9)={1};
)";

TEST(Msh40Test, GmshAsciiReadsAsTheSameMeshAs41) {
  const std::string base = Temp("sq");
  {
    std::ofstream(base + ".geo") << kSquareGeo;
  }
  Shell(absl::StrCat("gmsh -2 '", base, ".geo' -format msh40 -o '", base, "40.msh' > /dev/null 2>&1"));
  Shell(absl::StrCat("gmsh -2 '", base, ".geo' -format msh41 -o '", base, "41.msh' > /dev/null 2>&1"));
  absl::StatusOr<MeshFile> a = ReadMeshFile(base + "40.msh");
  absl::StatusOr<MeshFile> b = ReadMeshFile(base + "41.msh");
  ASSERT_OK(a.status());
  ASSERT_OK(b.status());
  EXPECT_EQ(a->mesh.ncells(), 32);
  EXPECT_EQ(a->mesh, b->mesh);
  EXPECT_EQ(a->lower, b->lower);
  EXPECT_EQ(a->physical_names, b->physical_names);
  EXPECT_EQ(a->mesh.cell_blocks[0], 7);
  core::LowerDimCells rest;
  const core::MeshSets sets = CollectSets(*a, &rest);
  ASSERT_EQ(sets.side_sets.size(), 1u);
  EXPECT_EQ(sets.side_sets[0].name, "left");
  EXPECT_EQ(sets.side_sets[0].size(), 4);
  ASSERT_EQ(sets.node_sets.size(), 1u);
  EXPECT_EQ(sets.node_sets[0].id, 9);
  // Every prefix fails cleanly.
  const std::string bytes = ReadFileBytes(base + "40.msh").value();
  for (size_t cut = 0; cut + 1 < bytes.size(); cut += 7) {
    EXPECT_FALSE(ParseGmsh(bytes.substr(0, cut), "cut.msh").ok()) << cut;
  }
}

template <typename T>
void Put(std::string* s, T v) {
  s->append(reinterpret_cast<const char*>(&v), sizeof(T));
}

// A binary MSH 4.0 file of a 2 x 1 quad grid: one surface entity (physical 4), one curve entity (physical 6)
// holding the bottom lines; `swap_blocks` writes the element block of lines first.
std::string Binary40() {
  std::string s = "$MeshFormat\n4 1 8\n";
  Put<int32_t>(&s, 1);
  s += "\n$EndMeshFormat\n$Entities\n";
  for (uint64_t n : {0, 1, 1, 0}) Put<uint64_t>(&s, n);
  Put<int32_t>(&s, 2);  // curve 2
  for (int k = 0; k < 6; ++k) Put<double>(&s, 0);
  Put<uint64_t>(&s, 1);
  Put<int32_t>(&s, 6);
  Put<uint64_t>(&s, 0);
  Put<int32_t>(&s, 1);  // surface 1
  for (int k = 0; k < 6; ++k) Put<double>(&s, 0);
  Put<uint64_t>(&s, 1);
  Put<int32_t>(&s, 4);
  Put<uint64_t>(&s, 0);
  s += "\n$EndEntities\n$Nodes\n";
  Put<uint64_t>(&s, 1);
  Put<uint64_t>(&s, 6);
  Put<int32_t>(&s, 1);  // entity tag, dim, parametric
  Put<int32_t>(&s, 2);
  Put<int32_t>(&s, 0);
  Put<uint64_t>(&s, 6);
  for (int j = 0; j < 2; ++j) {
    for (int i = 0; i < 3; ++i) {
      Put<int32_t>(&s, 10 + 3 * j + i);
      Put<double>(&s, i);
      Put<double>(&s, j);
      Put<double>(&s, 0);
    }
  }
  s += "\n$EndNodes\n$Elements\n";
  Put<uint64_t>(&s, 2);
  Put<uint64_t>(&s, 4);
  Put<int32_t>(&s, 1);
  Put<int32_t>(&s, 2);
  Put<int32_t>(&s, 3);  // quads
  Put<uint64_t>(&s, 2);
  for (int32_t v : {1, 10, 11, 14, 13, 2, 11, 12, 15, 14}) Put<int32_t>(&s, v);
  Put<int32_t>(&s, 2);
  Put<int32_t>(&s, 1);
  Put<int32_t>(&s, 1);  // lines
  Put<uint64_t>(&s, 2);
  for (int32_t v : {3, 10, 11, 4, 11, 12}) Put<int32_t>(&s, v);
  s += "\n$EndElements\n";
  return s;
}

TEST(Msh40Test, BinaryByHand) {
  const std::string bytes = Binary40();
  absl::StatusOr<MeshFile> file = ParseGmsh(bytes, "b40.msh");
  ASSERT_OK(file.status());
  EXPECT_EQ(file->mesh.ncells(), 2);
  EXPECT_EQ(file->mesh.nverts(), 6);
  EXPECT_EQ(file->mesh.cell2verts, (std::vector<core::Id>{0, 1, 4, 3, 1, 2, 5, 4}));
  EXPECT_EQ(file->mesh.cell_blocks, (std::vector<int32_t>{4, 4}));
  ASSERT_EQ(file->lower.ncells(), 2);
  EXPECT_EQ(file->lower.tags, (std::vector<int32_t>{6, 6}));
  EXPECT_DOUBLE_EQ(file->mesh.coords[3 * 5], 2.0);
  for (size_t cut = 0; cut + 1 < bytes.size(); ++cut) {
    EXPECT_FALSE(ParseGmsh(bytes.substr(0, cut), "cut.msh").ok()) << cut;
  }
  // An undefined node tag is named.
  std::string bad = bytes;
  const size_t at = bad.rfind("$Elements");
  int32_t v = 99;
  std::memcpy(&bad[at + 10 + 16 + 20 + 8], &v, 4);
  EXPECT_THAT(ParseGmsh(bad, "bad.msh").status(), StatusIs(absl::StatusCode::kInvalidArgument, "node tag 99"));
}

TEST(Msh40Test, BinaryFromMeshio) {
  const std::string base = Temp("m");
  {
    std::ofstream(base + ".geo") << kSquareGeo;
  }
  Shell(absl::StrCat("gmsh -2 '", base, ".geo' -format msh41 -o '", base, "41.msh' > /dev/null 2>&1"));
  // meshio's MSH 4.0 writer (no format name of its own in meshio 5: the module), mesh only.
  Shell(absl::StrCat("/usr/bin/python3 -c \"import meshio; from meshio.gmsh import _gmsh40; m = meshio.read('", base,
                     "41.msh'); m.point_data = {}; m.cell_data = {}; m.field_data = {}; _gmsh40.write('", base,
                     "40b.msh', m, binary=True)\""));
  const std::string bytes = ReadFileBytes(base + "40b.msh").value();
  ASSERT_NE(bytes.find("4.0 1 8"), std::string::npos);
  absl::StatusOr<MeshFile> a = ReadMeshFile(base + "40b.msh");
  absl::StatusOr<MeshFile> b = ReadMeshFile(base + "41.msh");
  ASSERT_OK(a.status());
  ASSERT_OK(b.status());
  EXPECT_EQ(a->mesh.coords, b->mesh.coords);
  EXPECT_EQ(a->mesh.cell2verts, b->mesh.cell2verts);
  EXPECT_EQ(a->lower.ncells(), b->lower.ncells());
}

// --- named data arrays ---

MeshFile Grid() {
  MeshFile file;
  file.mesh = testing::QuadGrid(3, 2);
  return file;
}

std::string NodeData(const std::string& name, int step, const std::vector<double>& values, bool binary) {
  std::string s = absl::StrCat("$NodeData\n1\n\"", name, "\"\n1\n0.0\n3\n", step, "\n1\n", values.size(), "\n");
  for (size_t i = 0; i < values.size(); ++i) {
    if (binary) {
      Put<int32_t>(&s, static_cast<int32_t>(i + 1));
      Put<double>(&s, values[i]);
    } else {
      absl::StrAppend(&s, i + 1, " ", values[i], "\n");
    }
  }
  return s + (binary ? "\n" : "") + "$EndNodeData\n";
}

TEST(DataArrayTest, GmshNamedArraysAsciiAndBinaryAtATimeStep) {
  for (const bool binary : {false, true}) {
    SCOPED_TRACE(binary ? "binary" : "ascii");
    const MeshFile grid = Grid();
    WriteOptions w;
    w.encoding = binary ? Encoding::kBinary : Encoding::kAscii;
    w.gmsh_version = "4.1";
    std::string bytes = FormatMeshFile(grid, FileFormat::kGmsh, w).value();
    std::vector<double> v0(12), v1(12);
    for (int i = 0; i < 12; ++i) {
      v0[i] = 0.5 + i;
      v1[i] = 2.0 * i + 1;
    }
    bytes += NodeData("error", 0, v0, binary) + NodeData("error", 1, v1, binary) + NodeData("other", 0, v0, binary);
    ReadOptions read;
    read.data_arrays = {"error"};
    absl::StatusOr<MeshFile> last = ParseGmsh(bytes, "d.msh", read);
    ASSERT_OK(last.status());
    EXPECT_EQ(last->point_data.at("error"), v1);
    EXPECT_EQ(last->point_data.count("other"), 0u);
    read.time_step = 0;
    absl::StatusOr<MeshFile> first = ParseGmsh(bytes, "d.msh", read);
    ASSERT_OK(first.status());
    EXPECT_EQ(first->point_data.at("error"), v0);
    EXPECT_THAT(first->point_array_names, ::testing::ElementsAre("error", "other"));
    bool on_points = false;
    EXPECT_THAT(FindDataArray(*first, "target_size", &on_points).status(),
                StatusIs(absl::StatusCode::kInvalidArgument,
                         "no point or cell array target_size (point arrays: error, other; cell arrays: none)"));
  }
}

TEST(DataArrayTest, VtuAndVtkKeepTheRequestedName) {
  MeshFile grid = Grid();
  // Written through the VTK writers' provenance arrays (input_node / input_cell are point / cell data).
  grid.input_node.resize(12);
  grid.input_cell.resize(6);
  for (int i = 0; i < 12; ++i) grid.input_node[i] = 100 + i;
  for (int i = 0; i < 6; ++i) grid.input_cell[i] = 50 + i;
  for (const FileFormat format : {FileFormat::kVtu, FileFormat::kVtkLegacy}) {
    SCOPED_TRACE(FileFormatName(format));
    const std::string bytes = FormatMeshFile(grid, format, {}).value();
    ReadOptions read;
    read.data_arrays = {"input_node", "input_cell"};
    absl::StatusOr<MeshFile> file = ParseMeshFile(bytes, "d", read);
    ASSERT_OK(file.status());
    bool on_points = false;
    absl::StatusOr<const std::vector<double>*> node = FindDataArray(*file, "input_node", &on_points);
    ASSERT_OK(node.status());
    EXPECT_TRUE(on_points);
    EXPECT_EQ((**node)[11], 111);
    absl::StatusOr<const std::vector<double>*> cell = FindDataArray(*file, "input_cell", &on_points);
    ASSERT_OK(cell.status());
    EXPECT_FALSE(on_points);
    EXPECT_EQ((**cell)[5], 55);
    // Not asked for: not kept, but listed.
    absl::StatusOr<MeshFile> plain = ParseMeshFile(bytes, "d");
    ASSERT_OK(plain.status());
    EXPECT_TRUE(plain->point_data.empty());
    EXPECT_THAT(FindDataArray(*plain, "size", &on_points).status(),
                StatusIs(absl::StatusCode::kInvalidArgument, "input_node"));
  }
}

// An Exodus file of `grid` with nodal variable `h` and element variable `e` at two time steps.
std::string ExodusWithVariables(const MeshFile& grid) {
  const std::string path = Temp("vars.exo");
  EXPECT_OK(WriteExodus(path, grid));
  int cpu = 8, io = 8;
  float version = 0;
  const int exo = ex_open(path.c_str(), EX_WRITE, &cpu, &io, &version);
  EXPECT_GE(exo, 0);
  char h[] = "h", e[] = "e";
  char* nodal[] = {h};
  char* elem[] = {e};
  EXPECT_GE(ex_put_variable_param(exo, EX_NODAL, 1), 0);
  EXPECT_GE(ex_put_variable_names(exo, EX_NODAL, 1, nodal), 0);
  EXPECT_GE(ex_put_variable_param(exo, EX_ELEM_BLOCK, 1), 0);
  EXPECT_GE(ex_put_variable_names(exo, EX_ELEM_BLOCK, 1, elem), 0);
  for (int step = 1; step <= 2; ++step) {
    const double t = step;
    EXPECT_GE(ex_put_time(exo, step, &t), 0);
    std::vector<double> hv(grid.mesh.nverts()), ev(grid.mesh.ncells());
    for (size_t i = 0; i < hv.size(); ++i) hv[i] = step * 10.0 + static_cast<double>(i);
    for (size_t i = 0; i < ev.size(); ++i) ev[i] = step * 100.0 + static_cast<double>(i);
    EXPECT_GE(ex_put_var(exo, step, EX_NODAL, 1, 1, grid.mesh.nverts(), hv.data()), 0);
    EXPECT_GE(ex_put_var(exo, step, EX_ELEM_BLOCK, 1, 1, grid.mesh.ncells(), ev.data()), 0);
  }
  ex_close(exo);
  return path;
}

TEST(DataArrayTest, ExodusVariablesAtTheLastOrAGivenTimeStep) {
  const MeshFile grid = Grid();
  const std::string path = ExodusWithVariables(grid);
  ReadOptions read;
  read.data_arrays = {"h", "e"};
  absl::StatusOr<MeshFile> last = ReadMeshFile(path, read);
  ASSERT_OK(last.status());
  EXPECT_EQ(last->point_data.at("h")[3], 23);
  EXPECT_EQ(last->cell_data.at("e")[5], 205);
  read.time_step = 1;
  absl::StatusOr<MeshFile> first = ReadMeshFile(path, read);
  ASSERT_OK(first.status());
  EXPECT_EQ(first->point_data.at("h")[3], 13);
  EXPECT_EQ(first->cell_data.at("e")[5], 105);
  read.time_step = 3;
  EXPECT_THAT(ReadMeshFile(path, read).status(),
              StatusIs(absl::StatusCode::kInvalidArgument, "time step 3 does not exist; the file has time steps 1..2"));
  absl::StatusOr<MeshFile> plain = ReadMeshFile(path);
  ASSERT_OK(plain.status());
  bool on_points = false;
  EXPECT_THAT(FindDataArray(*plain, "target_size", &on_points).status(),
              StatusIs(absl::StatusCode::kInvalidArgument, "(point arrays: h; cell arrays: e)"));
}

// --- Exodus keeps interface lines ---

TEST(ExodusInterfaceTest, PlateExampleKeepsAll328LowerCells) {
  absl::StatusOr<MeshFile> msh = ReadMeshFile(MESHADAPT_EXAMPLES "/plate_with_hole.msh");
  ASSERT_OK(msh.status());
  ASSERT_EQ(msh->lower.ncells(), 328);
  const std::string exo = Temp("plate.exo");
  std::vector<std::string> warnings;
  ASSERT_OK(WriteMeshFile(exo, *msh, {}, &warnings));
  EXPECT_TRUE(warnings.empty());
  absl::StatusOr<MeshFile> back = ReadMeshFile(exo);
  ASSERT_OK(back.status());
  EXPECT_EQ(back->lower.ncells(), 24);  // the interface lines; the boundary ones are the side set
  const std::string msh2 = Temp("plate.msh");
  ASSERT_OK(WriteMeshFile(msh2, *back));
  absl::StatusOr<MeshFile> again = ReadMeshFile(msh2);
  ASSERT_OK(again.status());
  EXPECT_EQ(again->lower.ncells(), 328);
  EXPECT_EQ(again->mesh, msh->mesh);
  core::LowerDimCells rest_a, rest_b;
  const core::MeshSets a = CollectSets(*msh, &rest_a), b = CollectSets(*again, &rest_b);
  EXPECT_EQ(a, b);
  EXPECT_EQ(rest_a.ncells(), 24);
  EXPECT_EQ(rest_b.ncells(), 24);
  // A line of tag 0 has no Exodus form: counted, not silently lost.
  MeshFile untagged = *msh;
  const core::Id v[2] = {0, 1};
  untagged.lower.Add(core::LowerCellType::kLine, v, 0);
  warnings.clear();
  ASSERT_OK(WriteMeshFile(exo, untagged, {}, &warnings));
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_THAT(warnings[0], HasSubstr(": 1 lower-dimensional cells not written"));
}

}  // namespace
}  // namespace meshadapt::io
