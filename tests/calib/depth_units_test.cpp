#include "calib/depth_units.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "calib/depth_alignment.h"
#include "calib/error.h"

#include "tabletop_frames.h"

namespace hdc::calib {
namespace {

using testing::InjectedErrors;
using testing::make_tabletop_frame;

DepthUnits units_of(double gt_over_raw) {
  InjectedErrors e;
  e.depth_scale = gt_over_raw;  // raw stored divided by it
  const io::Frame f = make_tabletop_frame(e, 320, 240);
  return check_depth_units(f.raw_depth, f.gt_depth, f.mask);
}

TEST(CalibDepthUnits, NearOneIsNoFinding) {
  for (const double s : {1.0, 0.97, 1.03, 1.2}) {
    const DepthUnits u = units_of(s);
    ASSERT_EQ(u.status, CheckStatus::ok) << u.reason;
    EXPECT_FALSE(u.finding) << s;
    EXPECT_EQ(u.factor, 1.0);
    EXPECT_NEAR(u.ratio, s, 0.003 * s);
    EXPECT_LT(u.spread, 0.01);
    EXPECT_TRUE(u.cause.empty());
  }
}

TEST(CalibDepthUnits, KnownMixUpsAreNamedWithTheirExactFactor) {
  struct Case {
    double ratio;
    const char* cause;
    const char* words;
  };
  for (const Case& c : {Case{0.001, "mm-vs-m", "raw depth in millimetres"},
                        Case{1000.0, "mm-vs-m", "GT in millimetres"},
                        Case{0.25, "L515-vs-D435", "quarter-millimetres"},
                        Case{4.0, "L515-vs-D435", "D435 millimetres"},
                        // A units error on top of a small scale error: still the exact factor.
                        Case{4.0 * 1.02, "L515-vs-D435", "L515 scale"}}) {
    const DepthUnits u = units_of(c.ratio);
    ASSERT_EQ(u.status, CheckStatus::ok) << u.reason;
    EXPECT_TRUE(u.finding) << c.ratio;
    EXPECT_EQ(u.cause, c.cause) << c.ratio;
    EXPECT_NE(u.description.find(c.words), std::string::npos) << u.description;
    EXPECT_NEAR(u.ratio, c.ratio, 0.003 * c.ratio);
    const double exact = c.ratio == 4.0 * 1.02 ? 4.0 : c.ratio;
    EXPECT_DOUBLE_EQ(u.factor, exact);
  }
}

TEST(CalibDepthUnits, OtherFactorsAreReportedAsMeasured) {
  const DepthUnits u = units_of(10.0);
  ASSERT_TRUE(u.finding);
  EXPECT_EQ(u.cause, "other");
  EXPECT_NEAR(u.factor, 10.0, 0.03);
  EXPECT_NE(u.description.find("x10"), std::string::npos) << u.description;
}

TEST(CalibDepthUnits, RobustToOutliersAndMissingPixels) {
  io::Frame f = make_tabletop_frame({}, 320, 240);
  // A third of the pixels wrong by x3 and a band of NaN GT: the median still reads 1.
  for (int y = 0; y < f.raw_depth.rows; ++y) {
    for (int x = 0; x < f.raw_depth.cols; x += 3) f.raw_depth.at<float>(y, x) *= 3.0f;
  }
  f.gt_depth.rowRange(0, 40).setTo(std::nanf(""));
  const DepthUnits u = check_depth_units(f.raw_depth, f.gt_depth, f.mask);
  ASSERT_EQ(u.status, CheckStatus::ok);
  EXPECT_FALSE(u.finding);
  EXPECT_NEAR(u.ratio, 1.0, 0.01);
}

TEST(CalibDepthUnits, TooFewPixelsIsInsufficientAndBadInputsThrow) {
  const io::Frame f = make_tabletop_frame({}, 320, 240);
  const cv::Mat none = cv::Mat::zeros(f.raw_depth.size(), CV_32FC1);
  const DepthUnits u = check_depth_units(none, f.gt_depth, f.mask);
  EXPECT_EQ(u.status, CheckStatus::insufficient);
  EXPECT_EQ(u.pixels, 0);
  EXPECT_FALSE(u.finding);
  EXPECT_THROW(check_depth_units(f.raw_depth(cv::Rect(0, 0, 10, 10)), f.gt_depth, f.mask),
               std::runtime_error);
}

// Options are checked, never clamped: a ratio bound below 1 would flag every frame.
TEST(CalibDepthUnits, InvalidOptionsAreRefusedByField) {
  const io::Frame f = make_tabletop_frame({}, 320, 240);
  const auto refusal = [&f](DepthUnitsOptions o) {
    try {
      check_depth_units(f.raw_depth, f.gt_depth, f.mask, o);
    } catch (const CalibError& e) {
      return std::string(e.what());
    }
    return std::string("(accepted)");
  };
  EXPECT_EQ(refusal({}), "(accepted)");
  EXPECT_NE(refusal({.min_pixels = 0}).find("min_pixels"), std::string::npos);
  EXPECT_NE(refusal({.mask_dilation_px = -1}).find("mask_dilation_px"), std::string::npos);
  EXPECT_NE(refusal({.units_ratio = 0.8}).find("units_ratio"), std::string::npos);
  EXPECT_NE(refusal({.snap_ratio = std::nan("")}).find("snap_ratio"), std::string::npos);
  // Through the depth fit, whose units check it is.
  DepthAlignmentOptions d;
  d.units.units_ratio = 0.5;
  EXPECT_NE(d.invalid_reason().find("units.units_ratio"), std::string::npos) << d.invalid_reason();
  d = {};
  d.mask_dilation_px = -3;
  EXPECT_NE(d.invalid_reason().find("mask_dilation_px"), std::string::npos) << d.invalid_reason();
}

}  // namespace
}  // namespace hdc::calib
