// A frame made ready for fitting: the units check, the pyramid of plane-fitted depths with their
// sampled points, the gauge, and the residuals at the start.
#pragma once

#include <opencv2/core.hpp>
#include <vector>

#include "calib/depth_alignment.h"
#include "depth_fit/correspondence.h"
#include "depth_fit/pose.h"
#include "io/intrinsics.h"

namespace hdc::calib::depth_fit {

// What both fits of a frame share (steps 1 and 2): the units check, the pyramid with its
// plane-fitted depths and sampled points, the gauge and the residuals at the start. `ready` is
// false where the frame ends before any fit (units not ok, too few points); `result` says why.
struct PreparedFrame {
  DepthAlignment result;
  std::vector<LevelData> levels;
  Gauge gauge;
  std::vector<double> at_start;  // finest level, identity pose
  bool ready = false;
};

// Steps 1 and 2 of align_depth_to_depth (calib/depth_alignment.h); throws CalibError for
// mismatched sizes or types. reach_m > 0: the points are sampled with that reach (see
// sample_points), and the GT surface is indexed for closest-point correspondences.
// sample_pose: the sample's normal test and the raw depth's local-plane guide are taken where
// each raw pixel lands under that pose.
PreparedFrame prepare_frame(const cv::Mat& raw_in, const cv::Mat& gt_in, const cv::Mat& mask,
                            const io::Intrinsics& intrinsics, const DepthAlignmentOptions& options,
                            double reach_m = 0.0, const Pose* sample_pose = nullptr);

}  // namespace hdc::calib::depth_fit
