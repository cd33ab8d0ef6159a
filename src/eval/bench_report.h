// The bench's results and their reports (selective bench; docs/benchmarks.md): one row per
// strategy and scene, the CSV, the Markdown tables and an SVG plot of error against time per
// metric. No rendering here: the command (src/app/cmd_bench.cpp) makes the rows.
#pragma once

#include <cmath>
#include <string>
#include <vector>

#include "eval/image_metrics.h"

namespace sel::eval {

// One strategy's render of one scene.
struct Row {
  std::string scene, strategy;
  std::string family;  // the plot's line: uniform, selective, adaptive, hybrid
  double budget = 0;   // the requested mean spp (0: none)
  double mean_spp = 0;
  double snapshot_s = 0, map_s = 0, allocation_s = 0, pilot_s = 0, trace_s = 0, denoise_s = 0;
  double total_s() const {
    return snapshot_s + map_s + allocation_s + pilot_s + trace_s + denoise_s;
  }
  ImageErrors e;
  // RMSE of display luma over the most salient quarter of the reference's map (salient_rmse);
  // NaN when the map is 0 everywhere, as e.weighted.
  double salient = std::nan("");
  // uniform 16 only: the fewest samples with which any allocation could match its weighted
  // error, as a fraction of its own (equal_error_fraction); NaN on other rows.
  EqualErrorFraction equal{std::nan(""), std::nan("")};
};

struct Metric {
  const char* name;    // CSV column and file name
  const char* label;   // axis label
  bool log_scale;
  double (*value)(const Row&);
};

extern const Metric kMetrics[6];

// What the Markdown report's header says of the run.
struct ReportSetup {
  int width = 0, height = 0;
  int reference_spp = 0;
  int budget_max_spp = 16;
  bool sqrt_curve = false;  // the budget renders' curve: square root, else linear
};

// The row `strategy` of `scene`, or null.
const Row* find_row(const std::vector<Row>& rows, const std::string& scene,
                    const std::string& strategy);
// A budget's weighted RMSE over uniform's at the same mean spp (equal work), NaN for rows
// without a budget or without that uniform row.
double weighted_vs_uniform(const std::vector<Row>& rows, const Row& r);
std::string csv(const std::vector<Row>& rows);
std::string markdown(const std::vector<Row>& rows, const std::vector<std::string>& scenes,
                     const ReportSetup& s);
// The plot of metric m against time for one scene, one line per family.
std::string svg(const std::vector<Row>& rows, const std::string& scene, const Metric& m);

}  // namespace sel::eval
