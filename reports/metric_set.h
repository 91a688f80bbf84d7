// The six headline metrics of the paper's tables, in table order, with how each is printed.
#pragma once

#include <array>
#include <cstddef>
#include <string>

namespace hdc::reports {

inline constexpr std::size_t kMetricCount = 6;
using MetricValues = std::array<double, kMetricCount>;  // NaN = not available

struct MetricInfo {
  const char* key;       // OUTDIR key: "rmse", "rel", "mae", "d105", "d110", "d125"
  const char* label;     // plain-text label: "RMSE", "delta1.05", ...
  const char* markdown;  // "RMSE ↓", "δ1.05 ↑"
  const char* latex;     // "RMSE $\downarrow$", "$\delta_{1.05}$ $\uparrow$"
  bool lower_is_better;  // errors down, deltas up
  int decimals;          // as printed in the paper: 3 for RMSE/REL/MAE, 2 for percentages
};

const std::array<MetricInfo, kMetricCount>& metric_infos();

// The value printed at the metric's paper precision ("0.012", "92.70"); "n/a" for NaN.
std::string format_metric(double value, std::size_t metric_index);

}  // namespace hdc::reports
