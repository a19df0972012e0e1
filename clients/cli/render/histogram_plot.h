// SPDX-License-Identifier: Apache-2.0
// `meshadapt coarsen --report-plot`: the scaled-Jacobian histogram of the input and of the output.
#ifndef MESHADAPT_CLIENTS_CLI_RENDER_HISTOGRAM_PLOT_H_
#define MESHADAPT_CLIENTS_CLI_RENDER_HISTOGRAM_PLOT_H_

#include <string>
#include <vector>

#include "absl/status/status.h"

namespace meshadapt::render {

struct Series {
  std::string label;           // "before (9892 cells)"
  std::vector<double> values;  // one scaled Jacobian per cell
};

// Bins of width 0.05 from the lowest value (rounded down to a bin edge, at most 0.95) to 1, one bar per
// series per bin side by side, a legend, x axis "scaled Jacobian", y axis "cells". .png, .svg or .pdf.
absl::Status DrawHistogramPlot(const std::string& path, int width, int height, const std::vector<Series>& series);

}  // namespace meshadapt::render

#endif  // MESHADAPT_CLIENTS_CLI_RENDER_HISTOGRAM_PLOT_H_
