// SPDX-License-Identifier: Apache-2.0
#include "server/logging.h"

#include <atomic>
#include <memory>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "nlohmann/json.hpp"
#include "spdlog/sinks/stdout_sinks.h"

namespace meshadapt::server {
namespace {

std::atomic<LogFormat> g_format{LogFormat::kText};

std::string TextValue(const LogValue& value) {
  if (const auto* s = std::get_if<std::string>(&value)) {
    // Quoted only when needed, so lines stay greppable.
    if (!s->empty() && s->find_first_of(" \"=\t\n") == std::string::npos) return *s;
    return nlohmann::json(*s).dump();
  }
  if (const auto* d = std::get_if<double>(&value)) return absl::StrFormat("%.3f", *d);
  if (const auto* i = std::get_if<int64_t>(&value)) return absl::StrCat(*i);
  return std::get<bool>(value) ? "true" : "false";
}

}  // namespace

void InitLogging(LogFormat format) {
  g_format = format;
  auto logger = std::make_shared<spdlog::logger>("meshadapt", std::make_shared<spdlog::sinks::stderr_sink_mt>());
  if (format == LogFormat::kJson) {
    // The message is the object's members; time and level come from spdlog, in UTC.
    logger->set_pattern(R"({"ts":"%Y-%m-%dT%H:%M:%S.%fZ","level":"%l",%v})", spdlog::pattern_time_type::utc);
  } else {
    logger->set_pattern("%Y-%m-%dT%H:%M:%S.%e %L %v");
  }
  logger->flush_on(spdlog::level::info);
  spdlog::set_default_logger(std::move(logger));
}

void LogEvent(spdlog::level::level_enum level, const std::string& event, const LogFields& fields) {
  if (!spdlog::default_logger_raw()->should_log(level)) return;
  if (g_format == LogFormat::kJson) {
    nlohmann::ordered_json j;
    j["event"] = event;
    for (const auto& field : fields) {
      const std::string& key = field.first;  // a plain name: clang 14 cannot capture structured bindings
      std::visit([&j, &key](const auto& v) { j[key] = v; }, field.second);
    }
    std::string text = j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
    spdlog::log(level, "{}", text.substr(1, text.size() - 2));
    return;
  }
  std::string line = event;
  for (const auto& [key, value] : fields) absl::StrAppend(&line, " ", key, "=", TextValue(value));
  spdlog::log(level, "{}", line);
}

}  // namespace meshadapt::server
