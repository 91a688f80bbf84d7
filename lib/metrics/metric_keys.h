// The six headline metrics as the OUTDIR files name them (summary.json keys, the columns of
// per_frame.csv and summary.csv; docs/formats.md), in the tables' order. One table for the
// writers (runs/output_writer.h) and the readers (reports/eval_run.h, reports/metric_set.h).
#pragma once

#include <array>
#include <cstddef>
#include <string>

#include "metrics/frame_metrics.h"

namespace hdc::metrics {

struct MetricKey {
  const char* key;              // "rmse", "rel", "mae", "d105", "d110", "d125"
  double MetricValues::*field;  // where the value lives
};

inline constexpr std::size_t kMetricCount = 6;
inline constexpr std::array<MetricKey, kMetricCount> kMetricKeys = {
    {{"rmse", &MetricValues::rmse},
     {"rel", &MetricValues::rel},
     {"mae", &MetricValues::mae},
     {"d105", &MetricValues::d105},
     {"d110", &MetricValues::d110},
     {"d125", &MetricValues::d125}}};

// "rmse,rel,mae,d105,d110,d125": the metric columns of the CSV files.
inline std::string metric_columns() {
  std::string columns;
  for (const MetricKey& m : kMetricKeys) columns.append(columns.empty() ? "" : ",").append(m.key);
  return columns;
}

}  // namespace hdc::metrics
