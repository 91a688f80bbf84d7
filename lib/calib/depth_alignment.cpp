#include "calib/depth_alignment.h"

#include <Eigen/Core>
#include <cmath>
#include <utility>

#include "calib/error.h"
#include "calib/option_checks.h"
#include "depth_fit/camera.h"
#include "depth_fit/depth_level.h"
#include "depth_fit/fit.h"
#include "depth_fit/pose.h"
#include "depth_fit/prepared_frame.h"
#include "depth_fit/second_fit.h"

namespace hdc::calib {

using depth_fit::Camera;
using depth_fit::Pose;
using depth_fit::PreparedFrame;

namespace {

// The units check runs with the fit's mask_dilation_px and min_points (prepare_frame): only its
// own ratios can be at fault here.
std::string units_reason(const DepthAlignmentOptions& o) {
  DepthUnitsOptions effective = o.units;
  effective.mask_dilation_px = o.mask_dilation_px;
  effective.min_pixels = o.min_points;
  const std::string reason = effective.invalid_reason();
  return reason.empty() ? "" : "units." + reason;
}

}  // namespace

std::string DepthAlignmentOptions::invalid_reason() const {
  return first_reason(
      {at_least("min_points", min_points, 8, "the fewest the fit solves with"),
       at_least("max_points", max_points, min_points,
                "min_points (a level could never have enough points)"),
       at_least("pyramid_levels", pyramid_levels, 1, "one level at least"),
       at_least("outer_iterations", outer_iterations, 1, "one round at least"),
       at_least("fine_iterations", fine_iterations, outer_iterations,
                "outer_iterations (the finest level gets at least as many rounds)"),
       at_least("mask_dilation_px", mask_dilation_px, 0, "0 leaves the mask as it is"),
       positive("huber_m", huber_m), positive("gate_m", gate_m), positive("inlier_m", inlier_m),
       units_reason(*this)});
}

DepthAlignment align_depth_to_depth(const cv::Mat& raw_in, const cv::Mat& gt_in,
                                    const cv::Mat& mask, const io::Intrinsics& intrinsics,
                                    const DepthAlignmentOptions& options) {
  if (const std::string reason = options.invalid_reason(); !reason.empty())
    throw CalibError("depth alignment options: " + reason);
  const PreparedFrame frame = depth_fit::prepare_frame(raw_in, gt_in, mask, intrinsics, options);
  if (!frame.ready) return frame.result;
  Pose pose;
  DepthAlignment first = depth_fit::fit_frame(frame, options, &pose);
  const int rigid = depth_fit::rigid_parameters_observed(first, options.estimate_scale);
  if (first.status != CheckStatus::ok || rigid >= 6 || !(options.second_fit_reach_m > 0.0)) {
    return first;
  }
  return depth_fit::try_second_fit(raw_in, gt_in, mask, intrinsics, options, frame,
                                   std::move(first), pose);
}

cv::Mat apply_depth_alignment(const cv::Mat& raw, const io::Intrinsics& intrinsics,
                              const DepthAlignment& alignment) {
  if (raw.type() != CV_32FC1) throw CalibError("apply_depth_alignment: raw must be CV_32FC1");
  const Camera cam = depth_fit::camera_for(intrinsics, raw.size());
  Pose p;
  for (int i = 0; i < 3; ++i) {
    p.angle_axis[i] = alignment.angle_axis[i];
    p.t[i] = alignment.translation_m[i] / alignment.gt_unit_m;  // into the GT's units
  }
  p.scale = alignment.scale;
  const Eigen::Matrix3d r = depth_fit::rotation(p.angle_axis);
  cv::Mat out = cv::Mat::zeros(raw.size(), CV_32FC1);
  for (int y = 0; y < raw.rows; ++y) {
    const float* row = raw.ptr<float>(y);
    for (int x = 0; x < raw.cols; ++x) {
      if (!depth_fit::has_depth(row[x])) continue;
      const double d = row[x];
      const Eigen::Vector3d q =
          r * (p.scale * Eigen::Vector3d((x - cam.cx) / cam.fx * d, (y - cam.cy) / cam.fy * d, d)) +
          p.t;
      if (q.z() <= 0.0) continue;
      const long u = std::lround(cam.fx * q.x() / q.z() + cam.cx);
      const long v = std::lround(cam.fy * q.y() / q.z() + cam.cy);
      if (u < 0 || v < 0 || u >= raw.cols || v >= raw.rows) continue;
      float& cell = out.at<float>(static_cast<int>(v), static_cast<int>(u));
      if (cell == 0.0f || q.z() < cell) cell = static_cast<float>(q.z());
    }
  }
  return out;
}

}  // namespace hdc::calib
