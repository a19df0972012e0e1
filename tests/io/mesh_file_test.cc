// SPDX-License-Identifier: Apache-2.0
// Format dispatch, assembly of mesh vs lower-dimensional cells, and round trips of every format/encoding.
#include "core/io/mesh_file.h"

#include <filesystem>

#include "absl/strings/str_cat.h"
#include "core/io/assemble.h"
#include "core/validate.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "tests/testing/mesh_builders.h"
#include "tests/testing/status_matchers.h"

namespace meshadapt::io {
namespace {

using ::meshadapt::testing::StatusIs;
constexpr auto kInvalid = absl::StatusCode::kInvalidArgument;

TEST(MeshFileTest, FormatFromPath) {
  EXPECT_EQ(FormatFromPath("a/b.msh").value(), FileFormat::kGmsh);
  EXPECT_EQ(FormatFromPath("B.VTU").value(), FileFormat::kVtu);
  EXPECT_EQ(FormatFromPath("x.vtk").value(), FileFormat::kVtkLegacy);
  EXPECT_EQ(FormatFromPath("mesh.exo").value(), FileFormat::kExodus);
  EXPECT_EQ(FormatFromPath("mesh.e").value(), FileFormat::kExodus);
  EXPECT_THAT(FormatFromPath("mesh.stl"), StatusIs(kInvalid, "unknown file extension '.stl'"));
  EXPECT_THAT(FormatFromPath("noext"), StatusIs(kInvalid, "unknown file extension ''"));
}

TEST(MeshFileTest, SniffsContentAndRejectsOtherFiles) {
  EXPECT_THAT(ParseMeshFile("", "e.msh"), StatusIs(kInvalid, "e.msh: the file is empty"));
  EXPECT_THAT(ParseMeshFile("solid cube\nfacet normal 0 0 1\n", "c.stl"),
              StatusIs(kInvalid, "c.stl: byte offset 0: not a mesh file meshadapt reads"));
  EXPECT_THAT(ReadMeshFile("/nonexistent/dir/m.msh"), StatusIs(absl::StatusCode::kNotFound, "cannot open"));
}

TEST(AssembleTest, HighestDimensionIsTheMeshTheRestGoesAside) {
  FileCells cells;
  // A quad, two boundary lines and a point, out of order.
  cells.kinds = {ElementKind::kLine, ElementKind::kQuad, ElementKind::kVertex, ElementKind::kLine};
  cells.verts = {0, 1, 0, 1, 2, 3, 2, 1, 2};
  cells.tags = {10, 1, 30, 10};
  cells.ids = {1, 2, 3, 4};
  std::vector<double> coords = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0};
  ASSERT_OK_AND_ASSIGN(MeshFile file, AssembleMeshFile("t", coords, cells));
  EXPECT_EQ(file.mesh.cell_type, core::CellType::kQuad4);
  EXPECT_EQ(file.mesh.cell2verts, std::vector<core::Id>({0, 1, 2, 3}));
  EXPECT_EQ(file.mesh.cell_blocks, std::vector<int32_t>({1}));
  EXPECT_EQ(file.lower.types,
            std::vector<core::LowerCellType>(
                {core::LowerCellType::kLine, core::LowerCellType::kVertex, core::LowerCellType::kLine}));
  EXPECT_EQ(file.lower.offsets, std::vector<core::Id>({0, 2, 3, 5}));
  EXPECT_EQ(file.lower.verts, std::vector<core::Id>({0, 1, 2, 1, 2}));
  EXPECT_EQ(file.lower.tags, std::vector<int32_t>({10, 30, 10}));
}

TEST(AssembleTest, Errors) {
  FileCells cells;
  cells.kinds = {ElementKind::kQuad, ElementKind::kTriangle};
  cells.verts = {0, 1, 2, 3, 0, 1, 2};
  cells.tags = {1, 1};
  cells.ids = {7, 8};
  std::vector<double> coords(12, 0.0);
  EXPECT_THAT(AssembleMeshFile("m.vtk", coords, cells),
              StatusIs(kInvalid, "m.vtk: cell 8 is a triangle, but meshadapt handles all-quadrilateral meshes only"));
  cells.kinds = {ElementKind::kHex};
  cells.verts = {0, 1, 2, 3, 4, 5, 6, 7};
  cells.tags = {1};
  cells.ids = {9};
  EXPECT_THAT(AssembleMeshFile("m.vtk", coords, cells),
              StatusIs(kInvalid, "cell 9 references a node that does not exist"));
  cells.kinds = {ElementKind::kLine};
  cells.verts = {0, 1};
  EXPECT_THAT(AssembleMeshFile("m.vtk", coords, cells), StatusIs(kInvalid, "only points and lines"));
  EXPECT_THAT(AssembleMeshFile("m.vtk", coords, FileCells{}), StatusIs(kInvalid, "no cells"));
  cells.kinds = {ElementKind::kHex, ElementKind::kTet};
  cells.verts = {0, 1, 2, 3, 0, 1, 2, 3, 0, 1, 2, 3};
  cells.tags = {1, 1};
  cells.ids = {1, 2};
  EXPECT_THAT(AssembleMeshFile("m.vtk", std::vector<double>(24, 0.0), cells),
              StatusIs(kInvalid, "cell 2 is a tetrahedron, but meshadapt handles all-hexahedral meshes only"));
}

MeshFile SampleFile(bool hex) {
  MeshFile file;
  file.mesh = hex ? testing::Permute(testing::Perturb(testing::HexGrid(3, 2, 2), 0.2, 3), 4)
                  : testing::Permute(testing::Perturb(testing::QuadGrid(4, 3), 0.2, 5), 6);
  testing::SplitBlocks(&file.mesh, 1.5, 2, 5);
  if (hex) {
    file.lower.Add(core::LowerCellType::kQuad, file.mesh.cell(0), 11);
    file.lower.Add(core::LowerCellType::kTriangle, file.mesh.cell(1), 12);
  }
  file.lower.Add(core::LowerCellType::kLine, file.mesh.cell(2), 13);
  file.lower.Add(core::LowerCellType::kVertex, file.mesh.cell(0) + 1, 0);
  return file;
}

struct Encoded {
  FileFormat format;
  WriteOptions options;
  const char* name;
};

std::vector<Encoded> AllEncodings() {
  return {
      {FileFormat::kGmsh, {.encoding = Encoding::kAscii, .gmsh_version = "4.1"}, "msh41_ascii"},
      {FileFormat::kGmsh, {.encoding = Encoding::kBinary, .gmsh_version = "4.1"}, "msh41_binary"},
      {FileFormat::kGmsh, {.encoding = Encoding::kAscii, .gmsh_version = "2.2"}, "msh22_ascii"},
      {FileFormat::kGmsh, {.encoding = Encoding::kBinary, .gmsh_version = "2.2"}, "msh22_binary"},
      {FileFormat::kVtkLegacy, {.encoding = Encoding::kAscii}, "vtk_ascii"},
      {FileFormat::kVtkLegacy, {.encoding = Encoding::kBinary}, "vtk_binary"},
      {FileFormat::kVtu, {.encoding = Encoding::kAscii}, "vtu_ascii"},
      {FileFormat::kVtu, {.encoding = Encoding::kBase64}, "vtu_base64"},
      {FileFormat::kVtu, {.encoding = Encoding::kBinary}, "vtu_appended"},
      {FileFormat::kVtu, {.encoding = Encoding::kBase64, .vtu_compress = true}, "vtu_base64_zlib"},
      {FileFormat::kVtu, {.encoding = Encoding::kBinary, .vtu_compress = true}, "vtu_appended_zlib"},
  };
}

// Writes `file` as `e`, reads it back into `back`: the mesh and the lower cells must be equal.
void RoundTrip(const MeshFile& file, const Encoded& e, std::string* bytes, MeshFile* back) {
  ASSERT_OK_AND_ASSIGN(*bytes, FormatMeshFile(file, e.format, e.options));
  ASSERT_OK_AND_ASSIGN(*back, ParseMeshFile(*bytes, e.name));
  EXPECT_EQ(back->mesh, file.mesh);
  EXPECT_EQ(back->lower, file.lower);
}

TEST(MeshFileTest, EveryFormatAndEncodingRoundTripsBitForBit) {
  for (bool hex : {false, true}) {
    const MeshFile file = SampleFile(hex);
    for (const Encoded& e : AllEncodings()) {
      SCOPED_TRACE(std::string(e.name) + (hex ? " hex" : " quad"));
      std::string bytes;
      MeshFile back;
      ASSERT_NO_FATAL_FAILURE(RoundTrip(file, e, &bytes, &back));
      // Deterministic: the same input gives the same bytes.
      ASSERT_OK_AND_ASSIGN(std::string again, FormatMeshFile(back, e.format, e.options));
      EXPECT_EQ(again, bytes);
    }
  }
}

// The named data arrays (MeshFile::cell_data / point_data) are written by every writer and read back equal
// (the readers keep ReadOptions::data_arrays; Gmsh data is read from ASCII files only). Exodus: exodus_test.cc.
TEST(MeshFileTest, EveryFormatWritesTheDataArrays) {
  std::vector<Encoded> encodings;
  for (const Encoded& e : AllEncodings()) {
    if (e.format != FileFormat::kGmsh || e.options.encoding == Encoding::kAscii) encodings.push_back(e);
  }
  for (bool hex : {false, true}) {
    MeshFile file = SampleFile(hex);
    std::vector<double> quality(file.mesh.ncells()), coarsened(file.mesh.ncells()), size(file.mesh.nverts());
    for (core::Id c = 0; c < file.mesh.ncells(); ++c) {
      quality[c] = 1.0 / (c + 3);  // not exact in decimal: the shortest round-trip form must be written
      coarsened[c] = c % 2;
    }
    for (core::Id v = 0; v < file.mesh.nverts(); ++v) size[v] = 0.1 * v + 1e-17;
    file.cell_data = {{"scaled_jacobian", quality}, {"coarsened", coarsened}};
    file.point_data = {{"target_size", size}};
    file.input_cell.assign(file.mesh.ncells(), 0);  // next to the provenance arrays
    file.input_node.assign(file.mesh.nverts(), 0);
    for (const Encoded& e : encodings) {
      SCOPED_TRACE(std::string(e.name) + (hex ? " hex" : " quad"));
      std::string bytes;
      MeshFile back;
      ASSERT_NO_FATAL_FAILURE(RoundTrip(file, e, &bytes, &back));
      EXPECT_EQ(back.cell_data, file.cell_data) << ::testing::PrintToString(back.warnings);
      EXPECT_EQ(back.point_data, file.point_data);
    }
  }
  // A wrong size or a name some format cannot carry is refused, naming the array.
  MeshFile file = SampleFile(false);
  file.cell_data["scaled_jacobian"] = {1.0};
  EXPECT_THAT(FormatMeshFile(file, FileFormat::kVtu, {}),
              StatusIs(kInvalid, "cell data array scaled_jacobian has 1 values for 12 cells of 1 component"));
  file.cell_data = {{"two words", std::vector<double>(file.mesh.ncells())}};
  EXPECT_THAT(FormatMeshFile(file, FileFormat::kVtkLegacy, {}), StatusIs(kInvalid, "'two words'"));
  file.cell_data.clear();
  file.point_data = {{"block_id", std::vector<double>(file.mesh.nverts())}};
  EXPECT_THAT(FormatMeshFile(file, FileFormat::kGmsh, {}), StatusIs(kInvalid, "'block_id'"));
}

// Arrays of several components (a 2D vector, a 3-vector, a 3 x 3 tensor) are written with their components
// by the VTK, VTU and Gmsh writers and read back equal with ReadOptions::vector_arrays; without it, one kept
// only as "every array" is skipped, one asked for by name refuses the file. Gmsh keeps every time step.
TEST(MeshFileTest, VectorArraysAndTimeStepsRoundTrip) {
  std::vector<Encoded> encodings;
  for (const Encoded& e : AllEncodings()) {
    if (e.format != FileFormat::kGmsh || e.options.encoding == Encoding::kAscii) encodings.push_back(e);
  }
  MeshFile file = SampleFile(true);
  const size_t nv = file.mesh.nverts(), nc = file.mesh.ncells();
  std::vector<double> u(3 * nv), w(2 * nv), s(9 * nc), t(nc);
  for (size_t i = 0; i < u.size(); ++i) u[i] = 1.0 / (i + 7);
  for (size_t i = 0; i < w.size(); ++i) w[i] = -0.5 * i;
  for (size_t i = 0; i < s.size(); ++i) s[i] = 1e-3 * i + 1.0 / 3;
  for (size_t i = 0; i < t.size(); ++i) t[i] = static_cast<double>(i);
  file.point_data = {{"u", u}, {"w", w}};
  file.cell_data = {{"stress", s}, {"T", t}};
  file.point_components = {{"u", 3}, {"w", 2}};
  file.cell_components = {{"stress", 9}};
  ReadOptions vectors;
  vectors.all_data_arrays = true;
  vectors.vector_arrays = true;
  for (const Encoded& e : encodings) {
    SCOPED_TRACE(e.name);
    ASSERT_OK_AND_ASSIGN(const std::string bytes, FormatMeshFile(file, e.format, e.options));
    ASSERT_OK_AND_ASSIGN(const MeshFile back, ParseMeshFile(bytes, e.name, vectors));
    EXPECT_EQ(back.point_data, file.point_data);
    EXPECT_EQ(back.cell_data, file.cell_data);
    EXPECT_EQ(back.point_components, file.point_components);
    EXPECT_EQ(back.cell_components, file.cell_components);
    ReadOptions scalars;
    scalars.all_data_arrays = true;
    ASSERT_OK_AND_ASSIGN(const MeshFile only, ParseMeshFile(bytes, e.name, scalars));
    EXPECT_EQ(only.point_data.size(), 0u);
    EXPECT_EQ(only.cell_data.size(), 1u);  // T
    ReadOptions named;
    named.data_arrays = {"u"};
    EXPECT_THAT(ParseMeshFile(bytes, e.name, named), StatusIs(kInvalid, "u"));
  }
  // A wrong tuple size is refused naming the array and its components.
  MeshFile bad = file;
  bad.point_data["u"].pop_back();
  EXPECT_THAT(FormatMeshFile(bad, FileFormat::kVtu, {}), StatusIs(kInvalid, "point data array u has"));
  bad = file;
  bad.point_components["u"] = 10;
  EXPECT_THAT(FormatMeshFile(bad, FileFormat::kVtu, {}), StatusIs(kInvalid, "10 components"));
  // Two time steps through Gmsh (ASCII and binary 4.1, 2.2): each step's arrays at its time.
  file.time_steps.resize(2);
  for (int k = 0; k < 2; ++k) {
    file.time_steps[k].time = 0.25 * (k + 1);
    std::vector<double> uk = u, tk = t;
    for (double& x : uk) x += k;
    for (double& x : tk) x *= k + 1;
    file.time_steps[k].point_data["u"] = uk;
    file.time_steps[k].cell_data["T"] = tk;
  }
  file.point_data["u"] = file.time_steps[1].point_data["u"];
  file.cell_data["T"] = file.time_steps[1].cell_data["T"];
  vectors.all_time_steps = true;
  for (const Encoded& e : AllEncodings()) {
    if (e.format != FileFormat::kGmsh || e.options.encoding != Encoding::kAscii) continue;
    SCOPED_TRACE(e.name);
    ASSERT_OK_AND_ASSIGN(const std::string bytes, FormatMeshFile(file, e.format, e.options));
    ASSERT_OK_AND_ASSIGN(const MeshFile back, ParseMeshFile(bytes, e.name, vectors));
    ASSERT_EQ(back.time_steps.size(), 2u);
    for (int k = 0; k < 2; ++k) {
      EXPECT_EQ(back.time_steps[k].time, file.time_steps[k].time);
      EXPECT_EQ(back.time_steps[k].point_data.at("u"), file.time_steps[k].point_data.at("u"));
      EXPECT_EQ(back.time_steps[k].cell_data.at("T"), file.time_steps[k].cell_data.at("T"));
      EXPECT_EQ(back.time_steps[k].cell_data.at("stress"), s);  // the array a step lacks: the file's
    }
    EXPECT_EQ(back.point_data, file.point_data);  // the last step
    ReadOptions first = vectors;
    first.all_time_steps = false;
    first.time_step = 0;
    ASSERT_OK_AND_ASSIGN(const MeshFile one, ParseMeshFile(bytes, e.name, first));
    EXPECT_TRUE(one.time_steps.empty());
    EXPECT_EQ(one.point_data.at("u"), file.time_steps[0].point_data.at("u"));
  }
}

TEST(MeshFileTest, WriteAndReadThroughTheFileSystem) {
  const std::string path = (std::filesystem::temp_directory_path() / "meshadapt_mesh_file_test.vtu").string();
  const MeshFile file = SampleFile(true);
  ASSERT_OK(WriteMeshFile(path, file));
  ASSERT_OK_AND_ASSIGN(MeshFile back, ReadMeshFile(path));
  EXPECT_EQ(back.mesh, file.mesh);
  std::filesystem::remove(path);
  EXPECT_THAT(WriteMeshFile("/nonexistent/dir/x.msh", file), StatusIs(absl::StatusCode::kNotFound, "cannot open"));
  EXPECT_THAT(FormatMeshFile(file, FileFormat::kGmsh, {.encoding = Encoding::kBase64}), StatusIs(kInvalid, "base64"));
  EXPECT_THAT(FormatMeshFile(file, FileFormat::kGmsh, {.gmsh_version = "3.0"}), StatusIs(kInvalid, "3.0"));
}

// Files written by meshio (tests/data/vtk/make_meshio_files.py), in every VTK encoding it writes.
class MeshioFileTest : public ::testing::TestWithParam<const char*> {};

TEST_P(MeshioFileTest, Reads) {
  const std::string name = GetParam();
  ASSERT_OK_AND_ASSIGN(MeshFile f, ReadMeshFile(absl::StrCat(MESHADAPT_TEST_DATA, "/vtk/", name)));
  if (name.rfind("quad", 0) == 0) {
    EXPECT_EQ(f.mesh.cell_type, core::CellType::kQuad4);
    EXPECT_EQ(f.mesh.nverts(), 12);
    EXPECT_EQ(f.mesh.cell_blocks, (std::vector<int32_t>{1, 1, 2, 1, 2, 2}));
    EXPECT_EQ(f.lower.types, std::vector<core::LowerCellType>(3, core::LowerCellType::kLine));
    EXPECT_EQ(f.lower.tags, (std::vector<int32_t>{7, 7, 7}));
    EXPECT_EQ(f.mesh.coords[3 * 5], 0.5);
    EXPECT_EQ(f.mesh.coords[3 * 5 + 1], 0.25);
  } else {
    EXPECT_EQ(f.mesh.cell_type, core::CellType::kHex8);
    EXPECT_EQ(f.mesh.nverts(), 18);
    EXPECT_EQ(f.mesh.cell_blocks, (std::vector<int32_t>{3, 4, 3, 4}));
    EXPECT_EQ(f.lower.types, std::vector<core::LowerCellType>(4, core::LowerCellType::kQuad));
    EXPECT_EQ(f.lower.tags, (std::vector<int32_t>{9, 9, 9, 9}));
  }
  core::ValidationReport report;
  EXPECT_OK(core::Validate(&f.mesh, &report));
  EXPECT_FALSE(report.reoriented);
}

INSTANTIATE_TEST_SUITE_P(Meshio, MeshioFileTest,
                         ::testing::Values("quad_meshio_51_ascii.vtk", "quad_meshio_51_binary.vtk",
                                           "quad_meshio_42_ascii.vtk", "quad_meshio_42_binary.vtk",
                                           "hex_meshio_51_ascii.vtk", "hex_meshio_51_binary.vtk",
                                           "hex_meshio_42_ascii.vtk", "hex_meshio_42_binary.vtk",
                                           "quad_meshio_ascii.vtu", "quad_meshio_base64.vtu", "quad_meshio_zlib.vtu",
                                           "hex_meshio_ascii.vtu", "hex_meshio_base64.vtu", "hex_meshio_zlib.vtu"),
                         [](const ::testing::TestParamInfo<const char*>& info) {
                           std::string name = info.param;
                           for (char& c : name) {
                             if (c == '.') c = '_';
                           }
                           return name;
                         });

}  // namespace
}  // namespace meshadapt::io
