#include "calib/depth_alignment.h"

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cmath>
#include <iostream>
#include <numbers>

#include "tabletop_frames.h"

namespace hdc::calib {
namespace {

using testing::InjectedErrors;
using testing::make_tabletop_frame;

io::Frame make_frame_of(const cv::Mat& gt, const cv::Mat& raw, const io::Intrinsics& k) {
  io::Frame f;
  f.gt_depth = gt;
  f.raw_depth = raw;
  f.intrinsics = k;
  return f;
}

DepthAlignment solve(const io::Frame& f, const DepthAlignmentOptions& options = {}) {
  const DepthAlignment a =
      align_depth_to_depth(f.raw_depth, f.gt_depth, f.mask, f.intrinsics, options);
  std::cout << "status " << to_string(a.status) << " " << a.reason << " valid " << a.valid_pixels
            << " points " << a.points << " rot " << a.rotation_deg << " deg, trans "
            << a.translation_mm << " mm (" << a.translation_m[0] * 1000 << ", "
            << a.translation_m[1] * 1000 << ", " << a.translation_m[2] * 1000 << "), scale "
            << a.scale << " (init " << a.initial_scale << "), rms " << a.rms_before_mm << " -> "
            << a.rms_after_mm << " mm, inliers " << a.inlier_share << ", rounds " << a.rounds
            << ", conditioning " << a.conditioning << ", observed " << a.observed_parameters
            << ", units " << a.units.factor << "\n";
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
  const double rad = 1.5 * std::numbers::pi / 180.0;
  EXPECT_NEAR(a.angle_axis[0], rad * 0.3 / n, 0.1 * std::numbers::pi / 180.0);
  EXPECT_NEAR(a.angle_axis[1], rad * -0.8 / n, 0.1 * std::numbers::pi / 180.0);
  EXPECT_NEAR(a.angle_axis[2], rad * 0.5 / n, 0.1 * std::numbers::pi / 180.0);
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
    // The units check found it first; the fit ran on the corrected depth.
    EXPECT_TRUE(a.units.finding);
    EXPECT_EQ(a.units.factor, unit);
    EXPECT_NEAR(a.fit_scale, 1.0, 0.002);
    EXPECT_LT(a.rms_after_mm, 2.0);
    EXPECT_LE(a.rms_after_mm, a.rms_before_mm);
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
}

TEST(CalibDepthAlignment, OnePlaneSolvesTiltAndOffsetAndNamesTheRest) {
  const io::Intrinsics k{600.0, 600.0, 319.5, 239.5, 640, 480};
  // GT: the plane z = 0.8 + 0.3 y; raw: the same plane seen from a camera moved 10 mm along z
  // (the plane's offset along its normal changes by about that much).
  auto plane = [&](double dz) {
    cv::Mat d(480, 640, CV_32FC1);
    for (int y = 0; y < 480; ++y) {
      for (int x = 0; x < 640; ++x) {
        // Z = (0.8 - dz) / (1 - 0.3 * (y - cy) / fy) on the plane Z = 0.8 - dz + 0.3 Y.
        d.at<float>(y, x) = static_cast<float>((0.8 - dz) / (1.0 - 0.3 * (y - k.cy) / k.fy));
      }
    }
    return d;
  };
  const DepthAlignment a = solve(make_frame_of(plane(0.0), plane(0.01), k));
  ASSERT_EQ(a.status, CheckStatus::ok) << a.reason;
  EXPECT_EQ(a.observed_parameters, 3);
  EXPECT_NE(a.reason.find("unobserved"), std::string::npos);
  EXPECT_NE(a.reason.find("translation normal to"), std::string::npos) << a.reason;
  EXPECT_NE(a.reason.find("rotation about"), std::string::npos) << a.reason;
  EXPECT_NE(a.reason.find("scale"), std::string::npos) << a.reason;
  EXPECT_EQ(a.fit_scale, 1.0);
  // Offset along the normal (0, -0.29, 0.96): about 10 mm * 0.96.
  const Eigen::Vector3d n = Eigen::Vector3d(0.0, -0.3, 1.0).normalized();
  const Eigen::Vector3d t(a.translation_m[0], a.translation_m[1], a.translation_m[2]);
  EXPECT_NEAR(std::abs(n.dot(t)) * 1000.0, 10.0 * n.z(), 0.2);
  EXPECT_LT(a.rotation_deg, 0.05);
  EXPECT_LE(a.rms_after_mm, a.rms_before_mm);
  EXPECT_LT(a.rms_after_mm, 0.2);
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
