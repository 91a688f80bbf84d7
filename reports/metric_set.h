// The six headline metrics of the paper's tables, in table order, with how each is printed. The
// keys and their order are the OUTDIR files' (metrics::kMetricKeys, metrics/metric_keys.h).
#pragma once

#include <array>
#include <cstddef>
#include <optional>
#include <string>

#include "metrics/metric_keys.h"

namespace hdc::reports {

inline constexpr std::size_t kMetricCount = metrics::kMetricCount;
using MetricValues = std::array<double, kMetricCount>;  // NaN = not available

struct MetricInfo {
  const char* key;       // OUTDIR key: metrics::kMetricKeys[i].key ("rmse", ..., "d125")
  const char* label;     // plain-text label: "RMSE", "delta1.05", ...
  const char* markdown;  // "RMSE ↓", "δ1.05 ↑"
  const char* latex;     // "RMSE $\downarrow$", "$\delta_{1.05}$ $\uparrow$"
  bool lower_is_better;  // errors down, deltas up
  int decimals;          // as printed in the paper: 3 for RMSE/REL/MAE, 2 for percentages
};

const std::array<MetricInfo, kMetricCount>& metric_infos();

// The values in table order; all NaN for nullopt (a set without a frame).
MetricValues metric_array(const std::optional<metrics::MetricValues>& values);

// The value printed at the metric's paper precision ("0.012", "92.70"); "n/a" for NaN.
std::string format_metric(double value, std::size_t metric_index);

}  // namespace hdc::reports
