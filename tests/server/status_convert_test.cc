// SPDX-License-Identifier: Apache-2.0
// The one absl -> gRPC mapping, over every absl code, and the client's mapping back.
#include "server/status_convert.h"

#include <string>

#include "clients/coarsen_client.h"
#include "gtest/gtest.h"

namespace meshadapt::server {
namespace {

struct Row {
  absl::StatusCode absl_code;
  grpc::StatusCode grpc_code;
};

constexpr Row kTable[] = {
    {absl::StatusCode::kOk, grpc::StatusCode::OK},
    {absl::StatusCode::kCancelled, grpc::StatusCode::CANCELLED},
    {absl::StatusCode::kUnknown, grpc::StatusCode::UNKNOWN},
    {absl::StatusCode::kInvalidArgument, grpc::StatusCode::INVALID_ARGUMENT},
    {absl::StatusCode::kDeadlineExceeded, grpc::StatusCode::DEADLINE_EXCEEDED},
    {absl::StatusCode::kNotFound, grpc::StatusCode::NOT_FOUND},
    {absl::StatusCode::kAlreadyExists, grpc::StatusCode::ALREADY_EXISTS},
    {absl::StatusCode::kPermissionDenied, grpc::StatusCode::PERMISSION_DENIED},
    {absl::StatusCode::kResourceExhausted, grpc::StatusCode::RESOURCE_EXHAUSTED},
    {absl::StatusCode::kFailedPrecondition, grpc::StatusCode::FAILED_PRECONDITION},
    {absl::StatusCode::kAborted, grpc::StatusCode::ABORTED},
    {absl::StatusCode::kOutOfRange, grpc::StatusCode::OUT_OF_RANGE},
    {absl::StatusCode::kUnimplemented, grpc::StatusCode::UNIMPLEMENTED},
    {absl::StatusCode::kInternal, grpc::StatusCode::INTERNAL},
    {absl::StatusCode::kUnavailable, grpc::StatusCode::UNAVAILABLE},
    {absl::StatusCode::kDataLoss, grpc::StatusCode::DATA_LOSS},
    {absl::StatusCode::kUnauthenticated, grpc::StatusCode::UNAUTHENTICATED},
};

TEST(StatusConvertTest, EveryAbslCodeMapsToItsGrpcCode) {
  // The table covers every code absl defines (0..16).
  ASSERT_EQ(std::size(kTable), 17u);
  for (const Row& row : kTable) {
    SCOPED_TRACE(absl::StatusCodeToString(row.absl_code));
    EXPECT_EQ(ToGrpcCode(row.absl_code), row.grpc_code);
    const absl::Status status(row.absl_code, "cell 17 references node 902");
    const grpc::Status converted = ToGrpcStatus(status);
    EXPECT_EQ(converted.error_code(), row.grpc_code);
    if (row.absl_code != absl::StatusCode::kOk) {
      EXPECT_EQ(converted.error_message(), "cell 17 references node 902");
    }
  }
}

TEST(StatusConvertTest, UnknownAbslCodeIsUnknown) {
  EXPECT_EQ(ToGrpcCode(static_cast<absl::StatusCode>(42)), grpc::StatusCode::UNKNOWN);
  EXPECT_EQ(ToGrpcStatus(absl::Status(static_cast<absl::StatusCode>(42), "x")).error_code(), grpc::StatusCode::UNKNOWN);
}

TEST(StatusConvertTest, ClientMapsEveryCodeBack) {
  for (const Row& row : kTable) {
    SCOPED_TRACE(absl::StatusCodeToString(row.absl_code));
    EXPECT_EQ(client::FromGrpcCode(row.grpc_code), row.absl_code);
    const absl::Status back = client::FromGrpcStatus(ToGrpcStatus(absl::Status(row.absl_code, "why")));
    EXPECT_EQ(back.code(), row.absl_code);
    if (!back.ok()) {
      EXPECT_EQ(back.message(), "why");
    }
  }
  EXPECT_EQ(client::FromGrpcCode(static_cast<grpc::StatusCode>(99)), absl::StatusCode::kUnknown);
}

}  // namespace
}  // namespace meshadapt::server
