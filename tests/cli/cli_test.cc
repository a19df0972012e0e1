// SPDX-License-Identifier: Apache-2.0
// End-to-end tests of the `meshadapt` binary: exit codes, messages and outputs as a user sees them.
#include <sys/wait.h>

#include <cstdio>
#include <filesystem>
#include <string>

#include "core/io/mesh_file.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "nlohmann/json.hpp"
#include "tests/testing/mesh_builders.h"
#include "tests/testing/status_matchers.h"

namespace meshadapt {
namespace {

using ::testing::HasSubstr;

struct CliRun {
  int code;
  std::string output;  // stdout and stderr together
};

CliRun Cli(const std::string& args) {
  const std::string command = std::string(MESHADAPT_CLI) + " " + args + " 2>&1";
  FILE* pipe = popen(command.c_str(), "r");
  std::string output;
  char buf[4096];
  size_t n;
  while ((n = fread(buf, 1, sizeof buf, pipe)) > 0) output.append(buf, n);
  const int status = pclose(pipe);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, output};
}

class CliTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() / ("meshadapt_cli_test_" + std::to_string(::getpid()) + "_" +
                                                     ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string Path(const std::string& name) const { return (dir_ / name).string(); }
  std::string Write(const std::string& name, const core::Mesh& mesh) {
    io::MeshFile file;
    file.mesh = mesh;
    EXPECT_OK(io::WriteMeshFile(Path(name), file));
    return Path(name);
  }
  std::filesystem::path dir_;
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
  EXPECT_THAT(run.output, HasSubstr("136 LINE2 (tags: 10)"));
  run = Cli(std::string("info ") + MESHADAPT_EXAMPLES "/bracket.msh");
  ASSERT_EQ(run.code, 0) << run.output;
  EXPECT_THAT(run.output, HasSubstr("cell type:  HEX8"));
  EXPECT_THAT(run.output, HasSubstr("blocks:     1 ("));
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

}  // namespace
}  // namespace meshadapt
