// SPDX-License-Identifier: Apache-2.0
#include "clients/load/go_duration.h"

#include <cmath>
#include <cstdint>

#include "absl/strings/ascii.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"

namespace meshadapt::load {
namespace {

// Seconds per unit, longest spelling first where one is a prefix of another ("ms" before "m").
struct Unit {
  absl::string_view name;
  double seconds;
};
constexpr Unit kUnits[] = {{"ns", 1e-9}, {"us", 1e-6}, {"\xC2\xB5s", 1e-6}, {"\xCE\xBCs", 1e-6},
                           {"ms", 1e-3}, {"s", 1},     {"m", 60},           {"h", 3600}};
constexpr double kMaxSeconds = 100.0 * 365 * 24 * 3600;

}  // namespace

absl::StatusOr<double> ParseGoDuration(absl::string_view option, absl::string_view text) {
  const absl::string_view original = text;
  auto bad = [&](absl::string_view why) {
    return absl::InvalidArgumentError(absl::StrCat(option, ": '", original, "' is not a duration (", why,
                                                   "; e.g. 10s, 1m30s, 500ms)"));
  };
  text = absl::StripAsciiWhitespace(text);
  if (text.empty()) return bad("empty");
  if (text.front() == '-') return bad("negative");
  if (text.front() == '+') text.remove_prefix(1);
  double total = 0;
  bool first = true;
  while (!text.empty()) {
    size_t n = 0;
    while (n < text.size() && (absl::ascii_isdigit(static_cast<unsigned char>(text[n])) || text[n] == '.')) ++n;
    double value;
    if (n == 0 || !absl::SimpleAtod(text.substr(0, n), &value) || !std::isfinite(value)) return bad("no number");
    text.remove_prefix(n);
    if (text.empty()) {
      if (!first) return bad("missing unit");
      total = value;  // "0", or a bare number of seconds
      break;
    }
    const Unit* unit = nullptr;
    for (const Unit& u : kUnits) {
      if (text.substr(0, u.name.size()) == u.name) {
        unit = &u;
        break;
      }
    }
    if (unit == nullptr) return bad(absl::StrCat("unknown unit '", text, "'"));
    text.remove_prefix(unit->name.size());
    total += value * unit->seconds;
    first = false;
  }
  if (!(total <= kMaxSeconds)) return bad("over 100 years");
  return total;
}

std::string FormatGoDuration(double seconds) {
  int64_t ns = std::llround(seconds * 1e9);
  if (ns == 0) return "0s";
  if (ns < 1000) return absl::StrCat(ns, "ns");
  if (ns < 1000000) return absl::StrFormat("%gus", static_cast<double>(ns) / 1e3);
  if (ns < 1000000000) return absl::StrFormat("%gms", static_cast<double>(ns) / 1e6);
  std::string out;
  const int64_t h = ns / 3600000000000, m = ns / 60000000000 % 60;
  if (h > 0) absl::StrAppend(&out, h, "h");
  if (h > 0 || m > 0) absl::StrAppend(&out, m, "m");
  absl::StrAppend(&out, absl::StrFormat("%gs", static_cast<double>(ns % 60000000000) / 1e9));
  return out;
}

}  // namespace meshadapt::load
