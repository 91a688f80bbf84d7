// Per-frame depth metrics: RMSE, REL, MAE and the delta thresholds over a pixel set.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <vector>

#include <opencv2/core.hpp>

#include "metrics/protocol.h"
#include "metrics/scoring_reference.h"

namespace hdc::metrics {

// Sufficient statistics of one pixel set of one frame (d = prediction, g = GT > 0):
// sum of (d-g)^2, |d-g|, |d-g|/g, and the number of pixels with max(d/g, g/d) < threshold[k].
// A prediction that is non-finite or <= 0 is scored as d = 0: its error is g, its relative
// error 1, and it is outside every threshold (counted in invalid_predictions as well). So a
// failed prediction always costs, and no NaN or Inf ever reaches a metric.
struct PixelSums {
  std::uint64_t pixels = 0;
  double sum_squared_error = 0.0;
  double sum_absolute_error = 0.0;
  double sum_relative_error = 0.0;
  std::array<std::uint64_t, 3> within_threshold = {0, 0, 0};
  std::uint64_t invalid_predictions = 0;
};

// The six headline numbers. Deltas are percentages (0..100).
struct MetricValues {
  double rmse = 0.0;
  double rel = 0.0;
  double mae = 0.0;
  double d105 = 0.0;
  double d110 = 0.0;
  double d125 = 0.0;
};

// RMSE = sqrt(sum_sq / n), REL = sum_rel / n, MAE = sum_abs / n, delta = 100 * within / n;
// nullopt for an empty set (the caller decides what an empty set means).
std::optional<MetricValues> metric_values(const PixelSums& sums);

struct FrameScore {
  PixelSums object;             // M = object mask AND valid GT (the tables' "masked" metrics)
  PixelSums whole;              // M = valid GT
  std::vector<PixelSums> bins;  // object set split by GT depth (protocol.depth_bin_edges)
  // The units sanity check (never changes a number): "" where the prediction looks like metres;
  // "x0.001", "x1000", "x0.25", "x4" where the median GT / prediction over the valid-GT pixels
  // with a valid prediction is within 15 % of a known units mix-up (core/units_mixups.h); e.g.
  // "x0.001" = predictions in millimetres; "all-invalid" where GT has pixels but no prediction
  // there is valid (all 0, NaN or negative: e.g. metres written into a uint16 PNG).
  std::string units;
};

// What a FrameScore::units finding means, in words ("predictions in millimetres, GT in
// metres"); "" for "".
std::string units_finding_text(const std::string& units);

// Scores a prediction already at scoring size (prediction_at_scoring_size) against the prepared
// reference. Pixels are visited in row-major order and summed in double, so the result is a pure
// function of the inputs.
FrameScore score_frame(const cv::Mat& prediction, const ScoringReference& reference,
                       const Protocol& protocol);

}  // namespace hdc::metrics
