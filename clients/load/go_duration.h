// SPDX-License-Identifier: Apache-2.0
// Go's duration syntax (time.ParseDuration), as ghz takes -z, -x and -t: "10s", "1m30s", "500ms", "1.5h".
#ifndef MESHADAPT_CLIENTS_LOAD_GO_DURATION_H_
#define MESHADAPT_CLIENTS_LOAD_GO_DURATION_H_

#include <string>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"

namespace meshadapt::load {

// Seconds in `text`: one or more decimal numbers, each with a unit (ns, us, µs, ms, s, m, h), e.g.
// "1m30s"; "0" alone; a bare number is seconds (meshadapt-load's older form). Negative, empty, unitless
// parts after the first, unknown units and results past 100 years are INVALID_ARGUMENT naming `option`.
absl::StatusOr<double> ParseGoDuration(absl::string_view option, absl::string_view text);

// The shortest Go form of whole nanoseconds: "1m30s", "500ms", "0s".
std::string FormatGoDuration(double seconds);

}  // namespace meshadapt::load

#endif  // MESHADAPT_CLIENTS_LOAD_GO_DURATION_H_
