#include "jobs/model_tensor.h"

#include <algorithm>
#include <cstddef>

#include "jobs/error.h"

namespace hdc::jobs {

model::Tensor depth_tensor(const cv::Mat& depth) {
  if (depth.type() != CV_32FC1) throw JobError("depth_tensor: expected CV_32FC1");
  const int h = depth.rows, w = depth.cols;
  model::Tensor t({1, h, w});
  for (int y = 0; y < h; ++y) {
    const float* d = depth.ptr<float>(y);
    std::copy(d, d + w, t.data() + static_cast<std::ptrdiff_t>(y) * w);
  }
  return t;
}

model::Tensor rgb_tensor(const cv::Mat& rgb) {
  if (rgb.type() != CV_8UC3) throw JobError("rgb_tensor: expected CV_8UC3");
  model::Tensor t = model::Tensor::map(3, rgb.rows, rgb.cols);
  for (int y = 0; y < rgb.rows; ++y) {
    const cv::Vec3b* row = rgb.ptr<cv::Vec3b>(y);
    for (int x = 0; x < rgb.cols; ++x)
      for (int c = 0; c < 3; ++c) t.at(c, y, x) = static_cast<float>(row[x][c]) / 255.0f;
  }
  return t;
}

ModelTensors model_tensors(const metrics::ModelInput& input) {
  ModelTensors t{model::Tensor::map(3, input.height, input.width), depth_tensor(input.depth)};
  std::copy(input.rgb.begin(), input.rgb.end(), t.rgb.data());
  return t;
}

cv::Mat prediction_image(const model::Tensor& output) {
  const int h = static_cast<int>(output.dim(output.rank() - 2)),
            w = static_cast<int>(output.dim(output.rank() - 1));
  cv::Mat image(h, w, CV_32FC1);
  std::copy(output.data(), output.data() + static_cast<std::ptrdiff_t>(h) * w, image.ptr<float>());
  return image;
}

}  // namespace hdc::jobs
