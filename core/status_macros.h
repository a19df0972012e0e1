// SPDX-License-Identifier: Apache-2.0
// RETURN_IF_ERROR / ASSIGN_OR_RETURN: Abseil 20220623 ships neither.
#ifndef MESHADAPT_CORE_STATUS_MACROS_H_
#define MESHADAPT_CORE_STATUS_MACROS_H_

#include "absl/status/status.h"
#include "absl/status/statusor.h"

#define MESHADAPT_STATUS_CONCAT_INNER(a, b) a##b
#define MESHADAPT_STATUS_CONCAT(a, b) MESHADAPT_STATUS_CONCAT_INNER(a, b)

#define RETURN_IF_ERROR(expr)                              \
  do {                                                     \
    ::absl::Status meshadapt_status_ = (expr);             \
    if (!meshadapt_status_.ok()) return meshadapt_status_; \
  } while (0)

#define ASSIGN_OR_RETURN(lhs, expr) \
  MESHADAPT_ASSIGN_OR_RETURN_IMPL(MESHADAPT_STATUS_CONCAT(statusor_, __LINE__), lhs, expr)

#define MESHADAPT_ASSIGN_OR_RETURN_IMPL(statusor, lhs, expr) \
  auto statusor = (expr);                                    \
  if (!statusor.ok()) return std::move(statusor).status();   \
  lhs = std::move(statusor).value()

#endif  // MESHADAPT_CORE_STATUS_MACROS_H_
