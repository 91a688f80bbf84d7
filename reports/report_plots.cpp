#include "reports/report_plots.h"

#include <cctype>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>

#include "core/file_names.h"
#include "reports/svg_plot.h"

namespace hdc::reports {
namespace {

std::string fixed(double v, int decimals) {
  char b[32];
  std::snprintf(b, sizeof b, "%.*f", decimals, v);
  return b;
}

// A method's `delta_curve` ({"thresholds": [...], "percent": [...]}) from summary.json, if any.
bool read_delta_curve(const EvalRun& run, const std::string& method, std::vector<double>& x,
                      std::vector<double>& y) {
  std::ifstream in(run.dir / "summary.json");
  if (!in) return false;
  const auto j = nlohmann::json::parse(in, nullptr, false);
  if (j.is_discarded() || !j.contains("methods") || !j["methods"].contains(method)) return false;
  // Written by --extra-metrics under methods.NAME.extra.delta_curve.
  const auto& method_json = j["methods"][method];
  if (!method_json.contains("extra") || !method_json["extra"].is_object()) return false;
  const auto& m = method_json["extra"];
  if (!m.contains("delta_curve") || !m["delta_curve"].is_object()) return false;
  const auto& c = m["delta_curve"];
  if (!c.contains("thresholds") || !c.contains("percent")) return false;
  x.clear();
  y.clear();
  for (const auto& t : c["thresholds"]) x.push_back(t.is_number() ? t.get<double>() : NAN);
  for (const auto& p : c["percent"]) y.push_back(p.is_number() ? p.get<double>() : NAN);
  return x.size() == y.size() && !x.empty();
}

void add_depth_bins(const EvalRun& run, std::vector<Plot>& plots) {
  const MethodSummary* first = nullptr;
  for (const auto& m : run.methods)
    if (!m.depth_bins.empty()) {
      first = &m;
      break;
    }
  if (!first) return;
  BarChart chart;
  chart.title = run.name() + ": masked RMSE by GT depth bin";
  chart.x_label = "GT depth bin [m]";
  chart.y_label = "RMSE [mm] (pixel-pooled over the bin)";
  for (const auto& bin : first->depth_bins)
    chart.categories.push_back(fixed(bin.lo, 2) + "-" + fixed(bin.hi, 2));
  for (const auto& m : run.methods) {
    BarSeries s{m.name, {}};
    for (std::size_t b = 0; b < chart.categories.size(); ++b)
      s.values.push_back(b < m.depth_bins.size() && m.depth_bins[b].pixels > 0
                             ? m.depth_bins[b].values[0] * 1000.0
                             : NAN);
    chart.series.push_back(std::move(s));
  }
  chart.note = "Bins with no pixel for a method are marked n/a.";
  plots.push_back({"plot_depth_bins_" + plot_file_stem(run.name()) + ".svg", chart.title,
                   render_bar_chart(chart)});
}

void add_delta_curve(const EvalRun& run, std::vector<Plot>& plots) {
  LineChart chart;
  chart.title = run.name() + ": delta-threshold accuracy";
  chart.x_label = "threshold t on max(d/g, g/d)";
  chart.y_label = "masked pixels within t [%]";
  chart.x_min = 1.0;
  chart.x_max = 1.25;
  chart.y_min = 0;
  chart.y_max = 100;
  bool interpolated = false;
  for (const auto& m : run.methods) {
    LineSeries s{m.name, {}, {}};
    if (!read_delta_curve(run, m.name, s.x, s.y)) {
      // No fine curve recorded: the tabled thresholds, and no pixel lies within t = 1.00.
      interpolated = true;
      s.x = {1.0, 1.05, 1.10, 1.25};
      s.y = {0.0, m.metrics[3], m.metrics[4], m.metrics[5]};
    }
    chart.series.push_back(std::move(s));
  }
  chart.note = interpolated
                   ? "Some methods have no delta_curve in summary.json: straight lines "
                     "between t = 1.00 (0 %), 1.05, 1.10 and 1.25."
                   : "Mean over frames of the per-frame percentage, as the tables' deltas.";
  plots.push_back({"plot_delta_curve_" + plot_file_stem(run.name()) + ".svg", chart.title,
                   render_line_chart(chart)});
}

void add_rmse_distribution(const EvalRun& run, std::vector<Plot>& plots) {
  DistributionChart chart;
  chart.title = run.name() + ": per-frame masked RMSE";
  chart.y_label = "RMSE [mm]";
  for (const auto& m : run.methods) {
    Distribution d{m.name, {}};
    for (const auto& row : run.per_frame)
      if (row.method == m.name && row.pixels > 0) d.values.push_back(row.values[0] * 1000.0);
    chart.groups.push_back(std::move(d));
  }
  chart.note = "Frames with an empty mask are left out, as in the headline means.";
  plots.push_back({"plot_rmse_distribution_" + plot_file_stem(run.name()) + ".svg", chart.title,
                   render_distribution_chart(chart)});
}

void add_ablation(const ComparisonTable& table, std::vector<Plot>& plots) {
  std::vector<const TableRow*> rows;
  for (const auto& section : table.sections)
    if (section.origin == RowOrigin::Measured)
      for (const auto& row : section.rows) rows.push_back(&row);
  if (rows.empty()) return;
  for (std::size_t k = 0; k < kMetricCount; ++k) {
    const auto& info = metric_infos()[k];
    const bool percent = k >= 3;
    const bool length = k == 0 || k == 2;
    BarChart chart;
    chart.title = std::string("Ablation: ") + info.label;
    chart.x_label = "variant (SMFM / BTMFM)";
    chart.y_label = std::string(info.label) +
                    (percent  ? " [%]"
                     : length ? " [mm]"
                              : " [unitless]") +
                    (info.lower_is_better ? ", lower is better" : ", higher is better");
    chart.categories = {info.label};
    for (const auto* row : rows) {
      std::string name = row->method;
      if (row->smfm && row->btmfm)
        name += std::string(" (") + (*row->smfm ? "S" : "-") + (*row->btmfm ? "B" : "-") + ")";
      chart.series.push_back({name, {length ? row->values[k] * 1000.0 : row->values[k]}});
    }
    chart.note = "Measured rows of the ablation table (S = SMFM, B = BTMFM).";
    plots.push_back(
        {std::string("plot_ablation_") + info.key + ".svg", chart.title, render_bar_chart(chart)});
  }
}

}  // namespace

std::string plot_file_stem(const std::string& text) {
  return core::file_name_part(text, '-', "run");
}

std::vector<Plot> build_report_plots(const std::vector<EvalRun>& runs,
                                     const ComparisonTable* ablation) {
  std::vector<Plot> plots;
  for (const auto& run : runs) {
    add_depth_bins(run, plots);
    add_delta_curve(run, plots);
    add_rmse_distribution(run, plots);
  }
  if (ablation) add_ablation(*ablation, plots);
  return plots;
}

}  // namespace hdc::reports
