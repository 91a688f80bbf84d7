#include "jobs/model_tensor.h"

#include <algorithm>
#include <cmath>
#include <cstddef>

#include "io/error.h"
#include "jobs/error.h"

namespace hdc::jobs {
namespace {

// The limits leave room for rounding, not for another unit.
constexpr float kMaxRgb = 1.0f + 1e-3f;
constexpr float kMaxDepthMetres = 20.0f;  // beyond any RGB-D sensor; millimetres are >= 100

float max_value(const model::Tensor& t, const std::string& where, const char* what) {
  float hi = 0.0f, lo = 0.0f;
  for (std::int64_t i = 0; i < t.size(); ++i) {
    const float v = t.data()[i];
    if (!std::isfinite(v)) throw io::IoError(where, std::string(what) + " holds NaN or Inf values");
    hi = std::max(hi, v);
    lo = std::min(lo, v);
  }
  if (lo < -1e-3f)
    throw io::IoError(
        where, std::string(what) + " holds negative values (down to " + std::to_string(lo) + ")");
  return hi;
}

}  // namespace

void check_model_rgb(const model::Tensor& t, const std::string& where) {
  const float hi = max_value(t, where, "rgb array");
  if (hi > kMaxRgb)
    throw io::IoError(where, "rgb values reach " + std::to_string(hi) +
                                 ", the network expects 0..1 (an 8-bit image saved as float? "
                                 "divide it by 255)");
}

void check_model_depth(const model::Tensor& t, const std::string& where) {
  const float hi = max_value(t, where, "depth");
  if (hi > kMaxDepthMetres)
    throw io::IoError(where, "depth reaches " + std::to_string(hi) +
                                 " m, beyond any RGB-D sensor (millimetres where metres are "
                                 "expected? depth is in metres; run-model scales a 16-bit PNG "
                                 "by --depth-scale)");
}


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
