// SPDX-License-Identifier: Apache-2.0
// meshadapt-load's report: ghz's JSON summary fields (times in ns; histogram marks in seconds, as ghz
// writes them) plus cells and bytes per second, and the human summary printed from it.
#ifndef MESHADAPT_CLIENTS_LOAD_LOAD_REPORT_H_
#define MESHADAPT_CLIENTS_LOAD_LOAD_REPORT_H_

#include <ostream>

#include "clients/load/load_runner.h"
#include "nlohmann/json.hpp"

namespace meshadapt::load {

// `options` goes into the report as given (the run's settings, for the record). As in ghz, `average` is
// over every call and fastest, slowest, latencyDistribution and histogram over the OK calls only; `details`
// lists the first million calls ({timestamp, latency, error, status}), as ghz caps it.
nlohmann::ordered_json MakeReport(const LoadResult& result, nlohmann::ordered_json options);

// The summary: counts, times, rates, histogram, latency distribution, status and error distributions.
void PrintSummary(const nlohmann::ordered_json& report, std::ostream& out);

// ghz's -O csv: a header, then one line per call of `details`: "duration (ms),status,error".
void PrintCsv(const nlohmann::ordered_json& report, std::ostream& out);

// -O html: one self-contained page (no script, no external resource) with the summary, the latency
// histogram and the status code distribution drawn as inline SVG bars, and the latency distribution.
void PrintHtml(const nlohmann::ordered_json& report, std::ostream& out);

}  // namespace meshadapt::load

#endif  // MESHADAPT_CLIENTS_LOAD_LOAD_REPORT_H_
