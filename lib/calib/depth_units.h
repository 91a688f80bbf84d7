// Depth units check, run before any geometric fit: the robust ratio of GT to raw depth over the
// pixels valid in both (outside the dilated object mask). A ratio far from 1 is a units error of
// its own (raw in millimetres and GT in metres, TransCG's L515 quarter-millimetre scale read as
// D435 millimetres, ...), whatever a geometric fit would say; the fit then runs on the raw depth
// multiplied by `factor`, so the rest of the frame is still checked.
#pragma once

#include <opencv2/core.hpp>
#include <string>

#include "calib/check_status.h"

namespace hdc::calib {

struct DepthUnitsOptions {
  int min_pixels = 200;       // fewer pixels valid in both -> insufficient
  int mask_dilation_px = 7;   // the object mask is grown by this much and excluded
  double units_ratio = 1.25;  // a ratio outside [1/units_ratio, units_ratio] is a units error
  double snap_ratio = 1.15;   // within this factor of a known cause, the cause's exact factor

  // "" when valid, else the field and its bound ("units_ratio: 0.8 is below 1, ..."); the check
  // refuses invalid options (CalibError).
  std::string invalid_reason() const;
};

struct DepthUnits {
  CheckStatus status = CheckStatus::insufficient;  // ok | insufficient
  std::string reason;                              // why insufficient
  int pixels = 0;                                  // valid in raw and GT, outside the dilated mask
  double ratio = 1.0;                              // median GT / raw over those pixels
  double spread = 0.0;     // median |ln(GT / raw) - ln(ratio)| (0.01 = 1 % typical deviation)
  double gt_median = 0.0;  // median GT depth over those pixels (in the GT's own units)
  // The factor the raw depth is multiplied by before the geometric fit: 1 when the ratio is near
  // 1, the exact factor of a known cause near one, else the measured ratio.
  double factor = 1.0;
  bool finding = false;  // factor != 1: a units error
  // "" (no finding) | "mm-vs-m" (x1000 or x0.001) | "L515-vs-D435" (x4 or x0.25) | "other".
  std::string cause;
  std::string description;  // the finding in words, e.g. "x0.001: raw depth in millimetres, ..."
};

// raw, gt: CV_32FC1 (0 or NaN = no depth), same size; mask: CV_8UC1 at that size or empty.
// Throws CalibError for mismatched sizes or types.
DepthUnits check_depth_units(const cv::Mat& raw, const cv::Mat& gt, const cv::Mat& mask,
                             const DepthUnitsOptions& options = {});

// The pixels the depth checks use: nonzero where the object mask, grown by `dilation_px`, is
// not (all pixels where the mask is empty).
cv::Mat usable_depth_region(const cv::Mat& mask, const cv::Size& size, int dilation_px);

}  // namespace hdc::calib
