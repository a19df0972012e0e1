// SPDX-License-Identifier: Apache-2.0
// CGNS through libcgns: round trips of quad and hex meshes with blocks, side sets, node sets and interface
// lines; content sniffing; and the refusals (mixed, second-order, structured, several zones).
#include "core/io/cgns.h"

#include <cgnslib.h>

#include <chrono>
#include <string>
#include <thread>
#include <vector>

#include "absl/strings/str_cat.h"
#include "core/adjacency.h"
#include "core/io/io_util.h"
#include "core/io/mesh_file.h"
#include "core/mesh_sets.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "tests/testing/gmsh_meshes.h"
#include "tests/testing/mesh_builders.h"
#include "tests/testing/status_matchers.h"

namespace meshadapt::io {
namespace {

using ::meshadapt::testing::StatusIs;
using ::testing::HasSubstr;

std::string Temp(const std::string& name) {
  return ::testing::TempDir() + "/" + ::testing::UnitTest::GetInstance()->current_test_info()->name() + "_" + name;
}

// A grid with two blocks (named), a side set on x = 0, a node set and, for quads, an interface line.
MeshFile Sample(bool hex) {
  MeshFile file;
  file.mesh = hex ? testing::HexGrid(4, 3, 2) : testing::QuadGrid(6, 4);
  const int nf = core::FacetsPerCell(file.mesh.cell_type);
  for (core::Id c = 0; c < file.mesh.ncells(); ++c) {
    file.mesh.cell_blocks[c] = file.mesh.coords[3 * file.mesh.cell(c)[0]] < 2 - 1e-9 ? 7 : 9;
  }
  file.sets.block_names = {{7, "left"}, {9, "right"}};
  core::SideSet side;
  side.id = 3;
  side.name = "inlet";
  core::NodeSet nodes;
  nodes.id = 5;
  nodes.name = "corner";
  nodes.nodes = {0};
  const std::vector<core::Id> adj = core::BuildFacetAdjacency(file.mesh).value();
  for (core::Id c = 0; c < file.mesh.ncells(); ++c) {
    for (int lf = 0; lf < nf; ++lf) {
      if (adj[c * nf + lf] != core::kNone) continue;
      core::Id fv[4];
      core::FacetVerts(file.mesh, c * nf + lf, fv);
      bool on = true;
      for (int j = 0; j < (hex ? 4 : 2); ++j) on &= file.mesh.coords[3 * fv[j]] < 1e-9;
      if (!on) continue;
      side.cells.push_back(c);
      side.local_facets.push_back(static_cast<int8_t>(lf));
    }
  }
  file.sets.side_sets = {side};
  file.sets.node_sets = {nodes};
  if (!hex) {
    // The interface x = 2 between the blocks, tagged 11.
    for (int j = 0; j < 4; ++j) {
      const core::Id v[2] = {j * 7 + 2, (j + 1) * 7 + 2};
      file.lower.Add(core::LowerCellType::kLine, v, 11);
    }
    file.physical_names[{1, 11}] = "interface";
  }
  return file;
}

TEST(CgnsTest, RoundTripKeepsMeshBlocksAndSets) {
  for (const bool hex : {false, true}) {
    SCOPED_TRACE(hex ? "hex" : "quad");
    const MeshFile file = Sample(hex);
    const std::string path = Temp(hex ? "hex.cgns" : "quad.cgns");
    int64_t dropped = -1;
    ASSERT_OK(WriteCgns(path, file, &dropped));
    EXPECT_EQ(dropped, 0);
    EXPECT_TRUE(IsCgnsFile(path));
    absl::StatusOr<MeshFile> back = ReadMeshFile(path);
    ASSERT_OK(back.status());
    EXPECT_EQ(back->mesh.cell_type, file.mesh.cell_type);
    EXPECT_EQ(back->mesh.coords, file.mesh.coords);
    // Cells come block by block; here blocks are contiguous in x, so compare per block.
    EXPECT_EQ(core::CountBlocks(back->mesh), core::CountBlocks(file.mesh));
    core::LowerDimCells rest, rest_back;
    const core::MeshSets sets = CollectSets(file, &rest);
    const core::MeshSets sets_back = CollectSets(*back, &rest_back);
    EXPECT_EQ(sets_back.block_names, sets.block_names);
    ASSERT_EQ(sets_back.side_sets.size(), 1u);
    EXPECT_EQ(sets_back.side_sets[0].id, 3);
    EXPECT_EQ(sets_back.side_sets[0].name, "inlet");
    EXPECT_EQ(sets_back.side_sets[0].size(), sets.side_sets[0].size());
    EXPECT_EQ(sets_back.node_sets, sets.node_sets);
    EXPECT_EQ(rest_back.ncells(), rest.ncells());
    EXPECT_EQ(rest_back.tags, rest.tags);
    // Twice: byte-identical files are not promised by HDF5, but the content is.
    ASSERT_OK(WriteCgns(path + "2.cgns", *back));
    absl::StatusOr<MeshFile> again = ReadMeshFile(path + "2.cgns");
    ASSERT_OK(again.status());
    EXPECT_EQ(again->mesh, back->mesh);
    EXPECT_EQ(again->lower, back->lower);
  }
}

TEST(CgnsTest, GmshMeshThroughCgnsKeepsEveryLowerCell) {
  // The bundled plate example (two blocks, a boundary group and 24 interface lines).
  absl::StatusOr<MeshFile> msh = ReadMeshFile(MESHADAPT_EXAMPLES "/plate_with_hole.msh");
  ASSERT_OK(msh.status());
  const std::string path = Temp("plate.cgns");
  std::vector<std::string> warnings;
  ASSERT_OK(WriteMeshFile(path, *msh, {}, &warnings));
  EXPECT_TRUE(warnings.empty());
  absl::StatusOr<MeshFile> back = ReadMeshFile(path);
  ASSERT_OK(back.status());
  EXPECT_EQ(back->mesh.ncells(), msh->mesh.ncells());
  core::LowerDimCells rest, rest_back;
  const core::MeshSets a = CollectSets(*msh, &rest), b = CollectSets(*back, &rest_back);
  EXPECT_EQ(b.block_names, a.block_names);
  ASSERT_EQ(b.side_sets.size(), a.side_sets.size());
  for (size_t i = 0; i < a.side_sets.size(); ++i) EXPECT_EQ(b.side_sets[i].size(), a.side_sets[i].size());
  EXPECT_EQ(rest_back.ncells(), rest.ncells());
}

TEST(CgnsTest, SameMeshSameBytes) {
  // HDF5 stamps object headers with times in seconds and libcgns leaves stray bytes in its strings; the
  // writer clears both, so writes a second apart are identical.
  const MeshFile file = Sample(true);
  absl::StatusOr<std::string> a = FormatMeshFile(file, FileFormat::kCgns, {});
  ASSERT_OK(a.status());
  std::this_thread::sleep_for(std::chrono::milliseconds(1100));
  absl::StatusOr<std::string> b = FormatMeshFile(file, FileFormat::kCgns, {});
  ASSERT_OK(b.status());
  EXPECT_TRUE(*a == *b);
  absl::StatusOr<MeshFile> back = ParseMeshFile(*a, "a.cgns");
  ASSERT_OK(back.status());
  EXPECT_EQ(back->mesh.coords, file.mesh.coords);
  EXPECT_EQ(core::CountBlocks(back->mesh), core::CountBlocks(file.mesh));
}

TEST(CgnsTest, ExtensionAndContent) {
  EXPECT_EQ(FormatFromPath("a/B.CGNS").value(), FileFormat::kCgns);
  const std::string path = Temp("misnamed.exo.bin");
  ASSERT_OK(WriteCgns(path, Sample(false)));
  absl::StatusOr<MeshFile> back = ReadMeshFile(path);  // HDF5 content with a CGNS tree: not Exodus
  ASSERT_OK(back.status());
  EXPECT_EQ(back->mesh.ncells(), 24);
  absl::StatusOr<std::string> bytes = FormatMeshFile(Sample(false), FileFormat::kCgns, {});
  ASSERT_OK(bytes.status());
  absl::StatusOr<MeshFile> parsed = ParseMeshFile(*bytes, "bytes.cgns");
  ASSERT_OK(parsed.status());
  EXPECT_EQ(parsed->mesh.ncells(), 24);
}

// Writes a one-zone file with one section of `type` (and 2D cells) by hand.
std::string HandMade(const std::string& name, CGNS_ENUMT(ElementType_t) type, int npe, int zones = 1,
                     bool structured = false) {
  const std::string path = Temp(name);
  int fn = 0, B = 0, Z = 0, S = 0, C = 0;
  EXPECT_EQ(cg_open(path.c_str(), CG_MODE_WRITE, &fn), CG_OK);
  EXPECT_EQ(cg_base_write(fn, "Base", 2, 3, &B), CG_OK);
  for (int z = 0; z < zones; ++z) {
    cgsize_t size[9] = {9, 1, 0, 0, 0, 0, 0, 0, 0};
    if (structured) {
      cgsize_t s[6] = {3, 3, 2, 2, 0, 0};
      EXPECT_EQ(cg_zone_write(fn, B, absl::StrCat("Z", z).c_str(), s, CGNS_ENUMV(Structured), &Z), CG_OK);
    } else {
      EXPECT_EQ(cg_zone_write(fn, B, absl::StrCat("Z", z).c_str(), size, CGNS_ENUMV(Unstructured), &Z), CG_OK);
    }
    std::vector<double> x = {0, 1, 2, 0, 1, 2, 0, 1, 2}, y = {0, 0, 0, 1, 1, 1, 2, 2, 2}, zz(9, 0.0);
    cg_coord_write(fn, B, Z, CGNS_ENUMV(RealDouble), "CoordinateX", x.data(), &C);
    cg_coord_write(fn, B, Z, CGNS_ENUMV(RealDouble), "CoordinateY", y.data(), &C);
    cg_coord_write(fn, B, Z, CGNS_ENUMV(RealDouble), "CoordinateZ", zz.data(), &C);
    if (structured) continue;
    std::vector<cgsize_t> conn = {1, 3, 9, 7, 2, 6, 8, 4, 5};
    conn.resize(npe);
    if (type == CGNS_ENUMV(MIXED)) {
      conn = {CGNS_ENUMV(QUAD_4), 1, 3, 9, 7};
      const cgsize_t offsets[2] = {0, 5};
      EXPECT_EQ(cg_poly_section_write(fn, B, Z, "fluid", type, 1, 1, 0, conn.data(), offsets, &S), CG_OK)
          << cg_get_error();
    } else {
      EXPECT_EQ(cg_section_write(fn, B, Z, "fluid", type, 1, 1, 0, conn.data(), &S), CG_OK) << cg_get_error();
    }
  }
  EXPECT_EQ(cg_close(fn), CG_OK);
  return path;
}

TEST(CgnsTest, RefusesWhatItDoesNotRead) {
  EXPECT_THAT(ReadMeshFile(HandMade("q9.cgns", CGNS_ENUMV(QUAD_9), 9)).status(),
              StatusIs(absl::StatusCode::kInvalidArgument, "section 'fluid' (elements 1-1) holds QUAD_9"));
  EXPECT_THAT(ReadMeshFile(HandMade("mixed.cgns", CGNS_ENUMV(MIXED), 5)).status(),
              StatusIs(absl::StatusCode::kInvalidArgument, "holds MIXED elements (mixed element types)"));
  EXPECT_THAT(ReadMeshFile(HandMade("tri.cgns", CGNS_ENUMV(TRI_3), 3)).status(),
              StatusIs(absl::StatusCode::kInvalidArgument, "holds TRI_3"));
  EXPECT_THAT(ReadMeshFile(HandMade("two.cgns", CGNS_ENUMV(QUAD_4), 4, 2)).status(),
              StatusIs(absl::StatusCode::kInvalidArgument, "2 zones; meshadapt reads one"));
  EXPECT_THAT(ReadMeshFile(HandMade("s.cgns", CGNS_ENUMV(QUAD_4), 4, 1, true)).status(),
              StatusIs(absl::StatusCode::kInvalidArgument, "is Structured"));
  absl::StatusOr<MeshFile> one = ReadMeshFile(HandMade("q4.cgns", CGNS_ENUMV(QUAD_4), 4));
  ASSERT_OK(one.status());
  EXPECT_EQ(one->mesh.ncells(), 1);
  EXPECT_EQ(one->sets.block_names.at(1), "fluid");
  // Garbage with a CGNS name and truncated CGNS bytes: errors, no crash.
  const std::string junk = Temp("junk.cgns");
  ASSERT_OK(WriteFileBytes(junk, "not a cgns file"));
  EXPECT_FALSE(ReadMeshFile(junk).ok());
  absl::StatusOr<std::string> bytes = FormatMeshFile(Sample(true), FileFormat::kCgns, {});
  ASSERT_OK(bytes.status());
  for (size_t cut : {size_t{8}, size_t{600}, bytes->size() / 2}) {
    EXPECT_FALSE(ParseMeshFile(bytes->substr(0, cut), "cut.cgns").ok()) << cut;
  }
}

}  // namespace
}  // namespace meshadapt::io
