// SPDX-License-Identifier: Apache-2.0
// meshadapt-load -O html: the report as one page a browser opens offline: the latency histogram and the
// status code distribution are inline SVG bar charts (no script, no CDN), the figures are tables.
#include <algorithm>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "clients/load/load_report.h"

namespace meshadapt::load {
namespace {

std::string Escape(const std::string& text) {
  std::string out;
  for (char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

std::string Ms(double ns) { return absl::StrFormat("%.2f ms", ns / 1e6); }

struct Bar {
  std::string label;  // under the bar
  int64_t count;
  std::string css_class;
};

// A vertical bar chart: one <rect> per bar, its height proportional to the count, the count above it and
// the label below.
std::string BarChart(const std::vector<Bar>& bars, const std::string& title, const std::string& x_axis) {
  constexpr int kBarWidth = 56, kGap = 12, kHeight = 220, kTop = 30, kBottom = 50, kLeft = 20;
  const int width = kLeft * 2 + static_cast<int>(bars.size()) * (kBarWidth + kGap);
  int64_t most = 1;
  for (const Bar& b : bars) most = std::max(most, b.count);
  std::string svg = absl::StrFormat(
      "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"%d\" height=\"%d\" role=\"img\" aria-label=\"%s\">\n"
      "<title>%s</title>\n<line x1=\"%d\" y1=\"%d\" x2=\"%d\" y2=\"%d\" stroke=\"#444\"/>\n",
      width, kTop + kHeight + kBottom, Escape(title), Escape(title), kLeft, kTop + kHeight, width - kLeft,
      kTop + kHeight);
  for (size_t i = 0; i < bars.size(); ++i) {
    const int x = kLeft + kGap / 2 + static_cast<int>(i) * (kBarWidth + kGap);
    const double h = static_cast<double>(kHeight) * static_cast<double>(bars[i].count) / static_cast<double>(most);
    const double y = kTop + kHeight - h;
    absl::StrAppendFormat(&svg,
                          "<rect class=\"%s\" x=\"%d\" y=\"%.1f\" width=\"%d\" height=\"%.1f\"><title>%s: %d</title>"
                          "</rect>\n<text x=\"%d\" y=\"%.1f\" class=\"count\">%d</text>\n"
                          "<text x=\"%d\" y=\"%d\" class=\"label\">%s</text>\n",
                          bars[i].css_class, x, y, kBarWidth, h, Escape(bars[i].label), bars[i].count, x + kBarWidth / 2,
                          y - 6, bars[i].count, x + kBarWidth / 2, kTop + kHeight + 18, Escape(bars[i].label));
  }
  absl::StrAppendFormat(&svg, "<text x=\"%d\" y=\"%d\" class=\"axis\">%s</text>\n</svg>\n", width / 2,
                        kTop + kHeight + 42, Escape(x_axis));
  return svg;
}

}  // namespace

void PrintHtml(const nlohmann::ordered_json& r, std::ostream& out) {
  out << "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
         "<title>meshadapt-load report</title>\n<style>\n"
         "body{font-family:sans-serif;margin:2em;color:#222}table{border-collapse:collapse;margin:1em 0}"
         "td,th{border:1px solid #ccc;padding:4px 10px;text-align:left}"
         "rect.hist-bar{fill:#3b7dd8}rect.status-bar{fill:#2e9e5b}rect.status-bar.error{fill:#d04a3a}"
         "text{font-size:12px;text-anchor:middle}text.axis{font-size:13px}\n"
         "</style>\n</head>\n<body>\n<h1>meshadapt-load report</h1>\n";
  out << absl::StrFormat("<p>%s &middot; %s &middot; end: %s</p>\n",
                         Escape(r["options"].value("host", std::string())), Escape(r["date"].get<std::string>()),
                         Escape(r["endReason"].get<std::string>()));
  out << "<h2>Summary</h2>\n<table>\n";
  auto row = [&out](const std::string& name, const std::string& value) {
    out << "<tr><th>" << Escape(name) << "</th><td>" << Escape(value) << "</td></tr>\n";
  };
  row("Count", absl::StrCat(r["count"].get<int64_t>()));
  row("Total", Ms(static_cast<double>(r["total"].get<int64_t>())));
  row("Slowest", Ms(static_cast<double>(r["slowest"].get<int64_t>())));
  row("Fastest", Ms(static_cast<double>(r["fastest"].get<int64_t>())));
  row("Average", Ms(static_cast<double>(r["average"].get<int64_t>())));
  row("Requests/sec", absl::StrFormat("%.2f", r["rps"].get<double>()));
  row("Cells/sec", absl::StrFormat("%.0f", r["cellsPerSecond"].get<double>()));
  out << "</table>\n";

  out << "<h2>Response time histogram (OK calls)</h2>\n";
  std::vector<Bar> histogram;
  for (const auto& h : r["histogram"]) {
    histogram.push_back(
        {absl::StrFormat("%.2f", h["mark"].get<double>() * 1e3), h["count"].get<int64_t>(), "hist-bar"});
  }
  if (histogram.empty()) {
    out << "<p>No OK calls.</p>\n";
  } else {
    out << BarChart(histogram, "Response time histogram", "latency (ms), bucket upper mark");
  }

  out << "<h2>Status code distribution</h2>\n";
  std::vector<Bar> codes;
  for (const auto& [code, n] : r["statusCodeDistribution"].items()) {
    codes.push_back({code, n.get<int64_t>(), code == "OK" ? "status-bar" : "status-bar error"});
  }
  if (codes.empty()) {
    out << "<p>No finished calls.</p>\n";
  } else {
    out << BarChart(codes, "Status code distribution", "status code");
  }

  if (!r["latencyDistribution"].empty()) {
    out << "<h2>Latency distribution (OK calls)</h2>\n<table>\n<tr><th>percentile</th><th>latency</th></tr>\n";
    for (const auto& l : r["latencyDistribution"]) {
      out << absl::StrFormat("<tr><td>%d %%</td><td>%s</td></tr>\n", l["percentage"].get<int>(),
                             Ms(static_cast<double>(l["latency"].get<int64_t>())));
    }
    out << "</table>\n";
  }
  if (!r["errorDistribution"].empty()) {
    out << "<h2>Error distribution</h2>\n<table>\n<tr><th>calls</th><th>error</th></tr>\n";
    for (const auto& [error, n] : r["errorDistribution"].items()) {
      out << absl::StrFormat("<tr><td>%d</td><td>%s</td></tr>\n", n.get<int64_t>(), Escape(error));
    }
    out << "</table>\n";
  }
  out << "</body>\n</html>\n";
}

}  // namespace meshadapt::load
