#include "metrics/frame_metrics.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "core/units_mixups.h"
#include "metrics/error.h"

namespace hdc::metrics {

std::optional<MetricValues> metric_values(const PixelSums& s) {
  if (s.pixels == 0) return std::nullopt;
  const double n = static_cast<double>(s.pixels);
  MetricValues v;
  v.rmse = std::sqrt(s.sum_squared_error / n);
  v.rel = s.sum_relative_error / n;
  v.mae = s.sum_absolute_error / n;
  v.d105 = 100.0 * static_cast<double>(s.within_threshold[0]) / n;
  v.d110 = 100.0 * static_cast<double>(s.within_threshold[1]) / n;
  v.d125 = 100.0 * static_cast<double>(s.within_threshold[2]) / n;
  return v;
}

namespace {

struct PixelTerms {
  double squared;
  double absolute;
  double relative;
  std::array<bool, 3> within;
  bool invalid;
};

inline void add_terms(PixelSums& s, const PixelTerms& t) {
  ++s.pixels;
  s.sum_squared_error += t.squared;
  s.sum_absolute_error += t.absolute;
  s.sum_relative_error += t.relative;
  for (int k = 0; k < 3; ++k) s.within_threshold[k] += t.within[k] ? 1 : 0;
  s.invalid_predictions += t.invalid ? 1 : 0;
}

constexpr const char* kAllInvalid = "all-invalid";

// Within 15 % of a mix-up's factor: far outside what any depth model is off by, yet loose
// enough for a noisy prediction in the wrong unit.
constexpr double kUnitsTolerance = 1.15;

std::string units_check(std::vector<float>& gt_over_prediction, std::uint64_t valid_gt) {
  if (valid_gt == 0) return "";
  if (gt_over_prediction.empty()) return kAllInvalid;
  const auto mid = gt_over_prediction.begin() +
                   static_cast<std::ptrdiff_t>(gt_over_prediction.size() / 2);
  std::nth_element(gt_over_prediction.begin(), mid, gt_over_prediction.end());
  const core::UnitsMixUp* m = core::find_units_mixup(*mid, kUnitsTolerance);
  return m ? "x" + core::factor_text(m->factor) : "";
}

}  // namespace

FrameScore score_frame(const cv::Mat& prediction, const ScoringReference& ref,
                       const Protocol& protocol) {
  if (prediction.type() != CV_32FC1) throw MetricsError("score_frame: prediction must be CV_32FC1");
  if (prediction.size() != ref.gt.size()) {
    throw MetricsError("score_frame: prediction is " + std::to_string(prediction.cols) + "x" +
                       std::to_string(prediction.rows) + ", reference is " +
                       std::to_string(ref.gt.cols) + "x" + std::to_string(ref.gt.rows));
  }
  const std::array<double, 3> t = {protocol.thresholds.at(0), protocol.thresholds.at(1),
                                   protocol.thresholds.at(2)};
  const std::vector<double>& edges = protocol.depth_bin_edges;
  const std::size_t bin_count = edges.size() >= 2 ? edges.size() - 1 : 0;
  FrameScore score;
  score.bins.resize(bin_count);
  std::vector<float> gt_over_prediction;  // the units check's ratios
  gt_over_prediction.reserve(static_cast<std::size_t>(prediction.total()));
  for (int y = 0; y < prediction.rows; ++y) {
    const float* p_row = prediction.ptr<float>(y);
    const float* g_row = ref.gt.ptr<float>(y);
    const std::uint8_t* v_row = ref.valid.ptr<std::uint8_t>(y);
    const std::uint8_t* o_row = ref.object.ptr<std::uint8_t>(y);
    for (int x = 0; x < prediction.cols; ++x) {
      if (!v_row[x]) continue;
      const double g = g_row[x];
      double d = p_row[x];
      const bool invalid = !(std::isfinite(d) && d > 0.0);
      if (invalid) d = 0.0;
      const double e = std::fabs(d - g);
      const double ratio =
          invalid ? std::numeric_limits<double>::infinity() : std::max(d / g, g / d);
      const PixelTerms terms{e * e, e, e / g, {ratio < t[0], ratio < t[1], ratio < t[2]}, invalid};
      add_terms(score.whole, terms);
      if (!invalid) gt_over_prediction.push_back(static_cast<float>(g / d));
      if (!o_row[x]) continue;
      add_terms(score.object, terms);
      if (bin_count > 0 && g >= edges.front() && g <= edges.back()) {
        // Bin k holds [edges[k], edges[k+1]); the top edge belongs to the last bin.
        auto it = std::upper_bound(edges.begin(), edges.end(), g);
        std::size_t k = static_cast<std::size_t>(it - edges.begin());
        k = (k == 0) ? 0 : std::min(k - 1, bin_count - 1);
        add_terms(score.bins[k], terms);
      }
    }
  }
  score.units = units_check(gt_over_prediction, score.whole.pixels);
  return score;
}

std::string units_finding_text(const std::string& units) {
  if (units.empty()) return "";
  if (units == kAllInvalid)
    return "no valid prediction where the GT has depth (all 0, NaN or negative: e.g. metres "
           "written as integers)";
  for (const core::UnitsMixUp& m : core::known_units_mixups())
    if (units == "x" + core::factor_text(m.factor))
      return "predictions in " + std::string(m.unit_phrase);
  return units;
}

}  // namespace hdc::metrics
