// Uncertainty and breakdowns of the headline metrics: percentile-bootstrap 95% intervals over
// frames, paired differences between two methods on the same frames, and per-camera /
// per-scene-type / per-GT-depth-bin breakdowns.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "reports/eval_run.h"
#include "reports/metric_set.h"

namespace hdc::reports {

struct BootstrapOptions {
  int resamples = 2000;
  std::uint64_t seed = 20240601;  // std::mt19937_64 seed; same seed, same intervals
  double level = 0.95;
};

struct Interval {
  double estimate = 0.0;  // the statistic on the original sample (the mean)
  double lo = 0.0;
  double hi = 0.0;
};

// Percentile bootstrap of the mean of `values` (resampled with replacement). Throws ReportsError
// for an empty sample, non-finite values or bad options.
Interval bootstrap_mean_ci(std::span<const double> values, const BootstrapOptions& options);

// The six metrics of one method over its scored frames (pixels > 0), all resampled with the same
// frame indices (one resample = one set of frames).
struct MethodIntervals {
  std::string method;
  std::size_t frames = 0;
  std::array<Interval, kMetricCount> metrics{};
};
MethodIntervals bootstrap_method(const EvalRun& run, const std::string& method,
                                 const BootstrapOptions& options);

// Mean of (a - b) over the frames both methods scored, with its bootstrap interval (frames
// resampled in pairs). An interval that excludes 0 means a difference beyond resampling noise.
struct PairedDifference {
  std::string method_a, method_b;
  std::size_t frames = 0;
  std::array<Interval, kMetricCount> difference{};
};
PairedDifference paired_difference(const EvalRun& run, const std::string& method_a,
                                   const std::string& method_b, const BootstrapOptions& options);

// Mean per-frame metrics of one method within groups of frames (frames.csv joined with
// per_frame.csv on frame_id; frames missing from frames.csv count as "unknown").
struct GroupMetrics {
  std::string method;
  std::string group;  // e.g. "d435", "cluttered"
  std::size_t frames = 0;
  MetricValues values{};
};
// By object (TransCG, from the scenes' model_list): a frame counts in the group of every object
// its scene holds; frames listing none are left out (no "unknown" group).
enum class GroupBy { Camera, SceneType, Object };
std::vector<GroupMetrics> breakdown(const EvalRun& run, GroupBy by);

}  // namespace hdc::reports
