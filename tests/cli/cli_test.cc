// SPDX-License-Identifier: Apache-2.0
// End-to-end tests of the `meshadapt` binary: exit codes, messages and outputs as a user sees them.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iterator>
#include <iostream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <tuple>
#include <vector>

#include "core/adjacency.h"
#include "core/io/mesh_file.h"
#include "core/validate.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "nlohmann/json.hpp"
#include "tests/cli/cli_run.h"
#include "tests/testing/mesh_builders.h"
#include "tests/testing/set_checks.h"
#include "tests/testing/shell.h"
#include "tests/testing/status_matchers.h"

namespace meshadapt {
namespace {

using ::testing::HasSubstr;

using ::meshadapt::testing::Cli;
using ::meshadapt::testing::CliRun;

class CliTest : public ::meshadapt::testing::CliDirTest {
 protected:
  std::string Write(const std::string& name, const core::Mesh& mesh) {
    io::MeshFile file;
    file.mesh = mesh;
    EXPECT_OK(io::WriteMeshFile(Path(name), file));
    return Path(name);
  }
  nlohmann::json ReadJson(const std::string& name) const {
    std::ifstream in(Path(name));
    return nlohmann::json::parse(in);
  }
};

TEST_F(CliTest, UsageErrorsExitTwo) {
  EXPECT_EQ(Cli("").code, 2);
  EXPECT_EQ(Cli("frobnicate").code, 2);
  EXPECT_EQ(Cli("info").code, 2);
  EXPECT_EQ(Cli("validate a b").code, 2);
  EXPECT_EQ(Cli("convert in.msh").code, 2);
  EXPECT_EQ(Cli("convert a.msh b.vtk --ascii --binary").code, 2);
  EXPECT_EQ(Cli("convert a.msh b.msh --msh-version 3.0").code, 2);
  EXPECT_EQ(Cli("--help").code, 0);
}

TEST_F(CliTest, ValidateValidAndInvalid) {
  const std::string good = Write("good.msh", testing::HexGrid(3, 2, 2));
  CliRun run = Cli("validate " + good);
  EXPECT_EQ(run.code, 0) << run.output;
  EXPECT_THAT(run.output, HasSubstr("valid HEX8 mesh, 12 cells, 36 nodes"));

  core::Mesh bad = testing::QuadGrid(3, 3);
  bad.coords[3 * 5] = 2.5;  // folds the cells around node 5
  bad.coords[3 * 5 + 1] = 2.5;
  run = Cli("validate " + Write("bad.vtu", bad));
  EXPECT_EQ(run.code, 1);
  EXPECT_THAT(run.output, HasSubstr("invalid: cell"));
  EXPECT_THAT(run.output, HasSubstr("is inverted"));

  run = Cli("validate " + Path("missing.msh"));
  EXPECT_EQ(run.code, 1);
  EXPECT_THAT(run.output, HasSubstr("cannot open"));
}

TEST_F(CliTest, ValidateWarnsAndReorientsAClockwiseMesh) {
  core::Mesh mesh = testing::QuadGrid(2, 2);
  for (core::Id c = 0; c < mesh.ncells(); ++c) std::swap(mesh.cell2verts[4 * c + 1], mesh.cell2verts[4 * c + 3]);
  const CliRun run = Cli("validate " + Write("cw.vtk", mesh));
  EXPECT_EQ(run.code, 0) << run.output;
  EXPECT_THAT(run.output, HasSubstr("warning: all 4 cells were numbered clockwise"));
}

TEST_F(CliTest, InfoJson) {
  core::Mesh mesh = testing::QuadGrid(4, 2);
  testing::SplitBlocks(&mesh, 2.0, 3, 7);
  const CliRun run = Cli("info --json " + Write("plate.msh", mesh));
  ASSERT_EQ(run.code, 0) << run.output;
  const nlohmann::json j = nlohmann::json::parse(run.output);
  EXPECT_EQ(j["cell_type"], "QUAD4");
  EXPECT_EQ(j["nodes"], 15);
  EXPECT_EQ(j["cells"], 8);
  EXPECT_EQ(j["bounds"]["max"][0], 4.0);
  EXPECT_EQ(j["blocks"][0]["id"], 3);
  EXPECT_EQ(j["blocks"][0]["cells"], 4);
  EXPECT_EQ(j["blocks"][1]["id"], 7);
  EXPECT_EQ(j["quality"]["scaled_jacobian_min"], 1.0);
  EXPECT_EQ(j["quality"]["histogram"][19], 8);
  EXPECT_EQ(j["valid"], true);
}

TEST_F(CliTest, InfoTextOnTheBundledExamples) {
  CliRun run = Cli(std::string("info ") + MESHADAPT_EXAMPLES "/plate_with_hole.msh");
  ASSERT_EQ(run.code, 0) << run.output;
  EXPECT_THAT(run.output, HasSubstr("cell type:  QUAD4"));
  EXPECT_THAT(run.output, HasSubstr("validation: valid"));
  EXPECT_THAT(run.output, HasSubstr("328 LINE2 (tags: 10)"));
  run = Cli(std::string("info ") + MESHADAPT_EXAMPLES "/bracket.msh");
  ASSERT_EQ(run.code, 0) << run.output;
  EXPECT_THAT(run.output, HasSubstr("cell type:  HEX8"));
  EXPECT_THAT(run.output, HasSubstr("blocks:     1 \"foot\" ("));
}

TEST_F(CliTest, ConvertRoundTripsThroughEveryFormat) {
  core::Mesh mesh = testing::Perturb(testing::HexGrid(3, 3, 2), 0.2, 5);
  testing::SplitBlocks(&mesh, 1.5, 1, 2);
  const std::string start = Write("start.msh", mesh);
  std::string previous = start;
  for (const char* step : {"a.vtu --ascii", "b.vtu --base64", "c.vtu --compress", "d.vtk", "e.vtk --ascii",
                           "f.msh --ascii --msh-version 2.2", "g.msh --msh-version 2.2", "h.msh --ascii"}) {
    const std::string spec = step;
    const std::string out = Path(spec.substr(0, spec.find(' ')));
    const CliRun run = Cli("convert " + previous + " " + out + spec.substr(std::min(spec.size(), spec.find(' '))));
    ASSERT_EQ(run.code, 0) << step << ": " << run.output;
    ASSERT_OK_AND_ASSIGN(io::MeshFile back, io::ReadMeshFile(out));
    EXPECT_EQ(back.mesh, mesh) << step;
    previous = out;
  }
}

TEST_F(CliTest, ConvertRefusesInvalidMeshesAndUnknownFormats) {
  core::Mesh bad = testing::QuadGrid(2, 1);
  bad.cell2verts[5] = bad.cell2verts[4];  // a repeated node
  const std::string path = Write("bad.msh", bad);
  CliRun run = Cli("convert " + path + " " + Path("out.vtu"));
  EXPECT_EQ(run.code, 1);
  EXPECT_THAT(run.output, HasSubstr("uses node"));
  EXPECT_FALSE(std::filesystem::exists(Path("out.vtu")));
  run = Cli("convert " + path + " " + Path("out.vtu") + " --no-validate");
  EXPECT_EQ(run.code, 0) << run.output;
  run = Cli("convert " + path + " " + Path("out.stl"));
  EXPECT_EQ(run.code, 2);
  EXPECT_THAT(run.output, HasSubstr("unknown file extension '.stl'"));
  run = Cli("convert " + path + " " + Path("out.msh") + " --base64");
  EXPECT_EQ(run.code, 2);
}

TEST_F(CliTest, GarbageFileIsAnErrorNotACrash) {
  {
    FILE* f = fopen(Path("junk.msh").c_str(), "wb");
    fputs("$MeshFormat\n4.1 0 8\n$EndMeshFormat\n$Nodes\n1 2 1 2\n2 1 0 2\n1\nbanana\n", f);
    fclose(f);
  }
  const CliRun run = Cli("info " + Path("junk.msh"));
  EXPECT_EQ(run.code, 1);
  EXPECT_THAT(run.output, HasSubstr("junk.msh:"));
}

TEST_F(CliTest, DirectoriesAndDevicesAreErrorsNotCrashes) {
  for (const std::string& command : std::vector<std::string>{"validate " + dir_.string(), "info " + dir_.string(),
                                     "convert " + dir_.string() + " " + Path("out.vtu"), "validate /dev/zero",
                                     "coarsen " + dir_.string() + " " + Path("out.msh") + " --box 0,0,1,1"}) {
    SCOPED_TRACE(command);
    const CliRun run = Cli(command);
    EXPECT_EQ(run.code, 1) << run.output;
    EXPECT_THAT(run.output, ::testing::AnyOf(HasSubstr("is a directory"), HasSubstr("not a regular file")));
  }
}

// --- coarsen ---

TEST_F(CliTest, CoarsenUsageErrorsExitTwo) {
  const std::string in = Write("grid.msh", testing::QuadGrid(8, 8));
  const std::string out = Path("out.msh");
  for (const std::string args : {
           "",                                 // no region
           "--box 1,1,2,2 --sphere 1,1,1",     // two regions
           "--box 1,1,2,2 --block 1",          // two regions
           "--box 1,2,3",                      // neither 4 nor 6 numbers
           "--box 1,x,3,4",                    // not a number
           "--box 1,,3,4",                     // empty number
           "--sphere 1,2",                     // too few
           "--sphere 1,2,3,4,5",               // too many
           "--cells 3,a",                      // neither a list nor a file
           "--cells 7-3",                      // backwards range
           "--cells 4294967296",               // beyond 32-bit ids
           "--block 1,,2",                     // empty block id
           "--block x",                        // not a block id
           "--box 1,1,2,2 --levels 0",         // levels must be positive
           "--box 1,1,2,2 --levels two",       // not a number
           "--box 1,1,2,2 --ascii --binary",   // exclusive encodings
           "--box 1,1,2,2 --base64",           // .vtu only
           "--box 1,1,2,2 --msh-version 3.0",  // unknown Gmsh version
           "--box 1,1,2,2 --feature-angle 200",  // beyond 180 degrees
           "--box 1,1,2,2 --hausd -1",           // negative distance
       }) {
    const CliRun run = Cli("coarsen " + in + " " + out + " " + args);
    EXPECT_EQ(run.code, 2) << args << ": " << run.output;
  }
  EXPECT_EQ(Cli("coarsen " + in).code, 2);
  EXPECT_EQ(Cli("coarsen " + in + " " + Path("out.stl") + " --box 1,1,2,2").code, 2);
  EXPECT_THAT(Cli("coarsen " + in + " " + out + " --box 1,2,3").output, HasSubstr("--box takes X0,Y0,X1,Y1"));
  EXPECT_THAT(Cli("coarsen " + in + " " + out + " --cells 3,a").output, HasSubstr("not an existing file"));
  // A 2D region on a hex mesh is ambiguous.
  const std::string hexes = Write("hexes.msh", testing::HexGrid(2, 2, 2));
  CliRun run = Cli("coarsen " + hexes + " " + out + " --box 0,0,1,1");
  EXPECT_EQ(run.code, 2) << run.output;
  EXPECT_THAT(run.output, HasSubstr("X0,Y0,Z0,X1,Y1,Z1"));
  EXPECT_EQ(Cli("coarsen " + hexes + " " + out + " --sphere 1,1,1").code, 2);
  EXPECT_FALSE(std::filesystem::exists(out));
}

TEST_F(CliTest, NonFiniteNumbersAreRefusedNamingTheOption) {
  const std::string in = Write("grid.msh", testing::QuadGrid(8, 8));
  const std::string out = Path("out.msh");
  struct Case {
    std::string args, message;
    int code;
  };
  // CLI11's range checks compare, and NaN fails no comparison: without the finite check these passed.
  for (const Case& c : {
           Case{"--box 1,1,2,2 --server 127.0.0.1:1 --timeout nan", "--timeout: 'nan' is not a finite number", 2},
           Case{"--box 1,1,2,2 --server 127.0.0.1:1 --timeout inf", "--timeout: 'inf' is not a finite number", 2},
           Case{"--box 1,1,2,2 --server 127.0.0.1:1 --timeout -1", "--timeout", 2},
           Case{"--box 1,1,2,2 --hausd nan", "--hausd: 'nan' is not a finite number", 2},
           Case{"--box 1,1,2,2 --feature-angle nan", "--feature-angle: 'nan' is not a finite number", 2},
           Case{"--box 1,1,2,2 --feature-angle inf", "--feature-angle: 'inf' is not a finite number", 2},
           // Region and size-field numbers: the core names the field.
           Case{"--box 1,1,inf,2", "region.hi[0] = inf is not finite", 1},
           Case{"--size-box nan,0,4,4,0.5,2,1", "size_field.lo[0] = nan is not finite", 1},
           Case{"--size-ball 4,4,2,0.5,inf,1", "size_field.v_out = inf must be finite", 1},
           Case{"--size-threshold \"0,nan,0.5,2;points=4,4,0\"", "dist_max = nan must be finite", 1},
       }) {
    const CliRun run = Cli("coarsen " + in + " " + out + " " + c.args);
    EXPECT_EQ(run.code, c.code) << c.args << ": " << run.output;
    EXPECT_THAT(run.output, HasSubstr(c.message)) << c.args;
  }
  const CliRun health = Cli("health --server 127.0.0.1:1 --timeout nan");
  EXPECT_EQ(health.code, 2) << health.output;
  EXPECT_THAT(health.output, HasSubstr("--timeout: 'nan' is not a finite number"));
  EXPECT_FALSE(std::filesystem::exists(out));
}

TEST_F(CliTest, ATlsCertificateWithoutItsKeyNamesTheMissingFlag) {
  const std::string in = Write("grid.msh", testing::QuadGrid(8, 8));
  const std::string out = Path("out.msh");
  CliRun run = Cli("coarsen " + in + " " + out + " --box 1,1,2,2 --server 127.0.0.1:1 --tls-ca ca.pem --tls-cert c.pem");
  EXPECT_EQ(run.code, 2) << run.output;
  EXPECT_THAT(run.output, HasSubstr("--tls-cert requires --tls-key"));
  run = Cli("coarsen " + in + " " + out + " --box 1,1,2,2 --server 127.0.0.1:1 --tls-ca ca.pem --tls-key k.pem");
  EXPECT_EQ(run.code, 2) << run.output;
  EXPECT_THAT(run.output, HasSubstr("--tls-key requires --tls-cert"));
  run = Cli("health --server 127.0.0.1:1 --tls-ca ca.pem --tls-cert c.pem");
  EXPECT_EQ(run.code, 2) << run.output;
  EXPECT_THAT(run.output, HasSubstr("--tls-cert requires --tls-key"));
}

// Two grids side by side, meshed separately: the nodes on x = 4 are there twice.
core::Mesh TwoPartsWithASeam() {
  core::Mesh mesh = testing::QuadGrid(4, 4);
  const core::Mesh right = testing::QuadGrid(4, 4);
  const core::Id offset = mesh.nverts();
  for (core::Id v = 0; v < right.nverts(); ++v) {
    mesh.coords.insert(mesh.coords.end(), {right.coords[3 * v] + 4, right.coords[3 * v + 1], 0.0});
  }
  for (core::Id id : right.cell2verts) mesh.cell2verts.push_back(id + offset);
  mesh.cell_blocks.insert(mesh.cell_blocks.end(), right.cell_blocks.begin(), right.cell_blocks.end());
  return mesh;
}

TEST_F(CliTest, ValidateAndInfoReportCoincidentNodes) {
  const std::string path = Write("seam.vtu", TwoPartsWithASeam());
  const std::string expected = "5 pair(s) of coincident nodes";
  CliRun run = Cli("validate " + path);
  EXPECT_EQ(run.code, 0) << run.output;  // a warning: each part is valid
  EXPECT_THAT(run.output, HasSubstr("warning: " + expected));
  EXPECT_THAT(run.output, HasSubstr("first: nodes 4 and 25 at (4, 0, 0)"));
  run = Cli("info " + path);
  EXPECT_EQ(run.code, 0) << run.output;
  EXPECT_THAT(run.output, HasSubstr(expected));
  run = Cli("info --json " + path);
  ASSERT_EQ(run.code, 0) << run.output;
  const nlohmann::json j = nlohmann::json::parse(run.output);
  ASSERT_EQ(j["warnings"].size(), 1u);
  EXPECT_THAT(j["warnings"][0].get<std::string>(), HasSubstr(expected));
  // One part alone: nothing to say.
  run = Cli("validate " + Write("one.vtu", testing::QuadGrid(4, 4)));
  EXPECT_EQ(run.output.find("warning"), std::string::npos) << run.output;
}

TEST_F(CliTest, CoarsenRegionsTheCoreRejectsExitOneWithTheMessage) {
  const std::string in = Write("grid.msh", testing::QuadGrid(40, 20));
  const std::string out = Path("out.msh");
  struct Case {
    std::string args, message;
  };
  for (const Case& c : {
           Case{"--sphere 4,4,-1", "region.radius = -1 must be positive"},
           Case{"--sphere 4,4,0,0", "region.radius = 0 must be positive"},
           Case{"--box 6,0,2,8", "region.lo[0] = 6 is greater than region.hi[0] = 2"},
           Case{"--box nan,0,2,8", "region.lo[0] = nan is not finite"},
           Case{"--cells 3,900", "region.cells[1] = 900 is out of range: the mesh has 800 cells"},
           Case{"--cells 0,795-900", "region.cells[6] = 800 is out of range: the mesh has 800 cells"},
       }) {
    const CliRun run = Cli("coarsen " + in + " " + out + " " + c.args);
    EXPECT_EQ(run.code, 1) << c.args << ": " << run.output;
    EXPECT_THAT(run.output, HasSubstr(c.message)) << c.args;
  }
  EXPECT_FALSE(std::filesystem::exists(out));
}

TEST_F(CliTest, CoarsenRefusesUnreadableAndInvalidInput) {
  CliRun run = Cli("coarsen " + Path("missing.msh") + " " + Path("out.msh") + " --box 0,0,1,1");
  EXPECT_EQ(run.code, 1);
  EXPECT_THAT(run.output, HasSubstr("cannot open"));
  core::Mesh bad = testing::QuadGrid(2, 1);
  bad.cell2verts[5] = bad.cell2verts[4];  // a repeated node
  run = Cli("coarsen " + Write("bad.msh", bad) + " " + Path("out.msh") + " --box 0,0,1,1");
  EXPECT_EQ(run.code, 1);
  EXPECT_THAT(run.output, HasSubstr("invalid: "));
  EXPECT_FALSE(std::filesystem::exists(Path("out.msh")));
}

TEST_F(CliTest, CoarsenBoxWritesAValidMeshAndAFullReport) {
  const core::Mesh mesh = testing::QuadGrid(8, 8);
  const std::string in = Write("grid.msh", mesh);
  const CliRun run = Cli("coarsen " + in + " " + Path("out.vtu") + " --box 2,2,6,6 --report " + Path("report.json"));
  ASSERT_EQ(run.code, 0) << run.output;
  EXPECT_THAT(run.output, HasSubstr("cells 64 -> "));
  EXPECT_THAT(run.output, HasSubstr("region cells 16 -> "));
  EXPECT_THAT(run.output, HasSubstr("min scaled Jacobian"));

  ASSERT_OK_AND_ASSIGN(io::MeshFile back, io::ReadMeshFile(Path("out.vtu")));
  EXPECT_OK(core::CheckValid(back.mesh));
  EXPECT_NEAR(testing::Measure(back.mesh), 64.0, 1e-9);

  const nlohmann::json j = ReadJson("report.json");
  for (const char* key : {"/input/cells",
                          "/input/nodes",
                          "/output/cells",
                          "/output/nodes",
                          "/output/min_scaled_jacobian",
                          "/output/mean_scaled_jacobian",
                          "/output/inverted_cells",
                          "/output/conforming",
                          "/region/cells_before",
                          "/region/cells_after",
                          "/levels_run",
                          "/passes_run",
                          "/passes_skipped",
                          "/level_methods",
                          "/chords/considered",
                          "/chords/paired",
                          "/chords/extracted",
                          "/chords/rejected",
                          "/operations_backed_out/total",
                          "/operations_backed_out/by_reason",
                          "/doublets_removed",
                          "/transition_valence",
                          "/notes",
                          "/timing_ms/total",
                          "/timing_ms/stages",
                          "/boundary/max_deviation",
                          "/boundary/max_deviation_ratio",
                          "/boundary/measure_before",
                          "/boundary/measure_after",
                          "/boundary/corners",
                          "/boundary/corners_kept",
                          "/boundary/feature_nodes",
                          "/boundary/feature_nodes_kept"}) {
    EXPECT_TRUE(j.contains(nlohmann::json::json_pointer(key))) << key;
  }
  EXPECT_EQ(j["input"]["cells"], 64);
  EXPECT_EQ(j["input"]["nodes"], 81);
  EXPECT_EQ(j["output"]["cells"], back.mesh.ncells());
  EXPECT_EQ(j["output"]["nodes"], back.mesh.nverts());
  EXPECT_EQ(j["output"]["inverted_cells"], 0);
  EXPECT_EQ(j["output"]["conforming"], true);
  EXPECT_GT(j["output"]["min_scaled_jacobian"].get<double>(), 0);
  EXPECT_EQ(j["region"]["cells_before"], 16);
  EXPECT_EQ(j["region"]["kind"], "box");
  EXPECT_TRUE(j["chords"]["rejected"].is_object());
  EXPECT_TRUE(j["operations_backed_out"]["by_reason"].is_object());
  EXPECT_TRUE(j["transition_valence"].is_object());
  EXPECT_TRUE(j["notes"].is_array());
  EXPECT_TRUE(j["timing_ms"]["stages"].is_array());
  for (const auto& stage : j["timing_ms"]["stages"]) {
    EXPECT_TRUE(stage["stage"].is_string());
    EXPECT_TRUE(stage["ms"].is_number());
  }
  EXPECT_GE(j["timing_ms"]["total"].get<double>(), 0);
  EXPECT_EQ(j["boundary"]["corners"], 4);
  EXPECT_EQ(j["boundary"]["corners_kept"], 4);
  EXPECT_EQ(j["boundary"]["max_deviation"], 0.0);
}

// A ring: --hausd bounds the boundary deviation (a tight one coarsens less), --feature-angle is passed on.
TEST_F(CliTest, CoarsenCurvedBoundaryWithHausdAndFeatureAngle) {
  const std::string in = Write("ring.vtu", testing::QuadRing(16, 128, 1.0, 2.0));
  CliRun run = Cli("coarsen " + in + " " + Path("a.vtu") + " --box 0.3,-0.6,2.2,0.6 --report " + Path("a.json"));
  ASSERT_EQ(run.code, 0) << run.output;
  const nlohmann::json a = ReadJson("a.json");
  EXPECT_LT(a["region"]["cells_after"].get<int>(), a["region"]["cells_before"].get<int>());
  EXPECT_GT(a["boundary"]["max_deviation"].get<double>(), 1e-5);
  EXPECT_LE(a["boundary"]["max_deviation_ratio"].get<double>(), 1.0);
  EXPECT_EQ(a["boundary"]["smooth_parts"], 2);
  run = Cli("coarsen " + in + " " + Path("b.vtu") + " --box 0.3,-0.6,2.2,0.6 --hausd 1e-5 --report " + Path("b.json"));
  ASSERT_EQ(run.code, 0) << run.output;
  EXPECT_LE(ReadJson("b.json")["boundary"]["max_deviation"].get<double>(), 1e-5);
  // 2 degrees: every node of a 128-gon turns by 2.8, so each one is a corner.
  run = Cli("coarsen " + in + " " + Path("c.vtu") + " --box 0.3,-0.6,2.2,0.6 --feature-angle 2 --report " +
            Path("c.json"));
  ASSERT_EQ(run.code, 0) << run.output;
  EXPECT_EQ(ReadJson("c.json")["boundary"]["corners"], 2 * 128);
}

TEST_F(CliTest, CoarsenCellsFromAListAndFromAFile) {
  const std::string in = Write("grid.msh", testing::QuadGrid(8, 8));
  CliRun run = Cli("coarsen " + in + " " + Path("a.msh") + " --cells 3,4,7-12 --report " + Path("a.json"));
  ASSERT_EQ(run.code, 0) << run.output;
  EXPECT_EQ(ReadJson("a.json")["region"]["cells_before"], 8);
  EXPECT_EQ(ReadJson("a.json")["region"]["kind"], "cells");
  {
    std::ofstream list(Path("cells.txt"));
    list << "3 4\n7,8\t9-12\n12\n";  // the repeat counts once
  }
  run = Cli("coarsen " + in + " " + Path("b.msh") + " --cells " + Path("cells.txt") + " --report " + Path("b.json"));
  ASSERT_EQ(run.code, 0) << run.output;
  EXPECT_EQ(ReadJson("b.json")["region"]["cells_before"], 8);
  {
    std::ofstream list(Path("bad.txt"));
    list << "3 4 banana\n";
  }
  run = Cli("coarsen " + in + " " + Path("c.msh") + " --cells " + Path("bad.txt"));
  EXPECT_EQ(run.code, 2) << run.output;
  EXPECT_THAT(run.output, HasSubstr("bad.txt: --cells: 'banana'"));
}

TEST_F(CliTest, CoarsenBlocksAndSpheres) {
  core::Mesh mesh = testing::QuadGrid(8, 8);
  testing::SplitBlocks(&mesh, 4.0, 3, 7);
  const std::string in = Write("grid.msh", mesh);
  struct Case {
    std::string args;
    int cells_before;
  };
  for (const Case& c :
       {Case{"--block 3", 32}, Case{"--block 3,7", 64}, Case{"--block 42", 0}, Case{"--sphere 4,4,1.6", 12},
        Case{"--sphere 4,4,99,1.6", 12}, Case{"--box 2,2,-5,6,6,-9", 16}, Case{"--box=-1,-1,0.9,0.9", 1}}) {
    const CliRun run = Cli("coarsen " + in + " " + Path("out.msh") + " " + c.args + " --report " + Path("r.json"));
    ASSERT_EQ(run.code, 0) << c.args << ": " << run.output;
    EXPECT_EQ(ReadJson("r.json")["region"]["cells_before"], c.cells_before) << c.args;
    ASSERT_OK_AND_ASSIGN(io::MeshFile back, io::ReadMeshFile(Path("out.msh")));
    EXPECT_OK(core::CheckValid(back.mesh));
    EXPECT_NEAR(testing::Measure(back.mesh), 64.0, 1e-9) << c.args;
  }
}

// --sphere CX,CY,CZ,R on a HEX8 mesh (once refused as if it were the x-y box form): a round region that
// coarsens (tests/core/hex_region_test.cc has the figures).
TEST_F(CliTest, CoarsenSphereOnHexes) {
  const std::string in = Write("hexes.msh", testing::HexGrid(16, 16, 16));
  const CliRun run = Cli("coarsen " + in + " " + Path("out.msh") + " --sphere 8,8,8,6 --report " + Path("r.json"));
  ASSERT_EQ(run.code, 0) << run.output;
  const auto report = ReadJson("r.json");
  EXPECT_EQ(report["region"]["kind"], "sphere");
  EXPECT_GT(report["region"]["cells_before"], 0);
  EXPECT_LT(report["region"]["cells_after"], report["region"]["cells_before"]);
  ASSERT_OK_AND_ASSIGN(io::MeshFile back, io::ReadMeshFile(Path("out.msh")));
  EXPECT_OK(core::CheckValid(back.mesh));
  EXPECT_NEAR(testing::Measure(back.mesh), 4096.0, 1e-6);
}

TEST_F(CliTest, CoarsenWritesEveryEncoding) {
  const std::string in = Write("grid.msh", testing::QuadGrid(6, 6));
  for (const char* step : {"a.vtu --ascii", "b.vtu --base64", "c.vtu --compress", "d.vtk --ascii", "e.vtk",
                           "f.msh --ascii --msh-version 2.2", "g.msh --binary"}) {
    const std::string spec = step;
    const std::string out = Path(spec.substr(0, spec.find(' ')));
    const CliRun run =
        Cli("coarsen " + in + " " + out + " --box 1,1,5,5" + spec.substr(std::min(spec.size(), spec.find(' '))));
    ASSERT_EQ(run.code, 0) << step << ": " << run.output;
    ASSERT_OK_AND_ASSIGN(io::MeshFile back, io::ReadMeshFile(out));
    EXPECT_OK(core::CheckValid(back.mesh));
  }
}

TEST_F(CliTest, CoarsenReorientsAClockwiseMesh) {
  core::Mesh mesh = testing::QuadGrid(4, 4);
  for (core::Id c = 0; c < mesh.ncells(); ++c) std::swap(mesh.cell2verts[4 * c + 1], mesh.cell2verts[4 * c + 3]);
  const CliRun run = Cli("coarsen " + Write("cw.vtk", mesh) + " " + Path("out.vtk") + " --box 1,1,3,3");
  ASSERT_EQ(run.code, 0) << run.output;
  EXPECT_THAT(run.output, HasSubstr("warning: all 16 cells were numbered clockwise"));
  ASSERT_OK_AND_ASSIGN(io::MeshFile back, io::ReadMeshFile(Path("out.vtk")));
  EXPECT_OK(core::CheckValid(back.mesh));
}

TEST_F(CliTest, CoarsenCarriesBoundarySetsThrough) {
  const std::string in = MESHADAPT_EXAMPLES "/plate_with_hole.msh";
  ASSERT_OK_AND_ASSIGN(io::MeshFile input, io::ReadMeshFile(in));
  for (const char* region : {"--block 424242", "--box -100,-100,100,100", "--box 2.6,0,4,2"}) {
    const CliRun run = Cli("coarsen " + in + " " + Path("out.msh") + " " + region + " --levels 2");
    ASSERT_EQ(run.code, 0) << region << ": " << run.output;
    ASSERT_OK_AND_ASSIGN(io::MeshFile back, io::ReadMeshFile(Path("out.msh")));
    if (back.mesh == input.mesh) {
      // The same lower cells; sets are written back set by set and facet by facet (in the cell's facet
      // orientation), so their order and a line's direction may differ.
      auto sorted = [](const core::LowerDimCells& l) {
        std::vector<std::tuple<int32_t, int, std::vector<core::Id>>> out;
        for (core::Id c = 0; c < l.ncells(); ++c) {
          std::vector<core::Id> v(l.verts.begin() + l.offsets[c], l.verts.begin() + l.offsets[c + 1]);
          std::sort(v.begin(), v.end());
          out.emplace_back(l.tags[c], static_cast<int>(l.types[c]), std::move(v));
        }
        std::sort(out.begin(), out.end());
        return out;
      };
      EXPECT_EQ(sorted(back.lower), sorted(input.lower)) << region;
      continue;
    }
    // Every line left is an edge of the output (the example's set also holds the block interface), and
    // lines that were on the boundary are still on it; none of the sets vanished.
    auto edges_of = [](const core::Mesh& m, bool boundary_only) {
      const std::vector<core::Id> facet2opp = core::BuildFacetAdjacency(m).value();
      std::set<std::pair<core::Id, core::Id>> out;
      for (core::Id f = 0; f < static_cast<core::Id>(facet2opp.size()); ++f) {
        if (boundary_only && facet2opp[f] != core::kNone) continue;
        core::Id fv[2];
        core::FacetVerts(m, f, fv);
        out.insert({std::min(fv[0], fv[1]), std::max(fv[0], fv[1])});
      }
      return out;
    };
    const auto in_boundary = edges_of(input.mesh, true);
    const auto out_edges = edges_of(back.mesh, false), out_boundary = edges_of(back.mesh, true);
    ASSERT_GT(back.lower.ncells(), 0) << region;
    EXPECT_LE(back.lower.ncells(), input.lower.ncells());
    int on_boundary = 0;
    for (core::Id c = 0; c < back.lower.ncells(); ++c) {
      ASSERT_EQ(back.lower.types[c], core::LowerCellType::kLine);
      const core::Id a = back.lower.verts[back.lower.offsets[c]], b = back.lower.verts[back.lower.offsets[c] + 1];
      EXPECT_TRUE(out_edges.count({std::min(a, b), std::max(a, b)})) << region << ": line " << c;
      on_boundary += out_boundary.count({std::min(a, b), std::max(a, b)});
    }
    int in_on_boundary = 0;
    for (core::Id c = 0; c < input.lower.ncells(); ++c) {
      const core::Id a = input.lower.verts[input.lower.offsets[c]], b = input.lower.verts[input.lower.offsets[c] + 1];
      in_on_boundary += in_boundary.count({std::min(a, b), std::max(a, b)});
    }
    EXPECT_GT(on_boundary, 0);
    EXPECT_LE(on_boundary, in_on_boundary);
    EXPECT_EQ(std::set<int32_t>(back.lower.tags.begin(), back.lower.tags.end()),
              std::set<int32_t>(input.lower.tags.begin(), input.lower.tags.end()));
  }
}

TEST_F(CliTest, CoarsenToSizeFields) {
  const core::Mesh mesh = testing::QuadGrid(64, 64);
  const std::string in = Write("grid.msh", mesh);
  for (const std::string args : {"--size-box 24,24,40,40,4,1,12", "--size-ball 32,32,8,4,1,12",
                                 "--size-threshold \"3,15,4,1;points=32,32,0\"",
                                 "--size-threshold \"0,12,4,1;box=24,24,0,40,40,0;sigmoid\""}) {
    const CliRun run = Cli("coarsen " + in + " " + Path("out.vtu") + " " + args + " --report " + Path("r.json"));
    ASSERT_EQ(run.code, 0) << args << ": " << run.output;
    EXPECT_THAT(run.output, HasSubstr("size fit: ")) << args;
    ASSERT_OK_AND_ASSIGN(io::MeshFile back, io::ReadMeshFile(Path("out.vtu")));
    EXPECT_OK(core::CheckValid(back.mesh));
    EXPECT_LT(back.mesh.ncells(), mesh.ncells()) << args;
    const nlohmann::json j = ReadJson("r.json");
    EXPECT_EQ(j["region"]["kind"], args.substr(2, args.find(' ') - 2));
    EXPECT_EQ(j["size_fit"]["cells"], back.mesh.ncells());
    EXPECT_GE(j["size_fit"]["coarsened_within_factor_2"].get<double>(), 0.8) << args << ": " << j["size_fit"].dump();
    EXPECT_EQ(j["size_fit"]["histogram"].size(), 6u);
    // One entry per level run, each with the fit before and after; the kept ones chain.
    const nlohmann::json& levels = j["size_fit"]["levels"];
    ASSERT_GE(levels.size(), 1u) << args;
    EXPECT_EQ(levels[0]["cells_before"], mesh.ncells());
    for (size_t k = 0; k + 1 < levels.size(); ++k) {
      EXPECT_TRUE(levels[k]["kept"].get<bool>());
      EXPECT_EQ(levels[k + 1]["cells_before"], levels[k]["cells_after"]);
      EXPECT_GE(levels[k]["within_factor_2_after"].get<double>() + levels[k]["within_07_14_after"].get<double>(),
                levels[k]["within_factor_2_before"].get<double>() + levels[k]["within_07_14_before"].get<double>());
    }
    EXPECT_THAT(run.output, HasSubstr("  level 1: region ")) << args;
    EXPECT_GE(j["levels_run"].get<int>(), 1);
  }
  const std::string out = Path("bad.vtu");
  for (const std::string args : {"--size-box 1,2,3", "--size-ball 1,2,3,4,5", "--size-threshold 1,2,3,4",
                                 "--size-threshold \"1,2,3;points=0,0,0\"", "--size-threshold \"1,2,3,4;points=0,0\"",
                                 "--size-threshold \"1,2,3,4;cone=1\"", "--size-box 0,0,1,1,1,1,0 --box 0,0,1,1"}) {
    const CliRun run = Cli("coarsen " + in + " " + out + " " + args);
    EXPECT_EQ(run.code, 2) << args << ": " << run.output;
  }
  // A field the core rejects (v_in <= 0) is exit 1 with its message; a 2D field on hexes is usage.
  CliRun run = Cli("coarsen " + in + " " + out + " --size-box 0,0,1,1,0,1,0");
  EXPECT_EQ(run.code, 1) << run.output;
  EXPECT_THAT(run.output, HasSubstr("v_in"));
  const std::string hexes = Write("hexes.msh", testing::HexGrid(2, 2, 2));
  EXPECT_EQ(Cli("coarsen " + hexes + " " + out + " --size-box 0,0,1,1,2,1,0").code, 2);
}

// The size-fit report (7 bins, cells and edges, asked cells) in the summary and --report, and --hgrad: a Box
// field jumping x16 at x = 16 on a 32 x 32 grid is graded to 2, 4, 8 over the next three columns.
TEST_F(CliTest, SizeFitReportAndGradation) {
  const core::Mesh mesh = testing::QuadGrid(32, 32);
  const std::string in = Write("grid.msh", mesh);
  const std::string field = " --size-box 0,0,15.9,32,1,16,0 --levels 3 --report " + Path("r.json");
  CliRun run = Cli("coarsen " + in + " " + Path("out.vtu") + field);
  ASSERT_EQ(run.code, 0) << run.output;
  for (const char* want : {"size fit: achieved / target size", "0.7-1.4", "within 2x", "\n  cells ", "\n  edges ",
                           "\n  asked cells ", "\n  asked edges ",
                           "gradation: the field asked for x16 between cells 15 and 16; limited to 2 (96 cells' "
                           "targets lowered)"}) {
    EXPECT_THAT(run.output, HasSubstr(want));
  }
  ASSERT_OK_AND_ASSIGN(io::MeshFile back, io::ReadMeshFile(Path("out.vtu")));
  EXPECT_LT(back.mesh.ncells(), mesh.ncells());
  nlohmann::json j = ReadJson("r.json");
  const nlohmann::json& f = j["size_fit"];
  for (const char* key : {"cell_fit", "edge_fit", "asked_cell_fit", "asked_edge_fit"}) {
    const nlohmann::json& c = f[key];
    ASSERT_EQ(c["histogram"].size(), 7u) << key;
    int64_t sum = 0, within = 0, good = 0;
    for (const auto& [bin, n] : c["histogram"].items()) {
      sum += n.get<int64_t>();
      if (bin == "0.5-0.7" || bin == "0.7-1.4" || bin == "1.4-2") within += n.get<int64_t>();
      if (bin == "0.7-1.4") good += n.get<int64_t>();
    }
    EXPECT_EQ(sum, c["count"].get<int64_t>()) << key;
    ASSERT_GT(sum, 0) << key;
    EXPECT_NEAR(c["within_factor_2"].get<double>(), static_cast<double>(within) / sum, 1e-12) << key;
    EXPECT_NEAR(c["within_07_14"].get<double>(), static_cast<double>(good) / sum, 1e-12) << key;
  }
  EXPECT_EQ(f["cell_fit"]["count"], back.mesh.ncells());
  EXPECT_EQ(f["edge_fit"]["count"], core::BuildEdgeTable(back.mesh).nedges());
  // The old 6-bin figure is the 7-bin one: both count [0.5, 2].
  EXPECT_NEAR(f["within_factor_2"].get<double>(), f["cell_fit"]["within_factor_2"].get<double>(), 1e-12);
  EXPECT_EQ(f["asked_input_cells"], 16 * 32);  // columns 16.. (graded targets 2, 4, 8, 16 >= sqrt(2))
  EXPECT_EQ(f["gradation"]["hgrad"], 2);
  EXPECT_EQ(f["gradation"]["cells_lowered"], 96);
  EXPECT_EQ(f["gradation"]["max_ratio"], 16);
  EXPECT_EQ(f["gradation"]["max_ratio_cells"], nlohmann::json::array({15, 16}));

  run = Cli("coarsen " + in + " " + Path("off.vtu") + field + " --hgrad off");
  ASSERT_EQ(run.code, 0) << run.output;
  EXPECT_THAT(run.output, HasSubstr("x16 between cells 15 and 16 (gradation off)"));
  j = ReadJson("r.json");
  EXPECT_EQ(j["size_fit"]["gradation"]["hgrad"], 0);
  EXPECT_EQ(j["size_fit"]["gradation"]["cells_lowered"], 0);
  run = Cli("coarsen " + in + " " + Path("h3.vtu") + field + " --hgrad 3");
  ASSERT_EQ(run.code, 0) << run.output;
  EXPECT_EQ(ReadJson("r.json")["size_fit"]["gradation"]["hgrad"], 3);
  for (const std::string bad : {"0", "1", "0.5", "abc", "inf"}) {
    run = Cli("coarsen " + in + " " + Path("bad.vtu") + field + " --hgrad " + bad);
    EXPECT_EQ(run.code, 2) << bad << ": " << run.output;
  }
  run = Cli("coarsen " + in + " " + Path("bad.vtu") + " --box 0,0,8,8 --hgrad 2");
  EXPECT_EQ(run.code, 2) << run.output;
  EXPECT_THAT(run.output, HasSubstr("--hgrad goes with a size field"));
}

// The bundled plate with the Threshold field of docs/coarsening.md ("Size field figures"). Measured: 3532 ->
// 513 cells; cells 78.2% in [0.7, 1.4] and 86.2% within 2x, edges 71.5% / 84.7%, asked cells 63.5% / 76.6%;
// asserted less 5 points.
TEST_F(CliTest, SizeFitOnTheBundledPlate) {
  const CliRun run = Cli(std::string("coarsen ") + MESHADAPT_EXAMPLES "/plate_with_hole.msh " + Path("plate.vtu") +
                         " --size-threshold \"0.3,2,0.05,0.4;points=1,1,0\" --report " + Path("r.json"));
  ASSERT_EQ(run.code, 0) << run.output;
  const nlohmann::json f = ReadJson("r.json")["size_fit"];
  EXPECT_GE(f["cell_fit"]["within_07_14"].get<double>(), 0.732) << f.dump();
  EXPECT_GE(f["cell_fit"]["within_factor_2"].get<double>(), 0.812) << f.dump();
  EXPECT_GE(f["edge_fit"]["within_07_14"].get<double>(), 0.665) << f.dump();
  EXPECT_GE(f["edge_fit"]["within_factor_2"].get<double>(), 0.797) << f.dump();
  EXPECT_GE(f["asked_cell_fit"]["within_factor_2"].get<double>(), 0.716) << f.dump();
  EXPECT_EQ(f["gradation"]["cells_lowered"], 0);  // the field grows by x1.33 at most between neighbours
}

// An ASCII VTK legacy file of `mesh` (QUAD4) with `point_data`, the text of its POINT_DATA section after the
// header line (SCALARS ... blocks).
std::string VtkLegacyWithPointData(const core::Mesh& mesh, const std::string& point_data) {
  std::ostringstream f;
  f << std::setprecision(17) << "# vtk DataFile Version 3.0\nmesh\nASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS " << mesh.nverts() << " double\n";
  for (core::Id v = 0; v < mesh.nverts(); ++v) f << mesh.coords[3 * v] << " " << mesh.coords[3 * v + 1] << " 0\n";
  f << "CELLS " << mesh.ncells() << " " << 5 * mesh.ncells() << "\n";
  for (core::Id c = 0; c < mesh.ncells(); ++c) {
    f << "4 " << mesh.cell(c)[0] << " " << mesh.cell(c)[1] << " " << mesh.cell(c)[2] << " " << mesh.cell(c)[3] << "\n";
  }
  f << "CELL_TYPES " << mesh.ncells() << "\n";
  for (core::Id c = 0; c < mesh.ncells(); ++c) f << "9\n";
  f << "POINT_DATA " << mesh.nverts() << "\n" << point_data;
  return f.str();
}

// An ASCII VTU of `mesh` (QUAD4) carrying `values` as the point (per_node) or cell array `name`.
std::string VtuWithArray(const core::Mesh& mesh, const std::string& name, const std::vector<double>& values,
                         bool per_node) {
  std::string x = "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" "
                  "byte_order=\"LittleEndian\" header_type=\"UInt64\">\n<UnstructuredGrid>\n";
  x += "<Piece NumberOfPoints=\"" + std::to_string(mesh.nverts()) + "\" NumberOfCells=\"" +
       std::to_string(mesh.ncells()) + "\">\n";
  const std::string section = per_node ? "PointData" : "CellData";
  x += "<" + section + "><DataArray type=\"Float64\" Name=\"" + name + "\" format=\"ascii\">\n";
  for (double v : values) x += std::to_string(v) + "\n";
  x += "</DataArray></" + section + ">\n";
  x += "<Points><DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">\n";
  for (double c : mesh.coords) x += std::to_string(c) + " ";
  x += "\n</DataArray></Points>\n<Cells><DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">\n";
  for (core::Id v : mesh.cell2verts) x += std::to_string(v) + " ";
  x += "\n</DataArray><DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n";
  for (core::Id c = 1; c <= mesh.ncells(); ++c) x += std::to_string(4 * c) + " ";
  x += "\n</DataArray><DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">\n";
  for (core::Id c = 0; c < mesh.ncells(); ++c) x += "9 ";
  x += "\n</DataArray></Cells>\n</Piece>\n</UnstructuredGrid>\n</VTKFile>\n";
  return x;
}

// coarsen --transfer: the input's point and cell arrays come out on the coarse mesh, in every format that
// carries data arrays: a linear point field exact at every node, a cell density's integral kept (the
// report says so), material ids by majority equal to the blocks the coarsening kept.
TEST_F(CliTest, CoarsenTransfersFields) {
  core::Mesh mesh = testing::Perturb(testing::QuadGrid(32, 32), 0.15, 11);
  testing::SplitBlocks(&mesh, 16, 1, 2);
  io::MeshFile file;
  file.mesh = mesh;
  auto& T = file.point_data["T"];
  for (core::Id n = 0; n < mesh.nverts(); ++n) T.push_back(3 + 2 * mesh.coords[3 * n] - mesh.coords[3 * n + 1]);
  auto& rho = file.cell_data["rho"];
  auto& mat = file.cell_data["mat"];
  for (core::Id c = 0; c < mesh.ncells(); ++c) {
    rho.push_back(1 + std::sin(0.2 * c));
    mat.push_back(mesh.cell_blocks[c]);
  }
  for (const std::string ext : {".vtu", ".vtk", ".msh", ".exo"}) {
    SCOPED_TRACE(ext);
    ASSERT_OK(io::WriteMeshFile(Path("in" + ext), file));
    const CliRun run = Cli("coarsen " + Path("in" + ext) + " " + Path("out" + ext) +
                           " --box 4,4,28,28 --levels 2 --transfer --categorical mat --report " + Path("r.json"));
    ASSERT_EQ(run.code, 0) << run.output;
    EXPECT_THAT(run.output, HasSubstr("fields: "));
    io::ReadOptions read;
    read.all_data_arrays = true;
    ASSERT_OK_AND_ASSIGN(io::MeshFile back, io::ReadMeshFile(Path("out" + ext), read));
    ASSERT_LT(back.mesh.ncells(), mesh.ncells());
    ASSERT_EQ(back.point_data.count("T"), 1u);
    const std::vector<double>& t = back.point_data.at("T");
    double worst = 0;
    for (core::Id n = 0; n < back.mesh.nverts(); ++n) {
      worst = std::max(worst, std::abs(t[n] - (3 + 2 * back.mesh.coords[3 * n] - back.mesh.coords[3 * n + 1])));
    }
    EXPECT_LE(worst, 1e-9 * 100) << "a linear field must stay exact";
    const std::vector<double>& m = back.cell_data.at("mat");
    for (core::Id c = 0; c < back.mesh.ncells(); ++c) ASSERT_EQ(m[c], back.mesh.cell_blocks[c]) << c;
    const nlohmann::json j = ReadJson("r.json");
    ASSERT_EQ(j["field_transfers"].size(), 3u) << j.dump();
    for (const auto& f : j["field_transfers"]) {
      EXPECT_EQ(f["max_change_unmoved"], 0.0);
      if (f["name"] == "rho") {
        const double before = f["integral_before"], after = f["integral_after"];
        EXPECT_NEAR(after, before, 1e-9 * std::abs(before));
      }
    }
  }
  // Vector arrays (VTK VECTORS, a 3-component SCALARS) go through every format, each component a linear
  // field exact at every output node (Exodus: u_x, u_y, u_z); a colour array is no numeric field: said, not
  // carried; the rest is.
  auto u_at = [](const double* x) { return std::array<double, 3>{x[0], 2 * x[1] - x[0], 1 + x[0] + x[1]}; };
  {
    std::ostringstream data;
    data << std::setprecision(17) << "VECTORS u double\n";
    for (core::Id v = 0; v < mesh.nverts(); ++v) {
      const auto u = u_at(&mesh.coords[3 * v]);
      data << u[0] << " " << u[1] << " " << u[2] << "\n";
    }
    data << "SCALARS w double 2\nLOOKUP_TABLE default\n";
    for (core::Id v = 0; v < mesh.nverts(); ++v) data << mesh.coords[3 * v] << " " << -mesh.coords[3 * v + 1] << "\n";
    data << "COLOR_SCALARS c 3\n";
    for (core::Id v = 0; v < mesh.nverts(); ++v) data << "0.5 0.5 0.5\n";
    data << "SCALARS T double 1\nLOOKUP_TABLE default\n";
    for (core::Id v = 0; v < mesh.nverts(); ++v) data << T[v] << "\n";
    std::ofstream(Path("vec.vtk")) << VtkLegacyWithPointData(mesh, data.str());
  }
  for (const std::string ext : {".vtu", ".vtk", ".msh", ".exo"}) {
    SCOPED_TRACE("vectors to " + ext);
    const CliRun vec = Cli("coarsen " + Path("vec.vtk") + " " + Path("vec_out" + ext) + " --box 4,4,28,28 --transfer");
    ASSERT_EQ(vec.code, 0) << vec.output;
    EXPECT_THAT(vec.output, HasSubstr("warning: --transfer: array c is not carried"));
    EXPECT_THAT(vec.output, HasSubstr("fields: T"));
    io::ReadOptions read;
    read.all_data_arrays = true;
    read.vector_arrays = true;
    ASSERT_OK_AND_ASSIGN(io::MeshFile back, io::ReadMeshFile(Path("vec_out" + ext), read));
    ASSERT_LT(back.mesh.ncells(), mesh.ncells());
    const bool exodus = ext == ".exo";
    if (!exodus) {
      ASSERT_EQ(back.point_data.count("u"), 1u);
      EXPECT_EQ(back.Components(true, "u"), 3);
      EXPECT_EQ(back.Components(true, "w"), 2);
    }
    double worst = 0;
    for (core::Id n = 0; n < back.mesh.nverts(); ++n) {
      const auto want = u_at(&back.mesh.coords[3 * n]);
      for (int j = 0; j < 3; ++j) {
        const double got = exodus ? back.point_data.at(std::string("u_") + "xyz"[j])[n] : back.point_data.at("u")[3 * n + j];
        worst = std::max(worst, std::abs(got - want[j]));
      }
      const double w1 = exodus ? back.point_data.at("w_y")[n] : back.point_data.at("w")[2 * n + 1];
      worst = std::max(worst, std::abs(w1 + back.mesh.coords[3 * n + 1]));
    }
    EXPECT_LE(worst, 1e-9 * 100) << "each component of a linear vector field must stay exact";
  }
  // Named, a vector is carried too; --categorical takes scalars only.
  EXPECT_EQ(Cli("coarsen " + Path("vec.vtk") + " " + Path("vec_out.vtu") + " --box 4,4,28,28 --transfer u").code, 0);
  EXPECT_EQ(Cli("coarsen " + Path("vec.vtk") + " " + Path("vec_out.vtu") +
                " --box 4,4,28,28 --transfer u --categorical u").code,
            1);
  // Only the arrays named; one the file lacks is an error naming it.
  ASSERT_EQ(Cli("coarsen " + Path("in.vtu") + " " + Path("t.vtu") + " --box 4,4,28,28 --transfer T").code, 0);
  io::ReadOptions read;
  read.all_data_arrays = true;
  ASSERT_OK_AND_ASSIGN(io::MeshFile only, io::ReadMeshFile(Path("t.vtu"), read));
  EXPECT_EQ(only.point_data.count("T"), 1u);
  EXPECT_EQ(only.cell_data.count("rho"), 0u);
  const CliRun missing = Cli("coarsen " + Path("in.vtu") + " " + Path("t.vtu") + " --box 4,4,28,28 --transfer nope");
  EXPECT_EQ(missing.code, 1);
  EXPECT_THAT(missing.output, HasSubstr("--transfer: "));
  EXPECT_THAT(missing.output, HasSubstr("nope"));
}

// Exodus with two time steps: --transfer carries every step (each its own linear field and cell density)
// and writes them at their times; --time-step takes one; a one-step format says what it left out.
TEST_F(CliTest, CoarsenTransfersEveryExodusTimeStep) {
  const core::Mesh mesh = testing::HexGrid(10, 10, 10, 0.1);
  io::MeshFile file;
  file.mesh = mesh;
  auto linear = [&](const core::Mesh& m, double t) {
    std::vector<double> v;
    for (core::Id n = 0; n < m.nverts(); ++n) {
      v.push_back(t + (1 + t) * m.coords[3 * n] - 2 * m.coords[3 * n + 1] + t * m.coords[3 * n + 2]);
    }
    return v;
  };
  file.time_steps.resize(2);
  for (int k = 0; k < 2; ++k) {
    io::MeshFile::TimeStep& t = file.time_steps[k];
    t.time = 0.5 * (k + 1);
    t.point_data["T"] = linear(mesh, t.time);
    for (core::Id c = 0; c < mesh.ncells(); ++c) t.cell_data["rho"].push_back(1 + t.time * std::sin(0.1 * c));
  }
  file.point_data = file.time_steps[1].point_data;
  file.cell_data = file.time_steps[1].cell_data;
  ASSERT_OK(io::WriteMeshFile(Path("in.exo"), file));
  const CliRun run = Cli("coarsen " + Path("in.exo") + " " + Path("out.exo") +
                         " --box 0,0.2,0.2,0.8,0.8,0.8 --transfer --report " + Path("r.json"));
  ASSERT_EQ(run.code, 0) << run.output;
  EXPECT_THAT(run.output, HasSubstr("T@1"));
  io::ReadOptions read;
  read.all_data_arrays = true;
  read.all_time_steps = true;
  ASSERT_OK_AND_ASSIGN(io::MeshFile back, io::ReadMeshFile(Path("out.exo"), read));
  ASSERT_LT(back.mesh.ncells(), mesh.ncells());
  ASSERT_EQ(back.time_steps.size(), 2u);
  for (int k = 0; k < 2; ++k) {
    SCOPED_TRACE(k);
    EXPECT_EQ(back.time_steps[k].time, 0.5 * (k + 1));
    const std::vector<double> want = linear(back.mesh, back.time_steps[k].time);
    const std::vector<double>& got = back.time_steps[k].point_data.at("T");
    for (core::Id n = 0; n < back.mesh.nverts(); ++n) ASSERT_NEAR(got[n], want[n], 1e-9 * 4) << n;
    EXPECT_EQ(back.time_steps[k].cell_data.at("rho").size(), static_cast<size_t>(back.mesh.ncells()));
  }
  const nlohmann::json j = ReadJson("r.json");
  ASSERT_EQ(j["field_transfers"].size(), 4u);
  for (const auto& f : j["field_transfers"]) {
    if (f["association"] == "cell") {
      const double before = f["integral_before"], after = f["integral_after"];
      EXPECT_NEAR(after, before, 1e-9 * std::abs(before)) << f.dump();
    }
  }
  // One step asked for: that step alone.
  ASSERT_EQ(Cli("coarsen " + Path("in.exo") + " " + Path("one.exo") +
                " --box 0,0.2,0.2,0.8,0.8,0.8 --transfer T --time-step 1").code,
            0);
  ASSERT_OK_AND_ASSIGN(io::MeshFile one, io::ReadMeshFile(Path("one.exo"), read));
  EXPECT_TRUE(one.time_steps.empty());
  const std::vector<double> want = linear(one.mesh, 0.5);
  for (core::Id n = 0; n < one.mesh.nverts(); ++n) ASSERT_NEAR(one.point_data.at("T")[n], want[n], 1e-9 * 4);
  // Gmsh holds every step too ($NodeData time-step tags 0, 1 at their times), and reads them back.
  ASSERT_EQ(Cli("coarsen " + Path("in.exo") + " " + Path("out.msh") + " --box 0,0.2,0.2,0.8,0.8,0.8 --transfer").code, 0);
  ASSERT_OK_AND_ASSIGN(io::MeshFile msh, io::ReadMeshFile(Path("out.msh"), read));
  ASSERT_EQ(msh.time_steps.size(), 2u);
  for (int k = 0; k < 2; ++k) {
    EXPECT_EQ(msh.time_steps[k].time, 0.5 * (k + 1));
    const std::vector<double> w = linear(msh.mesh, msh.time_steps[k].time);
    for (core::Id n = 0; n < msh.mesh.nverts(); ++n) ASSERT_NEAR(msh.time_steps[k].point_data.at("T")[n], w[n], 1e-9 * 4);
  }
  // ... and a Gmsh input with two steps is coarsened with both.
  ASSERT_EQ(Cli("coarsen " + Path("out.msh") + " " + Path("again.exo") + " --box 0,0.2,0.2,0.8,0.8,0.8 --transfer").code, 0);
  ASSERT_OK_AND_ASSIGN(io::MeshFile again, io::ReadMeshFile(Path("again.exo"), read));
  ASSERT_EQ(again.time_steps.size(), 2u);
  EXPECT_EQ(again.time_steps[0].time, 0.5);
  // A .vtu holds one step: the last, with a warning.
  const CliRun vtu = Cli("coarsen " + Path("in.exo") + " " + Path("out.vtu") + " --box 0,0.2,0.2,0.8,0.8,0.8 --transfer");
  ASSERT_EQ(vtu.code, 0) << vtu.output;
  EXPECT_THAT(vtu.output, HasSubstr("only the last of 2 time steps written"));
}

TEST_F(CliTest, CoarsenToASizeFieldFile) {
  const core::Mesh mesh = testing::QuadGrid(48, 48);
  const std::string in = Write("grid.msh", mesh);
  // Target 4 near the centre, 1 far away: what --size-ball 24,24,8,4,1,12 asks for, sampled.
  auto target = [](double x, double y) {
    const double d = std::max(0.0, std::hypot(x - 24, y - 24) - 8);
    return d >= 12 ? 1.0 : 4 + (d / 12) * (1 - 4);
  };
  std::vector<double> nodes, cells;
  for (core::Id v = 0; v < mesh.nverts(); ++v) nodes.push_back(target(mesh.coords[3 * v], mesh.coords[3 * v + 1]));
  for (core::Id c = 0; c < mesh.ncells(); ++c) cells.push_back(target(c % 48 + 0.5, c / 48 + 0.5));
  for (const bool per_node : {true, false}) {
    SCOPED_TRACE(per_node ? "point array" : "cell array");
    const std::string field = Path(per_node ? "nodes.vtu" : "cells.vtu");
    {
      std::ofstream f(field);
      f << VtuWithArray(mesh, "target_size", per_node ? nodes : cells, per_node);
    }
    ASSERT_OK_AND_ASSIGN(io::MeshFile read, io::ReadMeshFile(field));
    ASSERT_EQ((per_node ? read.point_data : read.cell_data).count("target_size"), 1u);
    EXPECT_EQ((per_node ? read.point_data : read.cell_data).at("target_size").size(), per_node ? nodes.size() : cells.size());
    const CliRun run = Cli("coarsen " + in + " " + Path("out.vtu") + " --size-field " + field + " --report " + Path("r.json"));
    ASSERT_EQ(run.code, 0) << run.output;
    EXPECT_THAT(run.output, HasSubstr("size fit: "));
    ASSERT_OK_AND_ASSIGN(io::MeshFile back, io::ReadMeshFile(Path("out.vtu")));
    EXPECT_OK(core::CheckValid(back.mesh));
    EXPECT_LT(back.mesh.ncells(), mesh.ncells());
    const nlohmann::json j = ReadJson("r.json");
    EXPECT_EQ(j["region"]["kind"], "size-field");
    EXPECT_EQ(j["size_fit"]["cells"], back.mesh.ncells());
    EXPECT_GE(j["size_fit"]["coarsened_within_factor_2"].get<double>(), 0.8) << j["size_fit"].dump();
  }
  // The same point array from a VTK legacy file and a Gmsh ASCII $NodeData gives the same output.
  ASSERT_EQ(Cli("coarsen " + in + " " + Path("vtu.vtu") + " --size-field " + Path("nodes.vtu")).code, 0);
  {
    std::string data = "SCALARS target_size double 1\nLOOKUP_TABLE default\n";
    for (double v : nodes) data += std::to_string(v) + "\n";
    std::ofstream(Path("nodes.vtk")) << VtkLegacyWithPointData(mesh, data);
  }
  {
    std::ofstream f(Path("nodes.msh"));
    f << "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\n" << mesh.nverts() << "\n";
    for (core::Id v = 0; v < mesh.nverts(); ++v) f << v + 1 << " " << mesh.coords[3 * v] << " " << mesh.coords[3 * v + 1] << " 0\n";
    f << "$EndNodes\n$Elements\n" << mesh.ncells() << "\n";
    for (core::Id c = 0; c < mesh.ncells(); ++c) {
      f << c + 1 << " 3 2 1 1";
      for (int i = 0; i < 4; ++i) f << " " << mesh.cell(c)[i] + 1;
      f << "\n";
    }
    f << "$EndElements\n$NodeData\n1\n\"target_size\"\n1\n0.0\n3\n0\n1\n" << mesh.nverts() << "\n";
    // Listed backwards: entries go by node tag.
    for (core::Id v = mesh.nverts() - 1; v >= 0; --v) f << v + 1 << " " << std::to_string(nodes[v]) << "\n";
    f << "$EndNodeData\n";
  }
  for (const std::string ext : {"vtk", "msh"}) {
    const CliRun run = Cli("coarsen " + in + " " + Path(ext + ".vtu") + " --size-field " + Path("nodes." + ext));
    ASSERT_EQ(run.code, 0) << ext << ": " << run.output;
    std::ifstream a(Path("vtu.vtu"), std::ios::binary), b(Path(ext + ".vtu"), std::ios::binary);
    const std::string sa((std::istreambuf_iterator<char>(a)), {}), sb((std::istreambuf_iterator<char>(b)), {});
    EXPECT_GT(sa.size(), 1000u);
    EXPECT_EQ(sa, sb) << ext;
  }
  // A field file for another mesh: exit 2 naming the file and the counts.
  const std::string other = Path("other.vtu");
  {
    const core::Mesh small = testing::QuadGrid(4, 4);
    std::ofstream f(other);
    f << VtuWithArray(small, "target_size", std::vector<double>(static_cast<size_t>(small.nverts()), 2.0), true);
  }
  CliRun run = Cli("coarsen " + in + " " + Path("x.vtu") + " --size-field " + other);
  EXPECT_EQ(run.code, 2) << run.output;
  EXPECT_THAT(run.output, HasSubstr(other));
  EXPECT_THAT(run.output, HasSubstr("25 values, but the input mesh has 2401 nodes"));
  // No target_size array; a file that does not exist.
  const std::string unnamed = Path("unnamed.vtu");
  {
    std::ofstream f(unnamed);
    f << VtuWithArray(mesh, "pressure", nodes, true);
  }
  run = Cli("coarsen " + in + " " + Path("x.vtu") + " --size-field " + unnamed);
  EXPECT_EQ(run.code, 2) << run.output;
  EXPECT_THAT(run.output, HasSubstr("no point or cell array target_size (point arrays: pressure; cell arrays: none)"));
  EXPECT_EQ(Cli("coarsen " + in + " " + Path("x.vtu") + " --size-field " + Path("missing.vtu")).code, 1);
  // FILE:NAME reads the named array: the same field under another name gives the same output.
  {
    std::ofstream f(unnamed);
    f << VtuWithArray(mesh, "pressure", nodes, true);
  }
  run = Cli("coarsen " + in + " " + Path("named.vtu") + " --size-field " + unnamed + ":pressure");
  ASSERT_EQ(run.code, 0) << run.output;
  {
    std::ifstream a(Path("vtu.vtu"), std::ios::binary), b(Path("named.vtu"), std::ios::binary);
    const std::string sa((std::istreambuf_iterator<char>(a)), {}), sb((std::istreambuf_iterator<char>(b)), {});
    EXPECT_EQ(sa, sb);
  }
  run = Cli("coarsen " + in + " " + Path("x.vtu") + " --size-field " + unnamed + ":density");
  EXPECT_EQ(run.code, 2) << run.output;
  EXPECT_THAT(run.output, HasSubstr("no point or cell array density (point arrays: pressure;"));
}

TEST_F(CliTest, ExodusKeepsInterfaceLinesAndInfoListsSets) {
  const std::string exo = Path("plate.exo");
  CliRun run = Cli(std::string("convert ") + MESHADAPT_EXAMPLES "/plate_with_hole.msh " + exo);
  ASSERT_EQ(run.code, 0) << run.output;
  EXPECT_THAT(run.output, HasSubstr("328 lower-dimensional cells"));
  EXPECT_THAT(run.output, ::testing::Not(HasSubstr("warning")));
  run = Cli("convert " + exo + " " + Path("back.msh"));
  ASSERT_EQ(run.code, 0) << run.output;
  run = Cli("info " + Path("back.msh"));
  EXPECT_THAT(run.output, HasSubstr("328 LINE2 (tags: 10)"));
  run = Cli("info --json " + exo);
  ASSERT_EQ(run.code, 0) << run.output;
  const nlohmann::json j = nlohmann::json::parse(run.output);
  EXPECT_EQ(j["blocks"][0]["name"], "left");
  EXPECT_EQ(j["blocks"][1]["name"], "right");
  ASSERT_EQ(j["side_sets"].size(), 1u);
  EXPECT_EQ(j["side_sets"][0]["id"], 10);
  EXPECT_EQ(j["side_sets"][0]["name"], "boundary");
  EXPECT_EQ(j["side_sets"][0]["facets"], 304);
  EXPECT_EQ(j["lower_dim_cells"]["LINE2"], 24);
  run = Cli("info " + exo);
  EXPECT_THAT(run.output, HasSubstr("side set:   10 \"boundary\" (304 facets)"));
  EXPECT_THAT(run.output, HasSubstr("blocks:     1 \"left\" (1772 cells) 2 \"right\" (1760 cells)"));
  // CGNS too.
  const std::string cgns = Path("plate.cgns");
  run = Cli(std::string("convert ") + MESHADAPT_EXAMPLES "/plate_with_hole.msh " + cgns);
  ASSERT_EQ(run.code, 0) << run.output;
  run = Cli("info --json " + cgns);
  ASSERT_EQ(run.code, 0) << run.output;
  const nlohmann::json c = nlohmann::json::parse(run.output);
  EXPECT_EQ(c["cells"], 3532);
  EXPECT_EQ(c["side_sets"][0]["facets"], 304);
  EXPECT_EQ(c["blocks"][1]["name"], "right");
}

TEST_F(CliTest, SizeThresholdToASideSet) {
  io::MeshFile file;
  file.mesh = testing::QuadGrid(48, 32);
  core::SideSet& bottom = file.sets.side_sets.emplace_back();
  bottom.id = 3;
  bottom.name = "bottom";
  for (core::Id c = 0; c < 48; ++c) {
    bottom.cells.push_back(c);
    bottom.local_facets.push_back(0);
  }
  const std::string in = Path("plate.msh");
  ASSERT_OK(io::WriteMeshFile(in, file));
  for (const std::string source : {"sideset=bottom", "sideset=3"}) {
    const CliRun run =
        Cli("coarsen " + in + " " + Path("out.msh") + " --size-threshold \"4,16,1,4;" + source + "\" --report " +
            Path("r.json"));
    ASSERT_EQ(run.code, 0) << source << ": " << run.output;
    ASSERT_OK_AND_ASSIGN(io::MeshFile back, io::ReadMeshFile(Path("out.msh")));
    EXPECT_LT(back.mesh.ncells(), file.mesh.ncells());
    // Coarsened away from the bottom only: the cells along it keep their size.
    const nlohmann::json j = ReadJson("r.json");
    EXPECT_GE(j["size_fit"]["coarsened_within_factor_2"].get<double>(), 0.8) << j["size_fit"].dump();
  }
  const CliRun run = Cli("coarsen " + in + " " + Path("x.msh") + " --size-threshold \"4,16,1,4;sideset=top\"");
  EXPECT_EQ(run.code, 2) << run.output;
  EXPECT_THAT(run.output, HasSubstr("sideset=top is no side set of the input (it has bottom)"));
}

// Gmsh quads and Exodus hexes with two named blocks, three side sets and two node sets, coarsened to a
// Threshold field: every set is in the report and in the written file, none empty, and they agree.
TEST_F(CliTest, SizeThresholdKeepsEverySet) {
  using P = std::array<double, 3>;
  auto near = [](double a, double b) { return std::abs(a - b) < 1e-9; };
  struct Case {
    std::string in, out, field;
  };
  std::vector<Case> cases;
  {
    io::MeshFile quads;
    quads.mesh = testing::QuadGrid(32, 32);
    testing::SplitBlocks(&quads.mesh, 16.0, 1, 2);
    quads.sets.block_names = {{1, "steel"}, {2, "rubber"}};
    quads.sets.side_sets = {
        testing::SideSetWhere(quads.mesh, 1, "bottom", [&](const P& c) { return near(c[1], 0); }),
        testing::SideSetWhere(quads.mesh, 2, "right", [&](const P& c) { return near(c[0], 32); }),
        testing::SideSetWhere(quads.mesh, 3, "top_left", [&](const P& c) { return near(c[1], 32) && c[0] < 10; })};
    quads.sets.node_sets = {
        testing::NodeSetWhere(quads.mesh, 1, "left_edge", [&](const P& x) { return near(x[0], 0); }),
        testing::NodeSetWhere(quads.mesh, 2, "probes", [&](const P& x) {
          return (near(x[0], 32) && near(x[1], 0)) || (near(x[0], 16) && near(x[1], 16));
        })};
    ASSERT_OK(io::WriteMeshFile(Path("quads.msh"), quads));
    cases.push_back({Path("quads.msh"), Path("quads_out.msh"), "2,14,1,3;points=16,16,0"});
    ASSERT_OK(io::WriteMeshFile(Path("quads.inp"), quads));  // Abaqus in and out
    cases.push_back({Path("quads.inp"), Path("quads_out.inp"), "2,14,1,3;points=16,16,0"});
  }
  {
    io::MeshFile hexes;
    hexes.mesh = testing::HexGrid(12, 12, 12);
    testing::SplitBlocks(&hexes.mesh, 6.0, 1, 2);
    hexes.sets.block_names = {{1, "core"}, {2, "shell"}};
    hexes.sets.side_sets = {
        testing::SideSetWhere(hexes.mesh, 10, "bottom", [&](const P& c) { return near(c[2], 0); }),
        testing::SideSetWhere(hexes.mesh, 11, "top", [&](const P& c) { return near(c[2], 12); }),
        testing::SideSetWhere(hexes.mesh, 12, "left_front", [&](const P& c) { return near(c[0], 0) && c[1] < 6; })};
    hexes.sets.node_sets = {
        testing::NodeSetWhere(hexes.mesh, 20, "edge", [&](const P& x) { return near(x[0], 0) && near(x[1], 0); }),
        testing::NodeSetWhere(hexes.mesh, 21, "probes", [&](const P& x) {
          return near(x[0], 12) && near(x[1], 12) && near(x[2], 12);
        })};
    ASSERT_OK(io::WriteMeshFile(Path("hexes.exo"), hexes));
    // A box-shaped marked set (a column through the interface), as the hex pipeline wants.
    cases.push_back({Path("hexes.exo"), Path("hexes_out.exo"), "0,2,2,1;box=-1,-1,-1,9,9,13"});
    ASSERT_OK(io::WriteMeshFile(Path("hexes.inp"), hexes));
    cases.push_back({Path("hexes.inp"), Path("hexes_out.inp"), "0,2,2,1;box=-1,-1,-1,9,9,13"});
  }
  for (const Case& c : cases) {
    SCOPED_TRACE(c.in);
    ASSERT_OK_AND_ASSIGN(io::MeshFile input, io::ReadMeshFile(c.in));
    core::LowerDimCells rest;
    const core::MeshSets in_sets = io::CollectSets(input, &rest);
    ASSERT_EQ(in_sets.side_sets.size(), 3u);
    ASSERT_EQ(in_sets.node_sets.size(), 2u);
    const CliRun run = Cli("coarsen " + c.in + " " + c.out + " --size-threshold \"" + c.field + "\" --report " +
                           Path("r.json"));
    ASSERT_EQ(run.code, 0) << run.output;
    ASSERT_OK_AND_ASSIGN(io::MeshFile back, io::ReadMeshFile(c.out));
    EXPECT_OK(core::CheckValid(back.mesh));
    EXPECT_LT(back.mesh.ncells(), input.mesh.ncells());
    const core::MeshSets out_sets = io::CollectSets(back, &rest);
    EXPECT_OK(core::ValidateSets(back.mesh, out_sets));
    const nlohmann::json j = ReadJson("r.json");
    EXPECT_GE(j["size_fit"]["coarsened_within_factor_2"].get<double>(), 0.8) << j["size_fit"].dump();
    std::cout << c.in << ": cells " << input.mesh.ncells() << " -> " << back.mesh.ncells() << ", coarsened within 2x "
              << j["size_fit"]["coarsened_within_factor_2"] << ", side sets " << j["side_sets"].dump() << ", node sets "
              << j["node_sets"].dump() << "\n";
    ASSERT_EQ(j["blocks"].size(), 2u) << j["blocks"].dump();
    for (const auto& b : j["blocks"]) {
      EXPECT_EQ(b["name"], in_sets.block_names.at(b["id"].get<int32_t>()));
      EXPECT_GT(b["cells_after"].get<int64_t>(), 0) << b.dump();
    }
    ASSERT_EQ(j["side_sets"].size(), 3u) << j.dump();
    ASSERT_EQ(out_sets.side_sets.size(), 3u);
    int64_t facets_before = 0, facets_after = 0;
    for (size_t s = 0; s < 3; ++s) {
      const auto& e = j["side_sets"][s];
      EXPECT_EQ(e["name"], in_sets.side_sets[s].name);
      EXPECT_EQ(e["facets_before"].get<int64_t>(), in_sets.side_sets[s].size()) << e.dump();
      EXPECT_GT(e["facets_after"].get<int64_t>(), 0) << e.dump();
      EXPECT_EQ(e["facets_after"].get<int64_t>(), out_sets.side_sets[s].size()) << e.dump();
      facets_before += e["facets_before"].get<int64_t>();
      facets_after += e["facets_after"].get<int64_t>();
    }
    EXPECT_LT(facets_after, facets_before);  // the coarsening reached the sets
    ASSERT_EQ(j["node_sets"].size(), 2u) << j.dump();
    ASSERT_EQ(out_sets.node_sets.size(), 2u);
    for (size_t s = 0; s < 2; ++s) {
      const auto& e = j["node_sets"][s];
      EXPECT_EQ(e["name"], in_sets.node_sets[s].name);
      EXPECT_GT(e["nodes_after"].get<int64_t>(), 0) << e.dump();
      EXPECT_EQ(e["nodes_after"].get<int64_t>(), out_sets.node_sets[s].size()) << e.dump();
    }
  }
}

// `convert` from Abaqus to Gmsh, Exodus and MEDIT keeps the blocks and every set (names where the format
// has them), and says what MEDIT cannot hold.
TEST_F(CliTest, ConvertAbaqusKeepsBlocksAndSets) {
  using P = std::array<double, 3>;
  auto near = [](double a, double b) { return std::abs(a - b) < 1e-9; };
  io::MeshFile hexes;
  hexes.mesh = testing::HexGrid(6, 5, 4);
  testing::SplitBlocks(&hexes.mesh, 3.0, 1, 2);
  hexes.sets.block_names = {{1, "core"}, {2, "shell"}};
  hexes.sets.side_sets = {testing::SideSetWhere(hexes.mesh, 1, "bottom", [&](const P& c) { return near(c[2], 0); }),
                          testing::SideSetWhere(hexes.mesh, 2, "left", [&](const P& c) { return near(c[0], 0); })};
  hexes.sets.node_sets = {
      testing::NodeSetWhere(hexes.mesh, 1, "edge", [&](const P& x) { return near(x[0], 0) && near(x[1], 0); })};
  ASSERT_OK(io::WriteMeshFile(Path("in.inp"), hexes));
  ASSERT_OK_AND_ASSIGN(io::MeshFile input, io::ReadMeshFile(Path("in.inp")));
  core::LowerDimCells rest;
  const core::MeshSets want = io::CollectSets(input, &rest);
  ASSERT_EQ(want, hexes.sets);
  for (const std::string out : {"out.msh", "out.exo", "out.mesh"}) {
    SCOPED_TRACE(out);
    const CliRun run = Cli("convert " + Path("in.inp") + " " + Path(out));
    ASSERT_EQ(run.code, 0) << run.output;
    ASSERT_OK_AND_ASSIGN(io::MeshFile back, io::ReadMeshFile(Path(out)));
    // Exodus and Gmsh group the cells by block: compare what does not depend on the cell order.
    EXPECT_EQ(back.mesh.coords, input.mesh.coords);
    EXPECT_EQ(core::CountBlocks(back.mesh), core::CountBlocks(input.mesh));
    const core::MeshSets got = io::CollectSets(back, &rest);
    EXPECT_EQ(rest.ncells(), 0);
    const bool names = out != "out.mesh";
    if (!names) {
      EXPECT_THAT(run.output, HasSubstr("MEDIT cannot hold block or set names: 5 not written"));
    }
    const std::map<int32_t, std::string> no_names;
    EXPECT_EQ(got.block_names, names ? want.block_names : no_names);
    ASSERT_EQ(got.side_sets.size(), want.side_sets.size());
    for (size_t i = 0; i < want.side_sets.size(); ++i) {
      EXPECT_EQ(got.side_sets[i].id, want.side_sets[i].id);
      EXPECT_EQ(got.side_sets[i].name, names ? want.side_sets[i].name : "");
      EXPECT_EQ(got.side_sets[i].size(), want.side_sets[i].size());
    }
    ASSERT_EQ(got.node_sets.size(), want.node_sets.size());
    for (size_t i = 0; i < want.node_sets.size(); ++i) {
      EXPECT_EQ(got.node_sets[i].id, want.node_sets[i].id);
      EXPECT_EQ(got.node_sets[i].name, names ? want.node_sets[i].name : "");
      EXPECT_EQ(got.node_sets[i].nodes, want.node_sets[i].nodes);
    }
    EXPECT_OK(core::ValidateSets(back.mesh, got));
  }
}

}  // namespace
}  // namespace meshadapt
