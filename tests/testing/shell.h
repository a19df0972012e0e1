// SPDX-License-Identifier: Apache-2.0
// Running a shell command from a test: its exit status and its output (stdout and stderr together).
#ifndef MESHADAPT_TESTS_TESTING_SHELL_H_
#define MESHADAPT_TESTS_TESTING_SHELL_H_

#include <string>

namespace meshadapt::testing {

struct CommandResult {
  int code;  // the exit status; -1 if it did not exit normally
  std::string output;
};

CommandResult RunCommand(const std::string& command);

}  // namespace meshadapt::testing

#endif  // MESHADAPT_TESTS_TESTING_SHELL_H_
