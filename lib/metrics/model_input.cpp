#include "metrics/model_input.h"

#include <opencv2/imgproc.hpp>

#include "metrics/error.h"
#include "metrics/nearest_resize.h"
#include "metrics/scoring_reference.h"

namespace hdc::metrics {
namespace {

// The RGB at model input size as float32 in 0..255, by the protocol's rule: resizing the 8-bit
// image rounds every interpolated value to an integer, resizing its float32 copy does not (up to
// 0.5/255 per channel, 3.4e-4 m in TDCNet's predictions on TransCG frames).
cv::Mat model_rgb(const cv::Mat& rgb8, int w, int h, RgbInput rule) {
  cv::Mat out;
  switch (rule) {
    case RgbInput::kU8Bilinear: {
      cv::Mat small;
      cv::resize(rgb8, small, cv::Size(w, h), 0, 0, cv::INTER_LINEAR);
      small.convertTo(out, CV_32FC3);
      break;
    }
    case RgbInput::kF32Bilinear: {
      cv::Mat f;
      rgb8.convertTo(f, CV_32FC3);
      cv::resize(f, out, cv::Size(w, h), 0, 0, cv::INTER_LINEAR);
      break;
    }
    case RgbInput::kF32Nearest:
      resize_nearest(rgb8, w, h).convertTo(out, CV_32FC3);
      break;
  }
  return out;
}

}  // namespace

ModelInput model_input(const io::Frame& frame, const Protocol& protocol) {
  const int w = protocol.model_input_width, h = protocol.model_input_height;
  if (frame.rgb.empty() || frame.rgb.type() != CV_8UC3)
    throw MetricsError("frame " + frame.id + ": model input needs 8-bit RGB");
  const cv::Mat rgb = model_rgb(frame.rgb, w, h, protocol.rgb_input);
  ModelInput input;
  input.width = w;
  input.height = h;
  input.rgb.resize(static_cast<std::size_t>(3) * w * h);
  const std::size_t plane = static_cast<std::size_t>(w) * h;
  for (int y = 0; y < h; ++y) {
    const cv::Vec3f* p = rgb.ptr<cv::Vec3f>(y);
    for (int x = 0; x < w; ++x)
      for (int c = 0; c < 3; ++c)
        input.rgb[c * plane + static_cast<std::size_t>(y) * w + x] = p[x][c] / 255.0f;
  }
  input.depth = prepare_input_depth(resize_nearest(frame.raw_depth, w, h), protocol);
  return input;
}

}  // namespace hdc::metrics
