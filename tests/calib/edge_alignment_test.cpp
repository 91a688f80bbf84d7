#include "calib/edge_alignment.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <iostream>
#include <limits>
#include <opencv2/imgproc.hpp>

#include "calib/edge_maps.h"
#include "calib/error.h"
#include "tabletop_frames.h"

namespace hdc::calib {
namespace {

using testing::InjectedErrors;
using testing::make_tabletop_frame;

void print(const char* what, const EdgeAlignment& a) {
  std::cout << what << ": status " << to_string(a.status) << " " << a.reason << " edges "
            << a.reference_edges << "/" << a.moving_edges << " offset (" << a.dx_px << ", "
            << a.dy_px << ") scale " << a.scale << " rms " << a.rms_before_px << " -> "
            << a.rms_after_px << " px, matched " << a.matched_share << "\n";
}

// The edge map leaves the caller's image as it was (it once blurred it in place, so a second
// call found fewer edges and later overlays showed a blurred picture).
TEST(CalibEdgeAlignment, RgbEdgesLeaveTheImageUnchanged) {
  const io::Frame f = make_tabletop_frame(InjectedErrors{});
  const cv::Mat before = f.rgb.clone();
  const EdgeMap first = rgb_edges(f.rgb);
  EXPECT_EQ(cv::norm(f.rgb, before, cv::NORM_INF), 0.0);
  const EdgeMap second = rgb_edges(f.rgb);
  EXPECT_EQ(cv::countNonZero(first.edges), cv::countNonZero(second.edges));
  EXPECT_GT(cv::countNonZero(first.edges), 0);
}

TEST(CalibEdgeAlignment, RecoversRgbShiftAgainstDepthAndMask) {
  InjectedErrors e;
  e.rgb_dx_px = 3.0;
  e.rgb_dy_px = -2.0;
  const io::Frame f = make_tabletop_frame(e);
  const EdgeMap rgb = rgb_edges(f.rgb);
  const EdgeAlignment depth = align_edge_maps(rgb, depth_edges(f.raw_depth));
  print("rgb-to-depth", depth);
  ASSERT_EQ(depth.status, CheckStatus::ok) << depth.reason;
  EXPECT_NEAR(depth.dx_px, 3.0, 0.3);
  EXPECT_NEAR(depth.dy_px, -2.0, 0.3);
  EXPECT_LT(depth.rms_after_px, depth.rms_before_px);
  const EdgeAlignment mask = align_edge_maps(rgb, mask_edges(f.mask));
  print("rgb-to-mask", mask);
  ASSERT_EQ(mask.status, CheckStatus::ok) << mask.reason;
  EXPECT_NEAR(mask.dx_px, 3.0, 0.3);
  EXPECT_NEAR(mask.dy_px, -2.0, 0.3);
}

TEST(CalibEdgeAlignment, RecoversSubpixelShift) {
  InjectedErrors e;
  e.rgb_dx_px = -1.5;
  e.rgb_dy_px = 0.5;
  const io::Frame f = make_tabletop_frame(e);
  const EdgeAlignment depth = align_edge_maps(rgb_edges(f.rgb), depth_edges(f.raw_depth));
  print("rgb-to-depth", depth);
  ASSERT_EQ(depth.status, CheckStatus::ok) << depth.reason;
  EXPECT_NEAR(depth.dx_px, -1.5, 0.5);
  EXPECT_NEAR(depth.dy_px, 0.5, 0.5);
}

TEST(CalibEdgeAlignment, AlignedFrameHasNearZeroOffset) {
  const io::Frame f = make_tabletop_frame();
  const EdgeMap rgb = rgb_edges(f.rgb);
  const EdgeAlignment depth = align_edge_maps(rgb, depth_edges(f.raw_depth));
  print("rgb-to-depth", depth);
  ASSERT_EQ(depth.status, CheckStatus::ok);
  EXPECT_LT(std::abs(depth.dx_px), 0.3);
  EXPECT_LT(std::abs(depth.dy_px), 0.3);
  EXPECT_GT(depth.matched_share, 0.8);
  const EdgeAlignment mask = align_edge_maps(rgb, mask_edges(f.mask));
  print("rgb-to-mask", mask);
  ASSERT_EQ(mask.status, CheckStatus::ok);
  EXPECT_LT(std::abs(mask.dx_px), 0.3);
  EXPECT_LT(std::abs(mask.dy_px), 0.3);
}

TEST(CalibEdgeAlignment, EstimatesSmallScaleWhenAsked) {
  const io::Frame f = make_tabletop_frame();
  // Colour image magnified 2% about the image centre.
  cv::Mat scaled;
  const double s = 1.02;
  const double cx = 0.5 * (f.rgb.cols - 1), cy = 0.5 * (f.rgb.rows - 1);
  const cv::Mat m = (cv::Mat_<double>(2, 3) << s, 0, cx * (1 - s), 0, s, cy * (1 - s));
  cv::warpAffine(f.rgb, scaled, m, f.rgb.size(), cv::INTER_LINEAR, cv::BORDER_REPLICATE);
  EdgeAlignmentOptions options;
  options.estimate_scale = true;
  const EdgeAlignment a = align_edge_maps(rgb_edges(scaled), depth_edges(f.raw_depth), options);
  print("scaled rgb-to-depth", a);
  ASSERT_EQ(a.status, CheckStatus::ok);
  EXPECT_NEAR(a.scale, 1.02, 0.005);
  EXPECT_LT(std::abs(a.dx_px), 0.5);
  EXPECT_LT(std::abs(a.dy_px), 0.5);
}

TEST(CalibEdgeAlignment, FeaturelessImagesAreInsufficient) {
  const io::Frame f = make_tabletop_frame();
  const cv::Mat flat(f.rgb.size(), CV_8UC3, cv::Scalar(128, 128, 128));
  const EdgeAlignment a = align_edge_maps(rgb_edges(flat), depth_edges(f.raw_depth));
  EXPECT_EQ(a.status, CheckStatus::insufficient);
  EXPECT_EQ(a.reference_edges, 0);
  const cv::Mat zeros = cv::Mat::zeros(f.raw_depth.size(), CV_32FC1);
  const EdgeAlignment b = align_edge_maps(rgb_edges(f.rgb), depth_edges(zeros));
  EXPECT_EQ(b.status, CheckStatus::insufficient);
  const EdgeAlignment c =
      align_edge_maps(rgb_edges(f.rgb), mask_edges(cv::Mat::zeros(f.mask.size(), CV_8UC1)));
  EXPECT_EQ(c.status, CheckStatus::insufficient);
}

// A shift beyond the first +-10 px window: its best lies on the window's border, so the search
// re-centres there and finds the bracketed minimum (before, the solve stopped at the border).
TEST(CalibEdgeAlignment, OffsetBeyondTheFirstWindowIsFoundByRecentring) {
  InjectedErrors e;
  e.rgb_dx_px = 14.0;
  e.rgb_dy_px = -3.0;
  const io::Frame f = make_tabletop_frame(e);
  const EdgeAlignment a = align_edge_maps(rgb_edges(f.rgb), mask_edges(f.mask));
  print("rgb-to-mask, 14 px", a);
  ASSERT_EQ(a.status, CheckStatus::ok) << a.reason;
  EXPECT_NEAR(a.dx_px, 14.0, 0.3);
  EXPECT_NEAR(a.dy_px, -3.0, 0.3);
  EXPECT_FALSE(a.ambiguous);
  // Beyond the whole range: no minimum inside it, and the check says so.
  EdgeAlignmentOptions narrow;
  narrow.search_radius_px = 4;
  narrow.max_search_radius_px = 8;
  const EdgeAlignment b = align_edge_maps(rgb_edges(f.rgb), mask_edges(f.mask), narrow);
  print("rgb-to-mask, 14 px, +-8 px range", b);
  EXPECT_EQ(b.status, CheckStatus::insufficient);
  EXPECT_NE(b.reason.find("search"), std::string::npos) << b.reason;
}

// One long straight boundary fixes the offset across it only: sliding along it costs nothing,
// so the offset is reported as ambiguous (insufficient), not as whatever the grid met first.
TEST(CalibEdgeAlignment, StraightEdgeAloneLeavesTheOffsetAmbiguous) {
  cv::Mat rgb(240, 320, CV_8UC3, cv::Scalar(60, 60, 60));
  rgb.colRange(160, 320).setTo(cv::Scalar(200, 200, 200));
  cv::Mat mask = cv::Mat::zeros(240, 320, CV_8UC1);
  mask.colRange(157, 320).setTo(255);  // the same boundary 3 px to the left
  const EdgeAlignment a = align_edge_maps(rgb_edges(rgb), mask_edges(mask));
  print("straight edge", a);
  EXPECT_EQ(a.status, CheckStatus::insufficient);
  EXPECT_TRUE(a.ambiguous);
  EXPECT_LT(a.ambiguity, EdgeAlignmentOptions{}.min_cost_ratio);
  EXPECT_NE(a.reason.find("do not fix the offset"), std::string::npos) << a.reason;
  // A corner fixes both directions.
  cv::Mat corner_rgb(240, 320, CV_8UC3, cv::Scalar(60, 60, 60));
  corner_rgb(cv::Rect(160, 120, 100, 80)).setTo(cv::Scalar(200, 200, 200));
  cv::Mat corner_mask = cv::Mat::zeros(240, 320, CV_8UC1);
  corner_mask(cv::Rect(157, 122, 100, 80)).setTo(255);
  const EdgeAlignment b = align_edge_maps(rgb_edges(corner_rgb), mask_edges(corner_mask));
  print("rectangle", b);
  ASSERT_EQ(b.status, CheckStatus::ok) << b.reason;
  EXPECT_FALSE(b.ambiguous);
  EXPECT_NEAR(b.dx_px, 3.0, 0.3);
  EXPECT_NEAR(b.dy_px, -2.0, 0.3);
}

// A box seen face-on: its depth boundary is the far rim (one straight line) and the two sides;
// the colour image does not show the rim, but a texture line runs parallel to it 4 px further
// out. The sides fix the offset across themselves only, and the rim matches the texture line
// there, with no rival basin (the true offset leaves the rim unmatched). The offset along the
// rim's normal is fixed by that one line alone: ambiguous, not (0, -4).
TEST(CalibEdgeAlignment, OffsetFixedByOneStraightLineAloneIsAmbiguous) {
  cv::Mat mask = cv::Mat::zeros(240, 320, CV_8UC1);
  mask(cv::Rect(120, 100, 80, 140)).setTo(255);  // rim at row 100, sides down past the border
  cv::Mat rgb(240, 320, CV_8UC3, cv::Scalar(60, 60, 60));
  rgb(cv::Rect(120, 96, 80, 144)).setTo(cv::Scalar(200, 200, 200));  // the line 4 px above
  const EdgeAlignment a = align_edge_maps(rgb_edges(rgb), mask_edges(mask));
  print("rim hidden, texture line 4 px out", a);
  EXPECT_EQ(a.status, CheckStatus::insufficient);
  EXPECT_TRUE(a.ambiguous);
  EXPECT_LT(a.line_support, EdgeAlignmentOptions{}.min_line_support);
  EXPECT_NE(a.reason.find("one straight edge"), std::string::npos) << a.reason;
  // With the rule off (min_line_support 0) the texture match is reported as an offset.
  EdgeAlignmentOptions off;
  off.min_line_support = 0.0;
  const EdgeAlignment b = align_edge_maps(rgb_edges(rgb), mask_edges(mask), off);
  print("rule off", b);
  EXPECT_EQ(b.status, CheckStatus::ok) << b.reason;
  EXPECT_NEAR(b.dy_px, -4.0, 0.5);
  // A second line parallel to the rim (a step in it) fixes that direction too: not ambiguous.
  cv::Mat step_mask = mask.clone();
  step_mask(cv::Rect(160, 100, 40, 12)).setTo(0);  // the right half of the rim 12 px lower
  cv::Mat step_rgb(240, 320, CV_8UC3, cv::Scalar(60, 60, 60));
  step_rgb(cv::Rect(123, 98, 80, 142)).setTo(cv::Scalar(200, 200, 200));
  step_rgb(cv::Rect(163, 98, 40, 12)).setTo(cv::Scalar(60, 60, 60));
  const EdgeAlignment c = align_edge_maps(rgb_edges(step_rgb), mask_edges(step_mask));
  print("stepped rim, shifted (3, -2)", c);
  ASSERT_EQ(c.status, CheckStatus::ok) << c.reason;
  EXPECT_FALSE(c.ambiguous);
  EXPECT_GE(c.line_support, EdgeAlignmentOptions{}.min_line_support);
  EXPECT_NEAR(c.dx_px, 3.0, 0.3);
  EXPECT_NEAR(c.dy_px, -2.0, 0.3);
}

// Edges that disagree: a rectangle whose colour outline has its top side 2 px further out than
// the other three (as a box rim seen at a grazing angle shows in colour a pixel or two off its
// depth step). Top and bottom alone fix the vertical offset, and they say -2 and 0: the fit
// lands somewhere between, and leaving out either moves it by about a pixel. The jackknife
// over the straight edges measures that, and the offset is reported as not known to 0.5 px.
// Outlines that agree (the whole rectangle shifted) keep their offset, with a small error.
TEST(CalibEdgeAlignment, EdgesThatDisagreeLeaveTheOffsetUnknown) {
  cv::Mat mask = cv::Mat::zeros(240, 320, CV_8UC1);
  mask(cv::Rect(110, 80, 100, 80)).setTo(255);
  cv::Mat rgb(240, 320, CV_8UC3, cv::Scalar(60, 60, 60));
  rgb(cv::Rect(113, 76, 100, 82)).setTo(cv::Scalar(200, 200, 200));  // (3, -2), top at -4
  const EdgeAlignment a = align_edge_maps(rgb_edges(rgb), mask_edges(mask));
  print("top side 2 px off", a);
  EXPECT_EQ(a.status, CheckStatus::insufficient);
  EXPECT_TRUE(a.ambiguous);
  EXPECT_GT(a.offset_error_px, EdgeAlignmentOptions{}.max_offset_error_px);
  EXPECT_NE(a.reason.find("the edges disagree"), std::string::npos) << a.reason;
  // With the test off the compromise is reported as if it were known.
  EdgeAlignmentOptions off;
  off.max_offset_error_px = std::numeric_limits<double>::infinity();
  const EdgeAlignment b = align_edge_maps(rgb_edges(rgb), mask_edges(mask), off);
  print("agreement test off", b);
  EXPECT_EQ(b.status, CheckStatus::ok) << b.reason;
  EXPECT_NEAR(b.dx_px, 3.0, 0.3);
  // The same rectangle shifted whole: the edges agree.
  cv::Mat shifted(240, 320, CV_8UC3, cv::Scalar(60, 60, 60));
  shifted(cv::Rect(113, 78, 100, 80)).setTo(cv::Scalar(200, 200, 200));
  const EdgeAlignment c = align_edge_maps(rgb_edges(shifted), mask_edges(mask));
  print("whole outline shifted (3, -2)", c);
  ASSERT_EQ(c.status, CheckStatus::ok) << c.reason;
  EXPECT_LT(c.offset_error_px, 0.1);
  EXPECT_NEAR(c.dx_px, 3.0, 0.3);
  EXPECT_NEAR(c.dy_px, -2.0, 0.3);
}

// Options are checked, never clamped: Canny would silently swap a low threshold above the high.
TEST(CalibEdgeMaps, InvalidOptionsAreRefusedByField) {
  const io::Frame f = make_tabletop_frame({}, 320, 240);
  const auto refusal = [](const std::function<void()>& run) {
    try {
      run();
    } catch (const CalibError& e) {
      return std::string(e.what());
    }
    return std::string("(accepted)");
  };
  EXPECT_NE(refusal([&] { rgb_edges(f.rgb, {.rgb_low = 120.0}); }).find("rgb_high"),
            std::string::npos);
  EXPECT_NE(refusal([&] { mask_edges(f.mask, {.rgb_blur_sigma = -1.0}); }).find("rgb_blur_sigma"),
            std::string::npos);
  EXPECT_NE(
      refusal([&] { depth_edges(f.raw_depth, {.depth_low_step = 0.0}); }).find("depth_low_step"),
      std::string::npos);
  EXPECT_NE(
      refusal([&] { depth_edges(f.raw_depth, {.depth_high_step = 0.01}); }).find("depth_high_step"),
      std::string::npos);
}

TEST(CalibEdgeAlignment, MismatchedMapsThrow) {
  const EdgeMap a{cv::Mat::zeros(10, 10, CV_8UC1), cv::Mat::zeros(10, 10, CV_32FC1),
                  cv::Mat::zeros(10, 10, CV_32FC1)};
  const EdgeMap b{cv::Mat::zeros(10, 11, CV_8UC1), cv::Mat::zeros(10, 11, CV_32FC1),
                  cv::Mat::zeros(10, 11, CV_32FC1)};
  EXPECT_THROW(align_edge_maps(a, b), std::runtime_error);
  EXPECT_THROW(rgb_edges(cv::Mat::zeros(10, 10, CV_8UC1)), std::runtime_error);
}

}  // namespace
}  // namespace hdc::calib
