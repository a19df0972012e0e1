// SPDX-License-Identifier: Apache-2.0
// Exodus II reader and writer, and sets through Gmsh and VTU files.
#include "core/io/exodus.h"

#include <exodusII.h>

#include <cmath>
#include <cstdio>

#include "core/io/io_util.h"
#include "core/io/mesh_file.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "tests/testing/mesh_builders.h"
#include "tests/testing/set_checks.h"
#include "tests/testing/status_matchers.h"

namespace meshadapt::io {
namespace {

using core::Id;
using P = std::array<double, 3>;
using ::meshadapt::testing::NodeSetWhere;
using ::meshadapt::testing::SideSetWhere;
using ::meshadapt::testing::StatusIs;

bool Near(double a, double b) { return std::abs(a - b) < 1e-9; }

std::string TempFile(const std::string& name) {
  return ::testing::TempDir() + "/" + ::testing::UnitTest::GetInstance()->current_test_info()->name() + "_" + name;
}

// Two blocks (interleaved in cell order, so writing groups them), three side sets, two node sets.
MeshFile Fixture(bool hex) {
  MeshFile f;
  f.mesh = hex ? testing::HexGrid(6, 5, 4, 0.5) : testing::QuadGrid(8, 6, 0.25);
  const double split = hex ? 1.5 : 1.0;
  testing::SplitBlocks(&f.mesh, split, 3, 7);
  f.sets.block_names = {{3, "left block"}, {7, "right"}};
  const int up = hex ? 2 : 1;
  const double top = hex ? 2.0 : 1.5;
  f.sets.side_sets.push_back(SideSetWhere(f.mesh, 1, "bottom", [up](const P& c) { return Near(c[up], 0); }));
  f.sets.side_sets.push_back(SideSetWhere(f.mesh, 2, "top", [up, top](const P& c) { return Near(c[up], top); }));
  f.sets.side_sets.push_back(SideSetWhere(f.mesh, 5, "", [](const P& c) { return Near(c[0], 0); }));
  f.sets.node_sets.push_back(NodeSetWhere(f.mesh, 4, "origin", [](const P& x) { return Near(x[0] + x[1] + x[2], 0); }));
  f.sets.node_sets.push_back(NodeSetWhere(f.mesh, 9, "left_nodes", [](const P& x) { return Near(x[0], 0); }));
  return f;
}

// The facets of each side set as sorted node-coordinate keys: the same sets whatever the cell order.
std::vector<std::vector<std::vector<double>>> FacetGeometry(const MeshFile& f) {
  std::vector<std::vector<std::vector<double>>> out;
  core::PhysicalNames names;
  const core::LowerDimCells lower = core::LowerCellsFromSets(f.mesh, core::MeshSets{f.sets.side_sets, {}, {}}, &names);
  size_t at = 0;
  for (const core::SideSet& s : f.sets.side_sets) {
    std::vector<std::vector<double>> facets;
    for (Id k = 0; k < s.size(); ++k, ++at) {
      std::vector<std::array<double, 3>> pts;
      for (Id i = lower.offsets[at]; i < lower.offsets[at + 1]; ++i) {
        const double* x = &f.mesh.coords[3 * static_cast<int64_t>(lower.verts[i])];
        pts.push_back({x[0], x[1], x[2]});
      }
      std::sort(pts.begin(), pts.end());
      std::vector<double> key;
      for (const auto& p : pts) key.insert(key.end(), p.begin(), p.end());
      facets.push_back(key);
    }
    std::sort(facets.begin(), facets.end());
    out.push_back(facets);
  }
  return out;
}

// MeshFile's named arrays become nodal / element variables, read back here with the Exodus library itself
// (element values come in the file's block order: input_cell maps them to the written cells).
TEST(ExodusTest, WritesTheDataArraysAsVariables) {
  for (bool hex : {false, true}) {
    SCOPED_TRACE(hex ? "HEX8" : "QUAD4");
    MeshFile f = Fixture(hex);
    f.input_cell.resize(f.mesh.ncells());
    for (Id c = 0; c < f.mesh.ncells(); ++c) f.input_cell[c] = c;
    std::vector<double> quality(f.mesh.ncells()), coarsened(f.mesh.ncells()), size(f.mesh.nverts());
    for (Id c = 0; c < f.mesh.ncells(); ++c) quality[c] = 1.0 / (c + 3), coarsened[c] = c % 3 == 0;
    for (Id v = 0; v < f.mesh.nverts(); ++v) size[v] = 0.1 * v;
    f.cell_data = {{"scaled_jacobian", quality}, {"coarsened", coarsened}};
    f.point_data = {{"target_size", size}};
    const std::string path = TempFile("vars.exo");
    ASSERT_OK(WriteMeshFile(path, f));
    const absl::StatusOr<MeshFile> back = ReadMeshFile(path);
    ASSERT_OK(back);
    int cpu = 8, io = 8;
    float version = 0;
    const int exo = ex_open(path.c_str(), EX_READ, &cpu, &io, &version);
    ASSERT_GE(exo, 0);
    auto names = [&](ex_entity_type type) {
      int n = 0;
      ex_get_variable_param(exo, type, &n);
      std::vector<std::vector<char>> buf(n, std::vector<char>(64, '\0'));
      std::vector<char*> ptr;
      for (auto& b : buf) ptr.push_back(b.data());
      std::vector<std::string> out;
      if (n > 0 && ex_get_variable_names(exo, type, n, ptr.data()) >= 0) {
        for (auto& b : buf) out.emplace_back(b.data());
      }
      return out;
    };
    // std::map order: coarsened before scaled_jacobian.
    EXPECT_THAT(names(EX_ELEM_BLOCK), ::testing::ElementsAre("input_cell", "coarsened", "scaled_jacobian"));
    EXPECT_THAT(names(EX_NODAL), ::testing::ElementsAre("target_size"));
    std::vector<double> nodal(f.mesh.nverts());
    ASSERT_GE(ex_get_var(exo, 1, EX_NODAL, 1, 1, f.mesh.nverts(), nodal.data()), 0);
    EXPECT_EQ(nodal, size);
    for (int var : {2, 3}) {
      const std::vector<double>& want = var == 2 ? coarsened : quality;
      std::vector<double> got;
      for (int32_t block : {3, 7}) {
        int64_t n = 0;
        for (Id c = 0; c < f.mesh.ncells(); ++c) n += f.mesh.cell_blocks[c] == block;
        std::vector<double> vals(n);
        ASSERT_GE(ex_get_var(exo, 1, EX_ELEM_BLOCK, var, block, n, vals.data()), 0);
        got.insert(got.end(), vals.begin(), vals.end());
      }
      ASSERT_EQ(got.size(), back->input_cell.size());
      for (size_t k = 0; k < got.size(); ++k) EXPECT_EQ(got[k], want[back->input_cell[k]]) << "element " << k + 1;
    }
    ex_close(exo);
    std::remove(path.c_str());
  }
}

TEST(ExodusTest, RoundTripIsBitForBit) {
  for (bool hex : {false, true}) {
    SCOPED_TRACE(hex ? "HEX8" : "QUAD4");
    MeshFile f = Fixture(hex);
    f.input_cell.resize(f.mesh.ncells());
    f.input_node.resize(f.mesh.nverts());
    for (Id c = 0; c < f.mesh.ncells(); ++c) f.input_cell[c] = 3 * c + 1;
    for (Id v = 0; v < f.mesh.nverts(); ++v) f.input_node[v] = v / 2;
    const std::string a = TempFile("a.exo"), b = TempFile("b.exo"), c = TempFile("c.exo");
    ASSERT_OK(WriteMeshFile(a, f));
    const absl::StatusOr<MeshFile> ra = ReadMeshFile(a);
    ASSERT_OK(ra);
    // Same nodes, same cells grouped by block (block 3 first), same sets by geometry, names, provenance.
    EXPECT_EQ(ra->mesh.coords, f.mesh.coords);
    EXPECT_EQ(ra->mesh.cell_type, f.mesh.cell_type);
    EXPECT_EQ(ra->mesh.ncells(), f.mesh.ncells());
    EXPECT_EQ(ra->sets.block_names, f.sets.block_names);
    ASSERT_EQ(ra->sets.side_sets.size(), 3u);
    EXPECT_EQ(ra->sets.side_sets[0].name, "bottom");
    EXPECT_EQ(ra->sets.side_sets[2].id, 5);
    EXPECT_EQ(ra->sets.node_sets, f.sets.node_sets);
    EXPECT_EQ(FacetGeometry(*ra), FacetGeometry(f));
    EXPECT_OK(core::ValidateSets(ra->mesh, ra->sets));
    EXPECT_EQ(ra->input_node, f.input_node);
    ASSERT_EQ(ra->input_cell.size(), f.input_cell.size());
    // Read A, write B, read B: every array equal, and B's bytes are A's (no timestamp in the file).
    ASSERT_OK(WriteMeshFile(b, *ra));
    const absl::StatusOr<MeshFile> rb = ReadMeshFile(b);
    ASSERT_OK(rb);
    EXPECT_EQ(rb->mesh, ra->mesh);
    EXPECT_EQ(rb->sets, ra->sets);
    EXPECT_EQ(rb->input_cell, ra->input_cell);
    EXPECT_EQ(rb->input_node, ra->input_node);
    ASSERT_OK(WriteMeshFile(c, *rb));
    EXPECT_EQ(ReadFileBytes(b).value(), ReadFileBytes(a).value());
    EXPECT_EQ(ReadFileBytes(c).value(), ReadFileBytes(b).value());
    // The in-memory path (bytes in, bytes out) agrees with the file path.
    const absl::StatusOr<std::string> bytes = FormatMeshFile(*ra, FileFormat::kExodus, {});
    ASSERT_OK(bytes);
    EXPECT_EQ(*bytes, ReadFileBytes(b).value());
    const absl::StatusOr<MeshFile> parsed = ParseMeshFile(*bytes, "mem.exo");
    ASSERT_OK(parsed);
    EXPECT_EQ(parsed->mesh, ra->mesh);
    std::remove(a.c_str());
    std::remove(b.c_str());
    std::remove(c.c_str());
  }
}

TEST(ExodusTest, Errors) {
  EXPECT_THAT(ReadExodus(TempFile("missing.exo")), StatusIs(absl::StatusCode::kNotFound, "cannot open"));
  EXPECT_EQ(FormatFromPath("x.e").value(), FileFormat::kExodus);
  EXPECT_EQ(FormatFromPath("x.EX2").value(), FileFormat::kExodus);
}

// Gmsh and VTU carry sets as lower-dimensional cells (Gmsh names as $PhysicalNames); CollectSets turns them
// back into the same sets.
TEST(SetsInFilesTest, GmshAndVtuRoundTrip) {
  for (bool hex : {false, true}) {
    const MeshFile f = Fixture(hex);
    for (const auto& [format, version] : {std::pair{FileFormat::kGmsh, "4.1"}, {FileFormat::kGmsh, "2.2"},
                                          {FileFormat::kVtu, "4.1"}}) {
      for (Encoding encoding : {Encoding::kAscii, Encoding::kBinary}) {
        SCOPED_TRACE(::testing::Message() << hex << " " << FileFormatName(format) << " " << version << " "
                                          << EncodingName(encoding));
        WriteOptions options;
        options.encoding = encoding;
        options.gmsh_version = version;
        const absl::StatusOr<std::string> bytes = FormatMeshFile(f, format, options);
        ASSERT_OK(bytes);
        const absl::StatusOr<MeshFile> back = ParseMeshFile(*bytes, "sets");
        ASSERT_OK(back);
        EXPECT_EQ(back->mesh, f.mesh);
        core::LowerDimCells rest;
        core::MeshSets sets = CollectSets(*back, &rest);
        EXPECT_EQ(rest.ncells(), 0);
        if (format == FileFormat::kVtu) {
          // VTK has no names.
          for (core::SideSet& s : sets.side_sets) s.name = f.sets.side_sets[&s - sets.side_sets.data()].name;
          for (core::NodeSet& s : sets.node_sets) s.name = f.sets.node_sets[&s - sets.node_sets.data()].name;
          sets.block_names = f.sets.block_names;
        }
        EXPECT_EQ(sets, f.sets);
      }
    }
  }
}

}  // namespace
}  // namespace meshadapt::io
