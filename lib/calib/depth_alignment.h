// Depth-to-depth check: the rigid transform (and optional depth scale) that best maps the raw
// depth's 3-D points onto the ground truth's, solved with Ceres as a robust point-to-plane fit.
//
// Model: a raw pixel u with depth d becomes P = d * K^-1 [u, 1]; the corrected point is
// Q = R * (scale * P) + t, i.e. (R, t) is the raw camera's pose in the GT camera's frame and
// `scale` the factor the raw depth must be multiplied by (gt ~= scale * raw). Q is projected
// into the GT image and compared with the GT surface there along the GT normal.
// Catches camera motion between captures, wrong depth units (scale 4 or 0.25) and bad renders.
#pragma once

#include <array>
#include <opencv2/core.hpp>
#include <string>

#include "calib/check_status.h"
#include "io/intrinsics.h"

namespace hdc::calib {

struct DepthAlignmentOptions {
  bool estimate_scale = true;
  int max_points = 4000;       // pixels sampled (evenly) from those valid in both depths
  int min_points = 200;        // fewer valid pixels or correspondences -> insufficient
  int mask_dilation_px = 7;    // the object mask is grown by this much and excluded
  int outer_iterations = 8;    // correspondence re-selection rounds
  int solver_iterations = 25;  // Ceres iterations per round
  double huber_m = 0.004;      // robust loss scale on the point-to-plane residual
  double gate_m = 0.05;        // correspondences further than this (after scale init) are dropped
  double inlier_m = 0.01;      // |residual| below this after the solve counts as inlier
  // Normalised Gauss-Newton information below this fraction of its largest eigenvalue means the
  // geometry does not constrain all parameters (e.g. a single plane): insufficient.
  double min_information_ratio = 1e-4;
};

struct DepthAlignment {
  CheckStatus status = CheckStatus::insufficient;  // ok | insufficient | not_converged
  std::string reason;                              // why, where not ok
  int valid_pixels = 0;                            // valid in raw and GT, outside the dilated mask
  int points = 0;  // sampled points that found a correspondence at the solution
  std::array<double, 3> angle_axis{0.0, 0.0, 0.0};  // radians
  std::array<double, 3> translation_m{0.0, 0.0, 0.0};
  double scale = 1.0;
  double initial_scale = 1.0;   // median GT/raw ratio the solve started from
  double rotation_deg = 0.0;    // |angle_axis| in degrees
  double translation_mm = 0.0;  // |t| in millimetres
  double rms_before_mm = 0.0;   // point-to-plane RMS at identity, scale 1
  double rms_after_mm = 0.0;    // at the solution
  double inlier_share = 0.0;    // of the sampled points, those within inlier_m after the solve
  int rounds = 0;               // correspondence rounds used
  // Smallest/largest eigenvalue of the normalised Gauss-Newton matrix at the solution (1 = every
  // parameter equally well observed, near 0 = some combination is not observed).
  double conditioning = 0.0;
};

// raw, gt: CV_32FC1 metres (0 or NaN = no depth); mask: CV_8UC1 (nonzero = object) or empty;
// intrinsics at the images' size. Throws CalibError for mismatched sizes or types.
DepthAlignment align_depth_to_depth(const cv::Mat& raw, const cv::Mat& gt, const cv::Mat& mask,
                                    const io::Intrinsics& intrinsics,
                                    const DepthAlignmentOptions& options = {});

// The raw depth re-rendered in the GT camera after applying `alignment` (nearest point per pixel;
// 0 where nothing lands). Used to show a correction's effect.
cv::Mat apply_depth_alignment(const cv::Mat& raw, const io::Intrinsics& intrinsics,
                              const DepthAlignment& alignment);

}  // namespace hdc::calib
