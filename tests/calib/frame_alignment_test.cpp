#include "calib/frame_alignment.h"

#include <gtest/gtest.h>

#include <cmath>
#include <iostream>

#include "calib/error.h"
#include "calib/intrinsics_check.h"
#include "tabletop_frames.h"

namespace hdc::calib {
namespace {

using testing::InjectedErrors;
using testing::make_tabletop_frame;

void print(const FrameAlignment& a) {
  std::cout << a.frame_id << ": " << to_string(a.status) << "; rot " << a.depth.rotation_deg
            << " deg, trans " << a.depth.translation_mm << " mm, scale " << a.depth.scale
            << ", rgb (" << a.rgb_to_depth.dx_px << ", " << a.rgb_to_depth.dy_px << "), mask ("
            << a.rgb_to_mask.dx_px << ", " << a.rgb_to_mask.dy_px << ")\n";
  for (const auto& r : a.reasons) std::cout << "  " << r << "\n";
}

TEST(CalibFrameAlignment, AlignedFrameIsOk) {
  const FrameAlignment a = check_frame(make_tabletop_frame());
  print(a);
  EXPECT_EQ(a.status, CheckStatus::ok);
  EXPECT_TRUE(a.reasons.empty());
  EXPECT_LT(a.depth.rotation_deg, 0.05);
  EXPECT_LT(a.depth.translation_mm, 0.5);
  EXPECT_NEAR(a.depth.scale, 1.0, 0.001);
}

TEST(CalibFrameAlignment, UnitErrorsAreFlagged) {
  for (const double unit : {4.0, 0.25}) {
    InjectedErrors e;
    e.depth_scale = unit;
    const FrameAlignment a = check_frame(make_tabletop_frame(e));
    print(a);
    EXPECT_EQ(a.status, CheckStatus::flagged);
    EXPECT_NEAR(a.depth.scale, unit, 0.002 * unit);
  }
}

TEST(CalibFrameAlignment, CameraMotionAndRgbShiftAreFlagged) {
  InjectedErrors motion;
  motion.rotation_deg = 1.5;
  motion.rotation_axis = {0.0, 1.0, 0.2};
  motion.translation_m = {0.012, 0.0, 0.0};
  FrameAlignment a = check_frame(make_tabletop_frame(motion));
  print(a);
  EXPECT_EQ(a.status, CheckStatus::flagged);

  InjectedErrors shift;
  shift.rgb_dx_px = 3.0;
  shift.rgb_dy_px = -2.0;
  a = check_frame(make_tabletop_frame(shift));
  print(a);
  EXPECT_EQ(a.status, CheckStatus::flagged);
  EXPECT_NEAR(a.rgb_to_depth.dx_px, 3.0, 0.3);
  EXPECT_NEAR(a.rgb_to_depth.dy_px, -2.0, 0.3);
  // Thresholds are re-applicable: with a looser pixel threshold the same frame passes.
  AlignmentThresholds loose;
  loose.px = 5.0;
  apply_thresholds(a, loose);
  EXPECT_EQ(a.status, CheckStatus::ok);
}

TEST(CalibFrameAlignment, DegenerateFramesAreInsufficientNotErrors) {
  const io::Frame good = make_tabletop_frame();

  io::Frame zero_raw = good;
  // (a fresh buffer: assigning cv::Mat::zeros would write into the one `good` shares)
  zero_raw.raw_depth = cv::Mat(good.raw_depth.size(), CV_32FC1, cv::Scalar(0.0));
  FrameAlignment a = check_frame(zero_raw);
  print(a);
  EXPECT_EQ(a.status, CheckStatus::insufficient);
  EXPECT_EQ(a.depth.status, CheckStatus::insufficient);
  EXPECT_EQ(a.depth.valid_pixels, 0);

  io::Frame one_pixel = zero_raw;
  one_pixel.raw_depth = zero_raw.raw_depth.clone();
  ASSERT_GT(good.raw_depth.at<float>(450, 100), 0.0f);
  one_pixel.raw_depth.at<float>(450, 100) = good.raw_depth.at<float>(450, 100);
  a = check_frame(one_pixel);
  EXPECT_EQ(a.status, CheckStatus::insufficient);
  EXPECT_EQ(a.depth.valid_pixels, 1);

  io::Frame flat = good;
  flat.rgb = cv::Mat(good.rgb.size(), CV_8UC3, cv::Scalar(90, 90, 90));
  a = check_frame(flat);
  print(a);
  EXPECT_EQ(a.status, CheckStatus::insufficient);
  EXPECT_EQ(a.rgb_to_depth.status, CheckStatus::insufficient);
  EXPECT_EQ(a.rgb_to_mask.status, CheckStatus::insufficient);

  io::Frame nothing = good;
  nothing.raw_depth = cv::Mat(good.raw_depth.size(), CV_32FC1, cv::Scalar(std::nanf("")));
  nothing.gt_depth = nothing.raw_depth.clone();
  nothing.rgb = flat.rgb;
  nothing.mask = cv::Mat(good.mask.size(), CV_8UC1, cv::Scalar(0));
  EXPECT_EQ(check_frame(nothing).status, CheckStatus::insufficient);
}

TEST(CalibFrameAlignment, MismatchedImageSizesThrow) {
  io::Frame f = make_tabletop_frame();
  f.mask = cv::Mat::zeros(10, 10, CV_8UC1);
  EXPECT_THROW(check_frame(f), std::runtime_error);
}

TEST(CalibIntrinsicsCheck, PlausibleIntrinsicsHaveNoFindings) {
  const io::Intrinsics d435{927.17, 927.37, 651.32, 349.62, 1280, 720};
  EXPECT_TRUE(check_frame_intrinsics("a", "d435", d435, 1280, 720).empty());
  // The same camera at a resized frame, stated at that size, is fine too.
  EXPECT_TRUE(check_frame_intrinsics("a", "d435", d435.scaled_to(640, 360), 640, 360).empty());
}

TEST(CalibIntrinsicsCheck, ImplausibleIntrinsicsAreReported) {
  auto checks = [](const io::Intrinsics& k, int w, int h) {
    std::string out;
    for (const auto& f : check_frame_intrinsics("f", "cam", k, w, h)) out += f.check + " ";
    return out;
  };
  EXPECT_EQ(checks({900, 900, 1400, 360, 1280, 720}, 1280, 720), "principal_point ");
  EXPECT_EQ(checks({900, 900, 800, 360, 1280, 720}, 1280, 720), "centre_offset ");
  EXPECT_EQ(checks({900, 1000, 640, 360, 1280, 720}, 1280, 720), "aspect ");
  EXPECT_EQ(checks({90, 90, 640, 360, 1280, 720}, 1280, 720), "fov ");
  // Full-resolution intrinsics attached to a half-size frame.
  EXPECT_EQ(checks({900, 900, 640, 360, 1280, 720}, 640, 360), "resolution ");
  EXPECT_EQ(checks({0, 900, 640, 360, 1280, 720}, 1280, 720), "finite ");
  EXPECT_EQ(checks({std::nan(""), 900, 640, 360, 1280, 720}, 1280, 720), "finite ");
}

TEST(CalibIntrinsicsCheck, SameCameraMustKeepItsIntrinsics) {
  IntrinsicsConsistency c;
  const io::Intrinsics k{921, 921, 642, 359, 1280, 720};
  c.add("a", "d435", k);
  c.add("b", "d435", k.scaled_to(640, 360));  // same camera at another size: consistent
  c.add("c", "l515", {902.4, 902.8, 651.0, 365.4, 1280, 720});
  EXPECT_TRUE(c.findings().empty());
  c.add("d", "d435", {925, 921, 642, 359, 1280, 720});
  ASSERT_EQ(c.findings().size(), 1u);
  EXPECT_EQ(c.findings()[0].frame_id, "d");
  EXPECT_EQ(c.findings()[0].check, "consistency");
  EXPECT_EQ(c.variants().at("d435").size(), 2u);
}

// A NaN or inverted bound would pass every frame: refused, naming the field.
TEST(CalibIntrinsicsCheck, InvalidOptionsAreRefusedByField) {
  const io::Intrinsics k{921, 921, 642, 359, 1280, 720};
  const auto refusal = [&k](IntrinsicsCheckOptions o) {
    try {
      check_frame_intrinsics("a", "d435", k, 1280, 720, o);
    } catch (const CalibError& e) {
      return std::string(e.what());
    }
    return std::string("(accepted)");
  };
  EXPECT_EQ(refusal({}), "(accepted)");
  EXPECT_NE(refusal({.max_centre_offset = std::nan("")}).find("max_centre_offset"),
            std::string::npos);
  EXPECT_NE(refusal({.max_aspect_deviation = -0.1}).find("max_aspect_deviation"),
            std::string::npos);
  EXPECT_NE(refusal({.min_fov_deg = 90.0, .max_fov_deg = 60.0}).find("max_fov_deg"),
            std::string::npos);
  EXPECT_THROW(IntrinsicsConsistency({.identical_tolerance = -1.0}), CalibError);
}

TEST(CalibIntrinsicsCheck, FlagsTheFrame) {
  io::Frame f = make_tabletop_frame();
  f.intrinsics.cx = 2.0 * f.width();
  const FrameAlignment a = check_frame(f);
  print(a);
  EXPECT_EQ(a.status, CheckStatus::flagged);
  ASSERT_FALSE(a.intrinsics.empty());
  EXPECT_EQ(a.intrinsics[0].check, "principal_point");
}

// Where the scale is not separable from the offset along the normal, the fit's split of the two
// does not decide the verdict: the depth change they make together is held to trans_mm.
TEST(CalibFrameAlignment, InseparableScaleIsJudgedByTheDepthChange) {
  FrameAlignment a;
  a.depth.status = CheckStatus::ok;
  a.depth.fit_scale = 0.992;  // each figure under its threshold ...
  a.depth.translation_mm = 2.9;
  a.depth.depth_change_mm = -11.5;  // ... but together -11.5 mm of depth
  a.rgb_to_mask.status = CheckStatus::ok;
  a.rgb_to_depth.status = CheckStatus::ok;
  apply_thresholds(a, {});
  EXPECT_EQ(a.status, CheckStatus::ok);  // separable: the figures stand as solved
  a.depth.scale_separable = false;
  apply_thresholds(a, {});
  EXPECT_EQ(a.status, CheckStatus::flagged);
  ASSERT_FALSE(a.reasons.empty());
  EXPECT_NE(a.reasons.front().find("depth change"), std::string::npos) << a.reasons.front();
  a.depth.depth_change_mm = 0.6;  // an aligned frame's noise
  apply_thresholds(a, {});
  EXPECT_EQ(a.status, CheckStatus::ok);
}

}  // namespace
}  // namespace hdc::calib

// Options are checked, never clamped: a bound the fit needs is named with the field.
TEST(AlignmentOptionsCheck, OptionsOutsideTheirBoundsAreRefusedByName) {
  hdc::calib::AlignmentOptions o;
  EXPECT_EQ(o.invalid_reason(), "");
  o.depth.min_points = 3;
  EXPECT_NE(o.invalid_reason().find("depth.min_points"), std::string::npos) << o.invalid_reason();
  o = {};
  o.edges.search_radius_px = 0;
  EXPECT_NE(o.invalid_reason().find("edges.search_radius_px"), std::string::npos);
  o = {};
  o.depth.fine_iterations = 2;
  EXPECT_NE(o.invalid_reason().find("depth.fine_iterations"), std::string::npos);
  o = {};
  o.thresholds.scale = -1.0;
  EXPECT_NE(o.invalid_reason().find("thresholds.scale"), std::string::npos);
  o = {};
  o.edge_maps.rgb_low = -1.0;
  EXPECT_NE(o.invalid_reason().find("edge_maps.rgb_low"), std::string::npos);
  o = {};
  o.intrinsics.min_fov_deg = 0.0;
  EXPECT_NE(o.invalid_reason().find("intrinsics.min_fov_deg"), std::string::npos);
  o = {};
  o.depth.units.snap_ratio = 0.9;
  EXPECT_NE(o.invalid_reason().find("depth.units.snap_ratio"), std::string::npos);
  hdc::io::Frame frame;
  o = {};
  o.depth.pyramid_levels = 0;
  EXPECT_THROW(hdc::calib::check_frame(frame, o), hdc::calib::CalibError);
}
