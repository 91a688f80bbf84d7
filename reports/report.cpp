#include "reports/report.h"

#include <cmath>
#include <cstdio>

#include "reports/atomic_file.h"
#include "reports/csv.h"
#include "reports/error.h"
#include "reports/extra_tables.h"
#include "reports/html_report.h"
#include "reports/report_plots.h"
#include "reports/svg_plot.h"
#include "reports/table.h"

namespace hdc::reports {
namespace {

namespace fs = std::filesystem;

std::string number(double value) {
  if (!std::isfinite(value)) return "";
  char buffer[40];
  std::snprintf(buffer, sizeof buffer, "%.6g", value);
  return buffer;
}

void write_table_files(const ComparisonTable& table, const fs::path& out_dir,
                       const std::string& stem) {
  write_file_atomic(out_dir / (stem + ".csv"), table_to_csv(table));
  write_file_atomic(out_dir / (stem + ".md"), table_to_markdown(table));
  write_file_atomic(out_dir / (stem + ".tex"), table_to_latex(table));
  write_file_atomic(out_dir / (stem + ".html"), table_to_html(table));
}

std::vector<std::string> metric_header(std::vector<std::string> head) {
  for (const auto& info : metric_infos()) head.push_back(info.key);
  return head;
}

std::string breakdown_csv(const ReportData& data,
                          const std::vector<std::vector<GroupMetrics>>& groups) {
  std::string out = csv_row(metric_header({"run", "method", "group", "frames"}));
  for (std::size_t r = 0; r < data.runs.size(); ++r) {
    for (const auto& g : groups[r]) {
      std::vector<std::string> cells = {data.runs[r].name(), g.method, g.group,
                                        std::to_string(g.frames)};
      for (double v : g.values) cells.push_back(number(v));
      out += csv_row(cells);
    }
  }
  return out;
}

}  // namespace

void write_report(const std::vector<fs::path>& eval_dirs, const ReportOptions& options,
                  const fs::path& out_dir) {
  if (eval_dirs.empty()) throw ReportsError("report: no evaluation folder given (--from)");
  std::vector<EvalRun> runs;
  for (const auto& dir : eval_dirs) runs.push_back(load_eval_run(dir));
  write_report(std::move(runs), options, out_dir);
}

void write_report(std::vector<EvalRun> runs, const ReportOptions& options,
                  const fs::path& out_dir) {
  if (runs.empty()) throw ReportsError("report: no evaluation given");
  name_runs(runs);
  ReportData data;
  data.bootstrap = options.bootstrap;
  data.max_gallery_images = options.max_gallery_images;
  data.runs = std::move(runs);

  data.tables.push_back(build_comparison_table(data.runs, options.reported));
  if (options.ablation)
    data.tables.push_back(build_ablation_table(data.runs, options.ablation_reported));

  for (const auto& [a, b] : options.pairs) {
    bool found = false;
    for (const auto& run : data.runs) found = found || (run.find_method(a) && run.find_method(b));
    if (!found)
      throw ReportsError("report: no evaluation folder holds both methods of the pair " + a + "," +
                         b);
  }
  for (const auto& run : data.runs) {
    std::vector<MethodIntervals> intervals;
    for (const auto& m : run.methods)
      intervals.push_back(bootstrap_method(run, m.name, options.bootstrap));
    data.intervals.push_back(std::move(intervals));

    std::vector<PairedDifference> paired;
    if (options.pairs.empty()) {
      for (std::size_t i = 0; i < run.methods.size(); ++i)
        for (std::size_t j = i + 1; j < run.methods.size(); ++j)
          paired.push_back(
              paired_difference(run, run.methods[i].name, run.methods[j].name, options.bootstrap));
    } else {
      for (const auto& [a, b] : options.pairs)
        if (run.find_method(a) && run.find_method(b))
          paired.push_back(paired_difference(run, a, b, options.bootstrap));
    }
    data.paired.push_back(std::move(paired));
    data.by_camera.push_back(breakdown(run, GroupBy::Camera));
    data.by_scene_type.push_back(breakdown(run, GroupBy::SceneType));
    data.by_object.push_back(breakdown(run, GroupBy::Object));
  }

  write_table_files(data.tables[0], out_dir, "table_main");
  if (options.ablation) write_table_files(data.tables[1], out_dir, "table_ablation");

  const std::string level = number(options.bootstrap.level);
  std::string intervals = csv_row({"run", "method", "metric", "frames", "estimate", "ci_lo",
                                   "ci_hi", "level", "resamples", "seed"});
  for (std::size_t r = 0; r < data.runs.size(); ++r)
    for (const auto& mi : data.intervals[r])
      for (std::size_t m = 0; m < kMetricCount; ++m)
        intervals += csv_row({data.runs[r].name(), mi.method, metric_infos()[m].key,
                              std::to_string(mi.frames), number(mi.metrics[m].estimate),
                              number(mi.metrics[m].lo), number(mi.metrics[m].hi), level,
                              std::to_string(options.bootstrap.resamples),
                              std::to_string(options.bootstrap.seed)});
  write_file_atomic(out_dir / "intervals.csv", intervals);

  std::string paired = csv_row({"run", "method_a", "method_b", "metric", "frames",
                                "mean_difference_a_minus_b", "ci_lo", "ci_hi", "level"});
  for (std::size_t r = 0; r < data.runs.size(); ++r)
    for (const auto& p : data.paired[r])
      for (std::size_t m = 0; m < kMetricCount; ++m)
        paired += csv_row({data.runs[r].name(), p.method_a, p.method_b, metric_infos()[m].key,
                           std::to_string(p.frames), number(p.difference[m].estimate),
                           number(p.difference[m].lo), number(p.difference[m].hi), level});
  write_file_atomic(out_dir / "paired_differences.csv", paired);

  write_file_atomic(out_dir / "breakdown_camera.csv", breakdown_csv(data, data.by_camera));
  write_file_atomic(out_dir / "breakdown_scene_type.csv", breakdown_csv(data, data.by_scene_type));
  // Header only where no run lists objects (ClearGrasp), so the folder never keeps an old one.
  write_file_atomic(out_dir / "breakdown_object.csv", breakdown_csv(data, data.by_object));

  std::string bins = csv_row(metric_header({"run", "method", "lo", "hi", "pixels"}));
  for (const auto& run : data.runs)
    for (const auto& m : run.methods)
      for (const auto& bin : m.depth_bins) {
        std::vector<std::string> cells = {run.name(), m.name, number(bin.lo), number(bin.hi),
                                          std::to_string(bin.pixels)};
        for (double v : bin.values) cells.push_back(number(v));
        bins += csv_row(cells);
      }
  write_file_atomic(out_dir / "depth_bins.csv", bins);

  // Accounting, extra and aligned metrics, known vs novel objects.
  const ExtraTables extra = build_extra_tables(data.runs);
  data.extra_html = extra.html;
  write_file_atomic(out_dir / "accounting.csv", extra.accounting_csv);
  write_file_atomic(out_dir / "table_extra.csv", extra.extra_csv);
  write_file_atomic(out_dir / "breakdown_known_novel.csv", extra.known_novel_csv);

  // Plots: inline in report.html and as standalone SVG files beside it.
  data.plots = build_report_plots(data.runs, options.ablation ? &data.tables[1] : nullptr);
  for (const auto& plot : data.plots)
    write_file_atomic(out_dir / plot.file, svg_document(plot.svg));

  write_file_atomic(out_dir / "report.html", render_report_html(data));
}

}  // namespace hdc::reports
