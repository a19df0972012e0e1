// SPDX-License-Identifier: Apache-2.0
// spdlog setup and structured log lines: key=value text or one JSON object per line.
#ifndef MESHADAPT_SERVER_LOGGING_H_
#define MESHADAPT_SERVER_LOGGING_H_

#include <string>
#include <utility>
#include <variant>
#include <vector>

#include "server/server_options.h"
#include "spdlog/spdlog.h"

namespace meshadapt::server {

// Sends the default spdlog logger to stderr in `format`. Safe to call again (tests).
void InitLogging(LogFormat format);

using LogValue = std::variant<std::string, double, int64_t, bool>;
using LogFields = std::vector<std::pair<std::string, LogValue>>;

// One line: `event key=value ...` (text) or {"ts":..., "level":..., "event":..., key: value, ...} (JSON).
void LogEvent(spdlog::level::level_enum level, const std::string& event, const LogFields& fields);

}  // namespace meshadapt::server

#endif  // MESHADAPT_SERVER_LOGGING_H_
