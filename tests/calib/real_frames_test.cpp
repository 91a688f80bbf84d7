// Every check on the real ClearGrasp frames in ../shared/fixtures/cleargrasp-sample, read with the
// project's ClearGrasp reader. Figures go to the test log; they must be finite and plausible for
// real, properly captured data.
#include <gtest/gtest.h>

#include <cmath>
#include <iostream>

#include "calib/frame_alignment.h"
#include "io/dataset.h"
#include "support/test_support.h"

namespace hdc::calib {
namespace {

std::unique_ptr<io::Dataset> open_sample(const std::string& subset) {
  const auto root = hdc::test::shared_fixture("cleargrasp-sample");
  if (!root) return nullptr;
  io::DatasetOptions options;
  options.dataset = "cleargrasp";
  options.root = *root;
  options.subsets = {subset};
  return io::open_dataset(options);
}

void print_details(const FrameAlignment& a) {
  std::cout << a.frame_id << ": " << to_string(a.status) << "\n  depth "
            << to_string(a.depth.status) << " valid " << a.depth.valid_pixels << " rot "
            << a.depth.rotation_deg << " deg trans " << a.depth.translation_mm << " mm scale "
            << a.depth.scale << " rms " << a.depth.rms_before_mm << " -> " << a.depth.rms_after_mm
            << " mm inliers " << a.depth.inlier_share << " conditioning " << a.depth.conditioning
            << "\n  rgb-to-depth " << to_string(a.rgb_to_depth.status) << " ("
            << a.rgb_to_depth.dx_px << ", " << a.rgb_to_depth.dy_px << ") rms "
            << a.rgb_to_depth.rms_after_px << "\n  rgb-to-mask " << to_string(a.rgb_to_mask.status)
            << " (" << a.rgb_to_mask.dx_px << ", " << a.rgb_to_mask.dy_px << ") rms "
            << a.rgb_to_mask.rms_before_px << " -> " << a.rgb_to_mask.rms_after_px << " matched "
            << a.rgb_to_mask.matched_share << "\n";
  for (const auto& r : a.reasons) std::cout << "  reason: " << r << "\n";
}

void expect_plausible(const FrameAlignment& a) {
  EXPECT_TRUE(a.intrinsics.empty()) << a.frame_id;
  const DepthAlignment& d = a.depth;
  ASSERT_NE(d.status, CheckStatus::insufficient) << a.frame_id << ": " << d.reason;
  EXPECT_GT(d.valid_pixels, 100000);
  for (double v : {d.rotation_deg, d.translation_mm, d.scale, d.rms_before_mm, d.rms_after_mm,
                   d.inlier_share}) {
    EXPECT_TRUE(std::isfinite(v)) << a.frame_id;
  }
  // Raw and opaque GT come from one fixed camera: no real motion, metres in both.
  EXPECT_LT(d.rotation_deg, 0.5) << a.frame_id;
  EXPECT_LT(d.translation_mm, 5.0) << a.frame_id;
  EXPECT_NEAR(d.scale, 1.0, 0.01) << a.frame_id;
  EXPECT_LT(d.rms_after_mm, 10.0) << a.frame_id;
  // A robust fit need not lower the plain RMS, but must not make it clearly worse.
  EXPECT_LE(d.rms_after_mm, 1.05 * d.rms_before_mm + 0.1) << a.frame_id;
  EXPECT_GT(d.inlier_share, 0.5) << a.frame_id;
  for (const EdgeAlignment* e : {&a.rgb_to_depth, &a.rgb_to_mask}) {
    if (e->status == CheckStatus::insufficient) continue;
    EXPECT_TRUE(std::isfinite(e->dx_px) && std::isfinite(e->dy_px)) << a.frame_id;
    EXPECT_LE(std::abs(e->dx_px), 11.0) << a.frame_id;
    EXPECT_LE(std::abs(e->dy_px), 11.0) << a.frame_id;
  }
  // Every real frame has transparent objects, so the mask check always runs.
  EXPECT_EQ(a.rgb_to_mask.status, CheckStatus::ok) << a.frame_id << ": " << a.rgb_to_mask.reason;
}

TEST(CalibRealClearGrasp, EveryCheckOnRealD435Frames) {
  const auto dataset = open_sample("real-val/d435");
  if (!dataset) GTEST_SKIP() << "../shared/fixtures/cleargrasp-sample is absent";
  ASSERT_EQ(dataset->size(), 4u);
  IntrinsicsConsistency consistency;
  for (std::size_t i = 0; i < dataset->size(); ++i) {
    const io::Frame frame = dataset->load(i);
    const FrameAlignment a = check_frame(frame);
    print_details(a);
    consistency.add(frame.id, frame.camera, frame.intrinsics);
    EXPECT_FALSE(a.depth.units.finding) << a.frame_id;  // metres in both
    EXPECT_NEAR(a.depth.units.ratio, 1.0, 0.01) << a.frame_id;
    if (a.depth.status != CheckStatus::insufficient) {
      EXPECT_LE(a.depth.rms_after_mm, a.depth.rms_before_mm) << a.frame_id;
    }
    if (frame.id == "real-val/d435/000000153") {
      // The one capture whose object mask sits ~(5, 5) px off the RGB edges (flagged by the
      // mask check since the first version). Its transparent objects' wrong raw depth then
      // reaches past the dilated mask, and the depth fit (0.2 deg / 1.9 mm not_converged in the
      // first version, ~0.4 deg / ~9 mm now) is not a trustworthy figure: only the verdict is
      // pinned.
      EXPECT_EQ(a.status, CheckStatus::flagged);
      ASSERT_EQ(a.rgb_to_mask.status, CheckStatus::ok);
      EXPECT_GT(std::hypot(a.rgb_to_mask.dx_px, a.rgb_to_mask.dy_px), 4.0);
      continue;
    }
    expect_plausible(a);
    EXPECT_EQ(a.status, CheckStatus::ok) << a.frame_id;  // 080, 123, 130
  }
  EXPECT_TRUE(consistency.findings().empty());
}

TEST(CalibRealClearGrasp, SyntheticFramesAreExactlyAligned) {
  const auto dataset = open_sample("synthetic-val");
  if (!dataset) GTEST_SKIP() << "../shared/fixtures/cleargrasp-sample is absent";
  for (std::size_t i = 0; i < dataset->size(); ++i) {
    const FrameAlignment a = check_frame(dataset->load(i));
    print_details(a);
    // The input depth is the GT with the object removed: no motion and no scale at all.
    ASSERT_EQ(a.depth.status, CheckStatus::ok) << a.depth.reason;
    EXPECT_LT(a.depth.rotation_deg, 1e-3);
    EXPECT_LT(a.depth.translation_mm, 0.01);
    EXPECT_NEAR(a.depth.scale, 1.0, 1e-4);
    EXPECT_LT(a.depth.rms_after_mm, 0.01);
    ASSERT_EQ(a.rgb_to_mask.status, CheckStatus::ok);
    EXPECT_LT(std::abs(a.rgb_to_mask.dx_px), 2.0);
    EXPECT_LT(std::abs(a.rgb_to_mask.dy_px), 2.0);
  }
}

}  // namespace
}  // namespace hdc::calib
