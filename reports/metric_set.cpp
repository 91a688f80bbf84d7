#include "reports/metric_set.h"

#include <cmath>
#include <cstdio>
#include <limits>

namespace hdc::reports {

const std::array<MetricInfo, kMetricCount>& metric_infos() {
  using metrics::kMetricKeys;
  static const std::array<MetricInfo, kMetricCount> infos = {{
      {kMetricKeys[0].key, "RMSE", "RMSE ↓", "RMSE $\\downarrow$", true, 3},
      {kMetricKeys[1].key, "REL", "REL ↓", "REL $\\downarrow$", true, 3},
      {kMetricKeys[2].key, "MAE", "MAE ↓", "MAE $\\downarrow$", true, 3},
      {kMetricKeys[3].key, "delta1.05", "δ1.05 ↑", "$\\delta_{1.05}$ $\\uparrow$", false, 2},
      {kMetricKeys[4].key, "delta1.10", "δ1.10 ↑", "$\\delta_{1.10}$ $\\uparrow$", false, 2},
      {kMetricKeys[5].key, "delta1.25", "δ1.25 ↑", "$\\delta_{1.25}$ $\\uparrow$", false, 2},
  }};
  return infos;
}

MetricValues metric_array(const std::optional<metrics::MetricValues>& values) {
  MetricValues out;
  out.fill(std::numeric_limits<double>::quiet_NaN());
  if (!values) return out;
  for (std::size_t m = 0; m < kMetricCount; ++m) out[m] = (*values).*metrics::kMetricKeys[m].field;
  return out;
}

std::string format_metric(double value, std::size_t metric_index) {
  if (!std::isfinite(value)) return "n/a";
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.*f", metric_infos()[metric_index].decimals, value);
  std::string text = buffer;
  if (text.find_first_not_of("-0.") == std::string::npos && text[0] == '-') text.erase(0, 1);
  return text;
}

}  // namespace hdc::reports
