#include "calib/depth_alignment.h"

#include <gtest/gtest.h>

#include <cmath>
#include <iostream>

#include "tabletop_frames.h"

namespace hdc::calib {
namespace {

using testing::InjectedErrors;
using testing::make_tabletop_frame;

constexpr double kPi = 3.14159265358979323846;

DepthAlignment solve(const io::Frame& f, const DepthAlignmentOptions& options = {}) {
  const DepthAlignment a =
      align_depth_to_depth(f.raw_depth, f.gt_depth, f.mask, f.intrinsics, options);
  std::cout << "status " << to_string(a.status) << " " << a.reason << " valid " << a.valid_pixels
            << " points " << a.points << " rot " << a.rotation_deg << " deg, trans "
            << a.translation_mm << " mm (" << a.translation_m[0] * 1000 << ", "
            << a.translation_m[1] * 1000 << ", " << a.translation_m[2] * 1000 << "), scale "
            << a.scale << " (init " << a.initial_scale << "), rms " << a.rms_before_mm << " -> "
            << a.rms_after_mm << " mm, inliers " << a.inlier_share << ", rounds " << a.rounds
            << ", conditioning " << a.conditioning << "\n";
  return a;
}

TEST(CalibDepthAlignment, RecoversRigidMotionOfTheRawCamera) {
  InjectedErrors e;
  e.rotation_axis = {0.3, -0.8, 0.5};
  e.rotation_deg = 1.5;
  e.translation_m = {0.008, -0.006, 0.0066};  // |t| = 12 mm
  const double injected_mm = 1000.0 * std::sqrt(0.008 * 0.008 + 0.006 * 0.006 + 0.0066 * 0.0066);
  const DepthAlignment a = solve(make_tabletop_frame(e));
  ASSERT_EQ(a.status, CheckStatus::ok) << a.reason;
  EXPECT_NEAR(a.rotation_deg, 1.5, 0.1);
  EXPECT_NEAR(a.translation_mm, injected_mm, 1.0);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(a.translation_m[i], e.translation_m[i], 0.001) << i;
  // The rotation axis too, not just the angle.
  const double n = std::sqrt(0.3 * 0.3 + 0.8 * 0.8 + 0.5 * 0.5);
  const double rad = 1.5 * kPi / 180.0;
  EXPECT_NEAR(a.angle_axis[0], rad * 0.3 / n, 0.1 * kPi / 180.0);
  EXPECT_NEAR(a.angle_axis[1], rad * -0.8 / n, 0.1 * kPi / 180.0);
  EXPECT_NEAR(a.angle_axis[2], rad * 0.5 / n, 0.1 * kPi / 180.0);
  EXPECT_NEAR(a.scale, 1.0, 0.002);
  EXPECT_GT(a.rms_before_mm, 3.0 * a.rms_after_mm);
  EXPECT_LT(a.rms_after_mm, 2.0);
  EXPECT_GT(a.inlier_share, 0.8);
}

TEST(CalibDepthAlignment, RecoversDepthScale) {
  InjectedErrors e;
  e.depth_scale = 1.02;
  const DepthAlignment a = solve(make_tabletop_frame(e));
  ASSERT_EQ(a.status, CheckStatus::ok) << a.reason;
  EXPECT_NEAR(a.scale, 1.02, 0.002);
  EXPECT_LT(a.rotation_deg, 0.1);
  EXPECT_LT(a.translation_mm, 1.0);
}

TEST(CalibDepthAlignment, RecoversLargeUnitErrors) {
  for (const double unit : {4.0, 0.25}) {
    InjectedErrors e;
    e.depth_scale = unit;
    const DepthAlignment a = solve(make_tabletop_frame(e));
    ASSERT_EQ(a.status, CheckStatus::ok) << a.reason;
    EXPECT_NEAR(a.scale, unit, 0.002 * unit);
    EXPECT_GT(a.rms_before_mm, 100.0);
    EXPECT_LT(a.rms_after_mm, 2.0);
  }
}

TEST(CalibDepthAlignment, AlignedFrameHasNearZeroMotion) {
  const DepthAlignment a = solve(make_tabletop_frame());
  ASSERT_EQ(a.status, CheckStatus::ok) << a.reason;
  EXPECT_LT(a.rotation_deg, 0.05);
  EXPECT_LT(a.translation_mm, 0.5);
  EXPECT_NEAR(a.scale, 1.0, 0.001);
  EXPECT_LT(a.rms_after_mm, 1.0);
}

TEST(CalibDepthAlignment, FixedScaleLeavesScaleAtOne) {
  InjectedErrors e;
  e.translation_m = {0.0, 0.0, 0.01};
  DepthAlignmentOptions options;
  options.estimate_scale = false;
  const DepthAlignment a = solve(make_tabletop_frame(e), options);
  ASSERT_EQ(a.status, CheckStatus::ok) << a.reason;
  EXPECT_EQ(a.scale, 1.0);
  EXPECT_NEAR(a.translation_m[2], 0.01, 0.001);
}

TEST(CalibDepthAlignment, DegenerateInputIsInsufficientNotAnError) {
  io::Frame f = make_tabletop_frame();
  const cv::Mat zeros = cv::Mat::zeros(f.gt_depth.size(), CV_32FC1);
  DepthAlignment a = align_depth_to_depth(zeros, f.gt_depth, f.mask, f.intrinsics);
  EXPECT_EQ(a.status, CheckStatus::insufficient);
  EXPECT_EQ(a.valid_pixels, 0);

  cv::Mat single = zeros.clone();
  single.at<float>(100, 100) = 0.7f;
  a = align_depth_to_depth(single, f.gt_depth, f.mask, f.intrinsics);
  EXPECT_EQ(a.status, CheckStatus::insufficient);
  EXPECT_EQ(a.valid_pixels, 1);

  cv::Mat nan_gt(f.gt_depth.size(), CV_32FC1, cv::Scalar(std::nanf("")));
  a = align_depth_to_depth(f.raw_depth, nan_gt, f.mask, f.intrinsics);
  EXPECT_EQ(a.status, CheckStatus::insufficient);

  // One plane only: the in-plane motion is unobservable -> insufficient, not a made-up answer.
  cv::Mat plane(f.gt_depth.size(), CV_32FC1, cv::Scalar(0.8f));
  a = align_depth_to_depth(plane, plane, cv::Mat(), f.intrinsics);
  EXPECT_EQ(a.status, CheckStatus::insufficient) << a.reason;
}

TEST(CalibDepthAlignment, MismatchedInputsThrow) {
  io::Frame f = make_tabletop_frame();
  EXPECT_THROW(align_depth_to_depth(f.raw_depth(cv::Rect(0, 0, 10, 10)).clone(), f.gt_depth, f.mask,
                                    f.intrinsics),
               std::runtime_error);
  cv::Mat as_double;
  f.raw_depth.convertTo(as_double, CV_64F);
  EXPECT_THROW(align_depth_to_depth(as_double, f.gt_depth, f.mask, f.intrinsics),
               std::runtime_error);
}

}  // namespace
}  // namespace hdc::calib
