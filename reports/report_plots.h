// The report's plots, built from the evaluation folders: per GT-depth-bin RMSE bars per method,
// the delta-threshold accuracy curve (1.00-1.25), the per-frame RMSE distribution per method and
// the ablation's per-metric bars. Each is an inline SVG (reports/svg_plot.h) for report.html and
// the same SVG as a standalone file in the report folder.
#pragma once

#include <string>
#include <vector>

#include "reports/eval_run.h"
#include "reports/table.h"

namespace hdc::reports {

struct Plot {
  std::string file;   // standalone file name, e.g. "plot_delta_curve_eval_a.svg"
  std::string title;  // caption
  std::string svg;    // the <svg> element
};

// Plots for every run (depth bins where summary.json has them; the delta curve from each method's
// summary.json `extra.delta_curve` (--extra-metrics) where present, else through the three tabled thresholds, said so in
// the plot's note; per-frame RMSE from per_frame.csv), then the ablation's per-metric bars when
// `ablation` (build_ablation_table) has measured rows.
std::vector<Plot> build_report_plots(const std::vector<EvalRun>& runs,
                                     const ComparisonTable* ablation = nullptr);

// [A-Za-z0-9._-] kept, anything else -> '-' (for file names derived from run names).
std::string plot_file_stem(const std::string& text);

}  // namespace hdc::reports
