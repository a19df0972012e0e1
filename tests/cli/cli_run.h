// SPDX-License-Identifier: Apache-2.0
// Running the `meshadapt` binary from a test (MESHADAPT_CLI), and a fixture with a scratch folder per test.
#ifndef MESHADAPT_TESTS_CLI_CLI_RUN_H_
#define MESHADAPT_TESTS_CLI_CLI_RUN_H_

#include <unistd.h>

#include <filesystem>
#include <string>

#include "gtest/gtest.h"
#include "tests/testing/shell.h"

namespace meshadapt::testing {

struct CliRun {
  int code;
  std::string output;  // stdout and stderr together
};

inline CliRun Cli(const std::string& args) {
  CommandResult run = RunCommand(std::string(MESHADAPT_CLI) + " " + args);
  return {run.code, std::move(run.output)};
}

// A fresh folder per test (named by the process and the test), removed afterwards.
class CliDirTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() / ("meshadapt_cli_test_" + std::to_string(::getpid()) + "_" +
                                                     ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string Path(const std::string& name) const { return (dir_ / name).string(); }
  std::filesystem::path dir_;
};

}  // namespace meshadapt::testing

#endif  // MESHADAPT_TESTS_CLI_CLI_RUN_H_
