// The second fit of align_depth_to_depth (calib/depth_alignment.h, step 6): where the first fit
// left rigid directions unobserved, a fit from its pose whose sample and correspondences reach
// the sides of small objects after a motion wider than they are.
#pragma once

#include <opencv2/core.hpp>

#include "calib/depth_alignment.h"
#include "depth_fit/pose.h"
#include "depth_fit/prepared_frame.h"
#include "io/intrinsics.h"

namespace hdc::calib::depth_fit {

// first: the first fit's result on `frame` (ok, with fewer than 6 rigid directions observed),
// `pose` its reported pose; raw, gt, mask, intrinsics: the frame's inputs, prepared again for the
// second fit. Returns the second fit's result where it is taken, otherwise `first`; either way
// with DepthAlignment::second_fit saying which and why.
DepthAlignment try_second_fit(const cv::Mat& raw_in, const cv::Mat& gt_in, const cv::Mat& mask,
                              const io::Intrinsics& intrinsics,
                              const DepthAlignmentOptions& options, const PreparedFrame& frame,
                              DepthAlignment first, const Pose& pose);

}  // namespace hdc::calib::depth_fit
