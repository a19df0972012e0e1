// SPDX-License-Identifier: Apache-2.0
// `meshadapt refine` end to end (issue 19): exit codes, the refined file, its provenance, report and fields.
#include <fstream>
#include <string>

#include "core/adjacency.h"
#include "core/io/mesh_file.h"
#include "core/boundary_model.h"
#include "core/quality.h"
#include "core/validate.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "nlohmann/json.hpp"
#include "tests/cli/cli_run.h"
#include "tests/testing/mesh_builders.h"
#include "tests/testing/status_matchers.h"

namespace meshadapt {
namespace {

using ::meshadapt::testing::Cli;
using ::meshadapt::testing::CliRun;
using ::testing::HasSubstr;

class RefineCliTest : public ::meshadapt::testing::CliDirTest {
 protected:
  std::string Write(const std::string& name, const io::MeshFile& file) {
    EXPECT_OK(io::WriteMeshFile(Path(name), file));
    return Path(name);
  }
  std::string Write(const std::string& name, const core::Mesh& mesh) {
    io::MeshFile file;
    file.mesh = mesh;
    return Write(name, file);
  }
};

TEST_F(RefineCliTest, CentralBoxOnAGrid) {
  const std::string in = Write("grid.vtu", testing::QuadGrid(64, 64));
  const CliRun run = Cli("refine " + in + " " + Path("out.vtu") + " --box 16,16,48,48 --provenance --report " +
                         Path("r.json"));
  ASSERT_EQ(run.code, 0) << run.output;
  EXPECT_THAT(run.output, HasSubstr("region cells 1024 -> 9216"));
  io::ReadOptions read;
  read.data_arrays = {"input_cell", "input_node"};
  absl::StatusOr<io::MeshFile> out = io::ReadMeshFile(Path("out.vtu"), read);
  ASSERT_OK(out);
  EXPECT_OK(core::CheckValid(out->mesh));
  EXPECT_EQ(out->mesh.ncells(), 64 * 64 - 1024 - 132 + 9 * 1024 + 5 * 128 + 3 * 4);
  EXPECT_GE(core::Summarize(core::ScaledJacobians(out->mesh)).min, 0.70);  // measured 0.707
  const std::vector<double>& input_cell = out->cell_data.at("input_cell");
  const std::vector<double>& input_node = out->point_data.at("input_node");
  ASSERT_EQ(input_cell.size(), static_cast<size_t>(out->mesh.ncells()));
  ASSERT_EQ(input_node.size(), static_cast<size_t>(out->mesh.nverts()));
  EXPECT_EQ(input_cell[0], 0);
  EXPECT_EQ(input_node[1], 1);
  EXPECT_EQ(input_node.back(), -1);  // a node the templates made
  std::ifstream report_in(Path("r.json"));
  const nlohmann::json report = nlohmann::json::parse(report_in);
  EXPECT_EQ(report["operation"], "refine");
  EXPECT_EQ(report["region"]["cells_before"], 1024);
  EXPECT_EQ(report["region"]["cells_after"], 9216);
  EXPECT_DOUBLE_EQ(report["region"]["ratio"].get<double>(), 9.0);
  EXPECT_EQ(report["levels_run"], 1);
  EXPECT_EQ(report["output"]["conforming"], true);
}

TEST_F(RefineCliTest, UsageErrors) {
  const std::string in = Write("grid.vtu", testing::QuadGrid(4, 4));
  const std::string out = Path("out.vtu");
  EXPECT_EQ(Cli("refine " + in + " " + out).code, 2);                                    // no region
  EXPECT_EQ(Cli("refine " + in + " " + out + " --box 0,0,1,1 --sphere 1,1,1").code, 2);  // two
  EXPECT_EQ(Cli("refine " + in + " " + out + " --box 0,0,1,1 --levels 0").code, 2);
  CliRun run = Cli("refine " + in + " " + out + " --box 0,0,1");
  EXPECT_EQ(run.code, 2);
  EXPECT_THAT(run.output, HasSubstr("--box takes"));
  EXPECT_EQ(Cli("refine " + in + " " + Path("out.xyz") + " --box 0,0,1,1").code, 2);
  run = Cli("refine " + in + " " + out + " --cells 99");
  EXPECT_EQ(run.code, 1);
  EXPECT_THAT(run.output, HasSubstr("99"));
  run = Cli("refine " + Path("missing.vtu") + " " + out + " --box 0,0,1,1");
  EXPECT_EQ(run.code, 1);
}

// HEX8 goes to the hex templates; until they are built in, the CLI says so and exits 1.
TEST_F(RefineCliTest, HexMesh) {
  const std::string in = Write("hex.vtu", testing::HexGrid(4, 4, 4));
  CliRun run = Cli("refine " + in + " " + Path("out.vtu") + " --box 1,1,3,3");
  EXPECT_EQ(run.code, 2);
  EXPECT_THAT(run.output, HasSubstr("HEX8 mesh: give --box with z"));
  // The central 2^3 cells: 27 each, the 56 around them templated.
  run = Cli("refine " + in + " " + Path("out.vtu") + " --box 1,1,1,3,3,3 --report " + Path("r.json"));
  ASSERT_EQ(run.code, 0) << run.output;
  absl::StatusOr<io::MeshFile> out = io::ReadMeshFile(Path("out.vtu"));
  ASSERT_OK(out);
  EXPECT_OK(core::CheckValid(out->mesh));
  EXPECT_GT(out->mesh.ncells(), 64 + 26 * 8);
}

TEST_F(RefineCliTest, TransferAndSizeField) {
  io::MeshFile file;
  file.mesh = testing::QuadGrid(16, 16);
  std::vector<double>& t = file.point_data["T"];
  for (core::Id v = 0; v < file.mesh.nverts(); ++v) t.push_back(3 * file.mesh.coords[3 * v] - file.mesh.coords[3 * v + 1]);
  std::vector<double>& rho = file.cell_data["rho"];
  for (core::Id c = 0; c < file.mesh.ncells(); ++c) rho.push_back(c % 7);
  const std::string in = Write("grid.vtu", file);
  // Target 0.3 on the left quarter, 1 elsewhere: one level there, then 1/3 fits.
  const CliRun run = Cli("refine " + in + " " + Path("out.vtu") + " --size-box 0,0,4,16,0.3,1,0 --transfer");
  ASSERT_EQ(run.code, 0) << run.output;
  EXPECT_THAT(run.output, HasSubstr("region cells 64 -> 576, levels 1"));
  EXPECT_THAT(run.output, HasSubstr("fields: T, rho transferred"));
  io::ReadOptions read;
  read.all_data_arrays = true;
  absl::StatusOr<io::MeshFile> out = io::ReadMeshFile(Path("out.vtu"), read);
  ASSERT_OK(out);
  const std::vector<double>& tt = out->point_data.at("T");
  ASSERT_EQ(tt.size(), static_cast<size_t>(out->mesh.nverts()));
  for (core::Id v = 0; v < out->mesh.nverts(); ++v) {
    ASSERT_NEAR(tt[v], 3 * out->mesh.coords[3 * v] - out->mesh.coords[3 * v + 1], 1e-9) << v;
  }
  double before = 0, after = 0;
  for (double r : rho) before += r;  // unit cells
  const std::vector<double>& rr = out->cell_data.at("rho");
  for (core::Id c = 0; c < out->mesh.ncells(); ++c) after += rr[c] * core::CellMeasure(out->mesh, c);
  EXPECT_NEAR(after, before, 1e-9);
}

// adapt: the case, 64^2 grid, target 0.4 on the left quarter and 2.5 elsewhere.
TEST_F(RefineCliTest, AdaptToABoxField) {
  const std::string in = Write("grid.vtu", testing::QuadGrid(64, 64));
  CliRun run = Cli("adapt " + in + " " + Path("out.vtu") + " --size-box 0,0,16,64,0.4,2.5,0 --report " + Path("r.json"));
  ASSERT_EQ(run.code, 0) << run.output;
  EXPECT_THAT(run.output, HasSubstr("size fit: 0.0% -> 97.0% of the cells within a factor of 2"));  // measured
  absl::StatusOr<io::MeshFile> out = io::ReadMeshFile(Path("out.vtu"));
  ASSERT_OK(out);
  EXPECT_OK(core::CheckValid(out->mesh));
  std::ifstream report_in(Path("r.json"));
  const nlohmann::json report = nlohmann::json::parse(report_in);
  EXPECT_EQ(report["operation"], "adapt");
  EXPECT_GE(report["size_fit_after"]["within_factor_2"].get<double>(), 0.88);
  run = Cli("adapt " + in + " " + Path("out.vtu") + " --box 0,0,1,1");
  EXPECT_EQ(run.code, 2);
}

}  // namespace
}  // namespace meshadapt
