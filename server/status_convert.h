// SPDX-License-Identifier: Apache-2.0
// absl::Status -> grpc::Status: the one place the server maps status codes.
#ifndef MESHADAPT_SERVER_STATUS_CONVERT_H_
#define MESHADAPT_SERVER_STATUS_CONVERT_H_

#include "absl/status/status.h"
#include "grpcpp/support/status.h"

namespace meshadapt::server {

// The gRPC code of an Abseil code. Both are the google.rpc.Code numbers, but the switch is written out so a
// code either side adds maps to UNKNOWN instead of to a wrong number.
grpc::StatusCode ToGrpcCode(absl::StatusCode code);

// The same code and the message unchanged.
grpc::Status ToGrpcStatus(const absl::Status& status);

}  // namespace meshadapt::server

#endif  // MESHADAPT_SERVER_STATUS_CONVERT_H_
