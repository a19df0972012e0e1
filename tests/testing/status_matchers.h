// SPDX-License-Identifier: Apache-2.0
// EXPECT_OK / ASSERT_OK / ASSERT_OK_AND_ASSIGN and StatusIs(code, substring): Abseil 20220623 ships none.
#ifndef MESHADAPT_TESTS_TESTING_STATUS_MATCHERS_H_
#define MESHADAPT_TESTS_TESTING_STATUS_MATCHERS_H_

#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"

namespace meshadapt::testing {

inline const absl::Status& GetStatus(const absl::Status& s) { return s; }
template <typename T>
const absl::Status& GetStatus(const absl::StatusOr<T>& s) {
  return s.status();
}

MATCHER_P2(StatusIs, code, substring,
           std::string("has code ") + absl::StatusCodeToString(code) + " and a message containing \"" +
               std::string(substring) + "\"") {
  const absl::Status& s = ::meshadapt::testing::GetStatus(arg);
  *result_listener << "status is " << s;
  return s.code() == code && s.message().find(substring) != absl::string_view::npos;
}

}  // namespace meshadapt::testing

#define EXPECT_OK(expr)                                                          \
  do {                                                                           \
    const ::absl::Status meshadapt_s_ = ::meshadapt::testing::GetStatus((expr)); \
    EXPECT_TRUE(meshadapt_s_.ok()) << meshadapt_s_;                              \
  } while (0)
#define ASSERT_OK(expr)                                                          \
  do {                                                                           \
    const ::absl::Status meshadapt_s_ = ::meshadapt::testing::GetStatus((expr)); \
    ASSERT_TRUE(meshadapt_s_.ok()) << meshadapt_s_;                              \
  } while (0)

#define MESHADAPT_TEST_CONCAT_INNER(a, b) a##b
#define MESHADAPT_TEST_CONCAT(a, b) MESHADAPT_TEST_CONCAT_INNER(a, b)
#define ASSERT_OK_AND_ASSIGN(lhs, expr) ASSERT_OK_AND_ASSIGN_IMPL(MESHADAPT_TEST_CONCAT(statusor_, __LINE__), lhs, expr)
#define ASSERT_OK_AND_ASSIGN_IMPL(statusor, lhs, expr) \
  auto statusor = (expr);                              \
  ASSERT_TRUE(statusor.ok()) << statusor.status();     \
  lhs = std::move(statusor).value()

#endif  // MESHADAPT_TESTS_TESTING_STATUS_MATCHERS_H_
