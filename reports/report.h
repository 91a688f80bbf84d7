// A whole report from one or more evaluation folders: the comparison (and ablation) tables in
// CSV / Markdown / LaTeX / HTML, bootstrap intervals, paired differences, breakdowns by camera,
// scene type and GT depth bin, and the self-contained report.html.
#pragma once

#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "reports/eval_run.h"
#include "reports/statistics.h"

namespace hdc::reports {

struct ReportOptions {
  // Paper rows shown beside the measured ones: "" (none), "transcg" (Table I) or
  // "cleargrasp_real" (Table II).
  std::string reported;
  bool ablation = false;          // also write the Table III layout
  bool ablation_reported = true;  // ... with the paper's ablation rows
  BootstrapOptions bootstrap;
  // Method pairs (a, b) for paired differences a - b; empty = every pair of methods in each run.
  std::vector<std::pair<std::string, std::string>> pairs;
  // At most this many error-map PNGs (from <eval dir>/error_maps/) embedded in report.html.
  std::size_t max_gallery_images = 200;
};

// Reads every eval dir (throws ReportsError naming the file at fault) and writes into out_dir
// (created if missing; every file atomically):
//   table_main.{csv,md,tex,html}, table_ablation.{csv,md,tex,html} (with options.ablation),
//   intervals.csv, paired_differences.csv, breakdown_camera.csv, breakdown_scene_type.csv,
//   breakdown_object.csv (TransCG objects; header only where no run lists any),
//   depth_bins.csv, report.html, and the plots of report.html as standalone SVGs
//   (plot_*.svg, reports/report_plots.h), accounting.csv, table_extra.csv and
//   breakdown_known_novel.csv (reports/extra_tables.h).
// out_dir may be one of the eval dirs (the main job writes its report into its own OUTDIR).
void write_report(const std::vector<std::filesystem::path>& eval_dirs, const ReportOptions& options,
                  const std::filesystem::path& out_dir);
// The same from evaluations already in memory (make_eval_run: the job that scored them).
void write_report(std::vector<EvalRun> runs, const ReportOptions& options,
                  const std::filesystem::path& out_dir);

}  // namespace hdc::reports
