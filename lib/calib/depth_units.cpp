#include "calib/depth_units.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <vector>

#include "calib/error.h"
#include "calib/option_checks.h"
#include "core/units_mixups.h"

namespace hdc::calib {
namespace {

bool has_depth(float d) { return std::isfinite(d) && d > 0.0f; }

double median_of(std::vector<double>& v) {
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

std::string four_significant(double v) {
  std::ostringstream s;
  s.precision(4);
  s << v;
  return s.str();
}

}  // namespace

cv::Mat usable_depth_region(const cv::Mat& mask, const cv::Size& size, int dilation_px) {
  if (mask.empty()) return cv::Mat(size, CV_8UC1, cv::Scalar(255));
  cv::Mat excluded = mask > 0;
  if (dilation_px > 0) {
    const int k = 2 * dilation_px + 1;
    cv::dilate(excluded, excluded, cv::getStructuringElement(cv::MORPH_ELLIPSE, {k, k}));
  }
  return excluded == 0;
}

std::string DepthUnitsOptions::invalid_reason() const {
  // A ratio bound below 1 would flag every frame (|ln ratio| <= ln bound never holds).
  return first_reason(
      {at_least("min_pixels", min_pixels, 1, "one pixel at least"),
       at_least("mask_dilation_px", mask_dilation_px, 0, "0 leaves the mask as it is"),
       at_least("units_ratio", units_ratio, 1.0, "a ratio of 1 is no units error"),
       at_least("snap_ratio", snap_ratio, 1.0, "1 snaps only to the exact factor")});
}

DepthUnits check_depth_units(const cv::Mat& raw, const cv::Mat& gt, const cv::Mat& mask,
                             const DepthUnitsOptions& options) {
  if (raw.type() != CV_32FC1 || gt.type() != CV_32FC1 || raw.size() != gt.size() ||
      (!mask.empty() && (mask.type() != CV_8UC1 || mask.size() != raw.size()))) {
    throw CalibError("depth units: raw/GT must be CV_32FC1 of one size, the mask CV_8UC1 there");
  }
  if (const std::string reason = options.invalid_reason(); !reason.empty())
    throw CalibError("depth units options: " + reason);
  DepthUnits result;
  const cv::Mat usable = usable_depth_region(mask, raw.size(), options.mask_dilation_px);
  std::vector<double> log_ratio, gt_values;
  log_ratio.reserve(static_cast<std::size_t>(raw.total()) / 2);
  gt_values.reserve(static_cast<std::size_t>(raw.total()) / 2);
  for (int y = 0; y < raw.rows; ++y) {
    const float* r = raw.ptr<float>(y);
    const float* g = gt.ptr<float>(y);
    const unsigned char* u = usable.ptr<unsigned char>(y);
    for (int x = 0; x < raw.cols; ++x) {
      if (u[x] && has_depth(r[x]) && has_depth(g[x])) {
        log_ratio.push_back(std::log(static_cast<double>(g[x]) / r[x]));
        gt_values.push_back(g[x]);
      }
    }
  }
  result.pixels = static_cast<int>(log_ratio.size());
  if (result.pixels < options.min_pixels) {
    result.reason = "only " + std::to_string(result.pixels) +
                    " pixels have depth in both raw and GT outside the mask";
    return result;
  }
  // Medians in log space: robust to the few pixels where raw and GT see different surfaces
  // (edges, leftovers of transparent objects, motion between the captures).
  const double centre = median_of(log_ratio);
  result.gt_median = median_of(gt_values);
  for (double& v : log_ratio) v = std::abs(v - centre);
  result.spread = median_of(log_ratio);
  result.ratio = std::exp(centre);
  result.status = CheckStatus::ok;
  if (std::abs(centre) <= std::log(options.units_ratio)) return result;

  result.finding = true;
  result.factor = result.ratio;
  result.cause = "other";
  result.description = "x" + four_significant(result.ratio) +
                       ": GT / raw depth ratio far from 1 (not a " + "known units mix-up)";
  if (const core::UnitsMixUp* known = core::find_units_mixup(result.ratio, options.snap_ratio)) {
    result.factor = known->factor;
    result.cause = std::string(known->cause);
    result.description = "x" + four_significant(known->factor) + " (measured " +
                         four_significant(result.ratio) + "): raw depth in " +
                         std::string(known->unit_phrase);
  }
  return result;
}

}  // namespace hdc::calib
