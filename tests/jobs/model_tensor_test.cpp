// The one cv::Mat <-> model::Tensor conversion.
#include "jobs/model_tensor.h"

#include <gtest/gtest.h>

#include "jobs/error.h"

namespace {

TEST(ModelTensor, RgbIsPlanarOverTwoFiftyFiveAndDepthIsCopied) {
  cv::Mat rgb(2, 3, CV_8UC3);
  for (int y = 0; y < 2; ++y)
    for (int x = 0; x < 3; ++x) rgb.at<cv::Vec3b>(y, x) = cv::Vec3b(10 * x, 100 + y, 255);
  const auto t = hdc::jobs::rgb_tensor(rgb);
  ASSERT_EQ(t.shape(), (std::vector<std::int64_t>{1, 3, 2, 3}));
  EXPECT_FLOAT_EQ(t.at(0, 1, 2), 20.0f / 255.0f);
  EXPECT_FLOAT_EQ(t.at(1, 1, 2), 101.0f / 255.0f);
  EXPECT_FLOAT_EQ(t.at(2, 0, 0), 1.0f);

  cv::Mat depth(2, 3, CV_32FC1);
  for (int i = 0; i < 6; ++i) depth.at<float>(i / 3, i % 3) = 0.5f + i;
  const auto d = hdc::jobs::depth_tensor(depth);
  ASSERT_EQ(d.shape(), (std::vector<std::int64_t>{1, 2, 3}));
  EXPECT_FLOAT_EQ(d.data()[4], 4.5f);
  // And back: the last two dimensions as an image.
  const cv::Mat back = hdc::jobs::prediction_image(d);
  EXPECT_EQ(cv::norm(back, depth, cv::NORM_INF), 0.0);

  EXPECT_THROW(hdc::jobs::rgb_tensor(depth), hdc::jobs::JobError);
  EXPECT_THROW(hdc::jobs::depth_tensor(rgb), hdc::jobs::JobError);
}

TEST(ModelTensor, ModelInputBecomesTheRunnersTensors) {
  hdc::metrics::ModelInput input;
  input.width = 2;
  input.height = 1;
  input.rgb = {0.1f, 0.2f, 0.3f, 0.4f, 0.5f, 0.6f};
  input.depth = cv::Mat(1, 2, CV_32FC1, cv::Scalar(0.7));
  const auto t = hdc::jobs::model_tensors(input);
  ASSERT_EQ(t.rgb.shape(), (std::vector<std::int64_t>{1, 3, 1, 2}));
  EXPECT_FLOAT_EQ(t.rgb.at(2, 0, 1), 0.6f);
  ASSERT_EQ(t.depth.shape(), (std::vector<std::int64_t>{1, 1, 2}));
  EXPECT_FLOAT_EQ(t.depth.data()[1], 0.7f);
}

}  // namespace
