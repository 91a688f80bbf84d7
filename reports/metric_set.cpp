#include "reports/metric_set.h"

#include <cmath>
#include <cstdio>

namespace hdc::reports {

const std::array<MetricInfo, kMetricCount>& metric_infos() {
  static const std::array<MetricInfo, kMetricCount> infos = {{
      {"rmse", "RMSE", "RMSE ↓", "RMSE $\\downarrow$", true, 3},
      {"rel", "REL", "REL ↓", "REL $\\downarrow$", true, 3},
      {"mae", "MAE", "MAE ↓", "MAE $\\downarrow$", true, 3},
      {"d105", "delta1.05", "δ1.05 ↑", "$\\delta_{1.05}$ $\\uparrow$", false, 2},
      {"d110", "delta1.10", "δ1.10 ↑", "$\\delta_{1.10}$ $\\uparrow$", false, 2},
      {"d125", "delta1.25", "δ1.25 ↑", "$\\delta_{1.25}$ $\\uparrow$", false, 2},
  }};
  return infos;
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
