// SPDX-License-Identifier: Apache-2.0
// grpc.health.v1 Check from the client side (`meshadapt health`): for scripts and container probes.
#ifndef MESHADAPT_CLIENTS_HEALTH_CLIENT_H_
#define MESHADAPT_CLIENTS_HEALTH_CLIENT_H_

#include <string>

#include "absl/status/statusor.h"
#include "clients/coarsen_client.h"

namespace meshadapt::client {

// The serving status a server reports for `service` ("" for the server as a whole): "SERVING",
// "NOT_SERVING", "UNKNOWN" or "SERVICE_UNKNOWN". The call's own failure (nothing listening: UNAVAILABLE;
// no answer within options.timeout_s: DEADLINE_EXCEEDED; an unknown service: NOT_FOUND) is the error.
// options.timeout_s of 0 means 5 s: a probe must never hang.
absl::StatusOr<std::string> CheckHealth(const ClientOptions& options, const std::string& service);

}  // namespace meshadapt::client

#endif  // MESHADAPT_CLIENTS_HEALTH_CLIENT_H_
