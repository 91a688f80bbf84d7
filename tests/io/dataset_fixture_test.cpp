// The readers on real ClearGrasp frames (../shared/fixtures/cleargrasp-sample). Expected values
// were computed independently from the files with Python/OpenCV (OPENCV_IO_ENABLE_OPENEXR=1,
// channel R of the EXR, valid = finite and > 0); see also the python cross-check test.
#include <gtest/gtest.h>

#include <cmath>
#include <thread>

#include "io/dataset.h"
#include "io/error.h"
#include "io/image.h"
#include "support/test_support.h"

namespace hdc::io {
namespace {

struct DepthFacts {
  long long valid;
  double min, max;
};

DepthFacts facts(const cv::Mat& depth) {
  DepthFacts f{0, 1e9, -1e9};
  for (int y = 0; y < depth.rows; ++y)
    for (int x = 0; x < depth.cols; ++x) {
      const float v = depth.at<float>(y, x);
      if (std::isfinite(v) && v > 0) {
        ++f.valid;
        f.min = std::min(f.min, static_cast<double>(v));
        f.max = std::max(f.max, static_cast<double>(v));
      }
    }
  return f;
}

std::filesystem::path sample_or_skip() {
  const auto root = hdc::test::shared_fixture("cleargrasp-sample");
  if (!root) return {};
  return *root;
}

#define REQUIRE_SAMPLE(root)                                                               \
  const std::filesystem::path root = sample_or_skip();                                     \
  if (root.empty()) GTEST_SKIP() << "../shared/fixtures/cleargrasp-sample is not present"; \
  (void)0

TEST(ClearGraspSample, IndexesRealAndSyntheticFrames) {
  REQUIRE_SAMPLE(root);
  const auto dataset = open_dataset({"cleargrasp", root, {}, {}, {}});
  ASSERT_EQ(dataset->size(), 7u);
  EXPECT_EQ(dataset->record(0).id, "real-val/d435/000000080");
  EXPECT_EQ(dataset->record(3).id, "real-val/d435/000000153");
  EXPECT_EQ(dataset->record(4).id, "synthetic-val/square-plastic-bottle-val/000000000");
  EXPECT_EQ(dataset->record(6).id, "synthetic-val/square-plastic-bottle-val/000000004");
  EXPECT_EQ(dataset->record(0).camera, "d435");
  EXPECT_EQ(dataset->record(0).split, "real-val");
  EXPECT_EQ(dataset->record(5).camera, "synthetic");
  EXPECT_EQ(*dataset->find("real-val/d435/000000130"), 2u);
  EXPECT_FALSE(dataset->find("real-val/d435/000000081").has_value());

  EXPECT_EQ(open_dataset({"cleargrasp", root, {}, {}, {"real-val/d435"}})->size(), 4u);
  EXPECT_EQ(open_dataset({"cleargrasp", root, {}, {}, {"real-val"}})->size(), 4u);
  EXPECT_EQ(open_dataset({"cleargrasp", root, {}, {}, {"synthetic-val"}})->size(), 3u);
  EXPECT_EQ(open_dataset({"cleargrasp",
                          root,
                          {},
                          {},
                          {"synthetic-val/square-plastic-bottle-val", "real-val/d435"}})
                ->size(),
            7u);
  // The same frames named twice are listed once.
  EXPECT_EQ(open_dataset({"cleargrasp", root, {}, {}, {"real-val", "real-val/d435"}})->size(), 4u);
}

TEST(ClearGraspSample, Frame80GroundTruthHasNaNsCountedAsNoDepth) {
  REQUIRE_SAMPLE(root);
  const auto dataset = open_dataset({"cleargrasp", root, {}, {}, {"real-val/d435"}});
  const Frame f = dataset->load("real-val/d435/000000080");
  EXPECT_EQ(f.dataset, "cleargrasp");
  EXPECT_EQ(f.camera, "d435");
  EXPECT_EQ(f.scene_type, "real");
  ASSERT_EQ(f.rgb.type(), CV_8UC3);
  ASSERT_EQ(f.gt_depth.type(), CV_32FC1);
  ASSERT_EQ(f.mask.type(), CV_8UC1);
  EXPECT_EQ(f.width(), 1280);
  EXPECT_EQ(f.height(), 720);
  EXPECT_EQ(f.gt_non_finite, 81078u);
  EXPECT_EQ(f.raw_non_finite, 0u);
  EXPECT_EQ(cv::countNonZero(f.gt_depth != f.gt_depth), 0) << "NaN leaked into the frame";
  const DepthFacts gt = facts(f.gt_depth), raw = facts(f.raw_depth);
  EXPECT_EQ(gt.valid, 840522);
  EXPECT_EQ(1280 * 720 - gt.valid, 81078) << "the GT has no zeros, only NaNs";
  EXPECT_EQ(raw.valid, 796325);
  EXPECT_EQ(1280 * 720 - raw.valid, 125275) << "raw zeros";
  EXPECT_NEAR(gt.min, 0.428955, 1e-6);
  EXPECT_NEAR(gt.max, 0.949219, 1e-6);
  EXPECT_NEAR(raw.min, 0.428955, 1e-6);
  EXPECT_NEAR(raw.max, 0.951172, 1e-6);
  EXPECT_EQ(cv::countNonZero(f.mask), 123112);
  EXPECT_EQ(cv::countNonZero(f.mask == 255), 123112);
  EXPECT_DOUBLE_EQ(f.intrinsics.fx, 921);
  EXPECT_DOUBLE_EQ(f.intrinsics.fy, 921);
  EXPECT_DOUBLE_EQ(f.intrinsics.cx, 642);
  EXPECT_DOUBLE_EQ(f.intrinsics.cy, 359);
  EXPECT_EQ(f.intrinsics.width, 1280);
  EXPECT_EQ(f.intrinsics.height, 720);
}

TEST(ClearGraspSample, OtherRealFramesUseZeroForNoDepth) {
  REQUIRE_SAMPLE(root);
  const auto dataset = open_dataset({"cleargrasp", root, {}, {}, {"real-val/d435"}});
  struct Expected {
    const char* id;
    long long gt_valid, raw_valid;
    double gt_min, gt_max;
    int mask;
  };
  for (const Expected& e :
       {Expected{"real-val/d435/000000123", 739859, 702877, 0.344971, 1.049805, 28059},
        Expected{"real-val/d435/000000130", 728943, 670476, 0.344482, 1.049805, 58386},
        Expected{"real-val/d435/000000153", 487253, 470226, 0.481934, 1.28125, 62401}}) {
    const Frame f = dataset->load(e.id);
    EXPECT_EQ(f.gt_non_finite, 0u) << e.id;
    const DepthFacts gt = facts(f.gt_depth);
    EXPECT_EQ(gt.valid, e.gt_valid) << e.id;
    EXPECT_EQ(facts(f.raw_depth).valid, e.raw_valid) << e.id;
    EXPECT_NEAR(gt.min, e.gt_min, 1e-6) << e.id;
    EXPECT_NEAR(gt.max, e.gt_max, 1e-6) << e.id;
    EXPECT_EQ(cv::countNonZero(f.mask), e.mask) << e.id;
  }
}

TEST(ClearGraspSample, SyntheticFramesIntrinsicsFromFieldOfView) {
  REQUIRE_SAMPLE(root);
  const auto dataset = open_dataset({"cleargrasp", root, {}, {}, {"synthetic-val"}});
  const Frame f = dataset->load("synthetic-val/square-plastic-bottle-val/000000000");
  EXPECT_EQ(f.width(), 1920);
  EXPECT_EQ(f.height(), 1080);
  EXPECT_EQ(f.camera, "synthetic");
  EXPECT_EQ(f.scene_type, "synthetic");
  // json-files/000000000-masks.json: x_axis_rads 1.2112585306167603, y_axis_rads 0.7428327202796936
  EXPECT_NEAR(f.intrinsics.fx, 960.0 / std::tan(1.2112585306167603 / 2), 1e-9);
  EXPECT_NEAR(f.intrinsics.fy, 540.0 / std::tan(0.7428327202796936 / 2), 1e-9);
  EXPECT_NEAR(f.intrinsics.fx, 1386.4160255812183, 1e-6);
  EXPECT_NEAR(f.intrinsics.fy, 1386.4159740053753, 1e-6);
  EXPECT_DOUBLE_EQ(f.intrinsics.cx, 960);
  EXPECT_DOUBLE_EQ(f.intrinsics.cy, 540);
  // GT from depth-imgs-rectified: every pixel valid; input = GT with the mask deleted.
  const DepthFacts gt = facts(f.gt_depth);
  EXPECT_EQ(gt.valid, 1920 * 1080);
  EXPECT_NEAR(gt.min, 0.518066, 1e-6);
  EXPECT_NEAR(gt.max, 1.787109, 1e-6);
  EXPECT_EQ(cv::countNonZero(f.mask), 153144);
  EXPECT_EQ(facts(f.raw_depth).valid, 1920 * 1080 - 153144);
  cv::Mat raw_in_mask = cv::Mat::zeros(f.raw_depth.size(), CV_32FC1);
  f.raw_depth.copyTo(raw_in_mask, f.mask);
  EXPECT_EQ(cv::countNonZero(raw_in_mask), 0);
  EXPECT_TRUE(f.sources.raw_depth.empty());
}

TEST(ClearGraspSample, ConcurrentLoadsAgree) {
  REQUIRE_SAMPLE(root);
  const auto dataset = open_dataset({"cleargrasp", root, {}, {}, {"real-val"}});
  std::vector<Frame> frames(dataset->size());
  std::vector<std::thread> threads;
  for (std::size_t i = 0; i < dataset->size(); ++i)
    threads.emplace_back([&, i] { frames[i] = dataset->load(i); });
  for (auto& t : threads) t.join();
  for (std::size_t i = 0; i < dataset->size(); ++i) {
    const Frame again = dataset->load(i);
    EXPECT_EQ(cv::norm(frames[i].gt_depth, again.gt_depth, cv::NORM_INF), 0.0);
    EXPECT_EQ(frames[i].gt_non_finite, again.gt_non_finite);
  }
}

}  // namespace
}  // namespace hdc::io
