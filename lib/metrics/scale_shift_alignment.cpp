#include "metrics/scale_shift_alignment.h"

#include <cmath>

#include "metrics/compensated_sum.h"
#include "metrics/error.h"
#include "metrics/valid_depth.h"

namespace hdc::metrics {
std::optional<ScaleShift> fit_scale_shift(const cv::Mat& prediction, const cv::Mat& gt,
                                          const cv::Mat& set) {
  if (prediction.type() != CV_32FC1 || gt.type() != CV_32FC1 || set.type() != CV_8UC1 ||
      prediction.size() != gt.size() || gt.size() != set.size())
    throw MetricsError("fit_scale_shift: needs CV_32FC1 depths and a CV_8UC1 set of one size");
  // Two passes: means first, then centred second moments (no cancellation at depths ~1 m).
  CompensatedSum sd, sg;
  std::uint64_t n = 0;
  for (int v = 0; v < set.rows; ++v) {
    const auto* m = set.ptr<std::uint8_t>(v);
    const auto* d = prediction.ptr<float>(v);
    const auto* g = gt.ptr<float>(v);
    for (int u = 0; u < set.cols; ++u) {
      if (m[u] == 0 || !valid_depth(d[u]) || !valid_depth(g[u])) continue;
      sd.add(d[u]);
      sg.add(g[u]);
      ++n;
    }
  }
  if (n < 2) return std::nullopt;
  const double md = sd.value() / static_cast<double>(n), mg = sg.value() / static_cast<double>(n);
  CompensatedSum cov, var;
  for (int v = 0; v < set.rows; ++v) {
    const auto* m = set.ptr<std::uint8_t>(v);
    const auto* d = prediction.ptr<float>(v);
    const auto* g = gt.ptr<float>(v);
    for (int u = 0; u < set.cols; ++u) {
      if (m[u] == 0 || !valid_depth(d[u]) || !valid_depth(g[u])) continue;
      const double a = d[u] - md;
      cov.add(a * (g[u] - mg));
      var.add(a * a);
    }
  }
  if (!(var.value() > 0.0)) return std::nullopt;
  ScaleShift fit;
  fit.scale = cov.value() / var.value();
  fit.shift = mg - fit.scale * md;
  fit.pixels = n;
  return fit;
}

cv::Mat apply_scale_shift(const cv::Mat& prediction, const ScaleShift& fit) {
  if (prediction.type() != CV_32FC1) throw MetricsError("apply_scale_shift: needs CV_32FC1");
  cv::Mat out = prediction.clone();
  for (int v = 0; v < out.rows; ++v) {
    auto* d = out.ptr<float>(v);
    for (int u = 0; u < out.cols; ++u)
      if (valid_depth(d[u])) d[u] = static_cast<float>(fit.scale * d[u] + fit.shift);
  }
  return out;
}

}  // namespace hdc::metrics
