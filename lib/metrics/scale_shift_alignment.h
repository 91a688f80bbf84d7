// The scale/shift-aligned variant: per frame, the least-squares scale s and shift t that bring
// the prediction closest to the GT (as Marigold's evaluation aligns affine-invariant depth), after
// which the usual metrics are computed on s * d + t. Reported beside the absolute metrics, never
// instead of them: it answers "is the shape right, whatever the scale".
#pragma once

#include <cstdint>
#include <opencv2/core.hpp>
#include <optional>

namespace hdc::metrics {

struct ScaleShift {
  double scale = 1.0;
  double shift = 0.0;        // metres
  std::uint64_t pixels = 0;  // pixels the fit used
};

// Minimises sum (s d + t - g)^2 over the pixels of `set` (CV_8UC1; the protocol's valid-GT set,
// the whole image, as Marigold aligns on its valid mask) where the prediction is valid (finite,
// > 0) and g > 0. Closed form in double with centred sums: s = cov(d, g) / var(d),
// t = mean(g) - s mean(d). nullopt with fewer than 2 pixels or a constant prediction.
std::optional<ScaleShift> fit_scale_shift(const cv::Mat& prediction, const cv::Mat& gt,
                                          const cv::Mat& set);

// s * d + t on every valid prediction pixel; invalid ones (non-finite, <= 0) are kept as they are,
// so they still count as invalid predictions when scored. A result <= 0 is scored as invalid too.
cv::Mat apply_scale_shift(const cv::Mat& prediction, const ScaleShift& fit);

}  // namespace hdc::metrics
