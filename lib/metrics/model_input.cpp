#include "metrics/model_input.h"

#include <opencv2/imgproc.hpp>

#include "metrics/error.h"
#include "metrics/nearest_resize.h"
#include "metrics/scoring_reference.h"

namespace hdc::metrics {

ModelInput model_input(const io::Frame& frame, const Protocol& protocol) {
  const int w = protocol.model_input_width, h = protocol.model_input_height;
  if (frame.rgb.empty() || frame.rgb.type() != CV_8UC3)
    throw MetricsError("frame " + frame.id + ": model input needs 8-bit RGB");
  cv::Mat rgb;
  cv::resize(frame.rgb, rgb, cv::Size(w, h), 0, 0, cv::INTER_LINEAR);
  ModelInput input;
  input.width = w;
  input.height = h;
  input.rgb.resize(static_cast<std::size_t>(3) * w * h);
  const std::size_t plane = static_cast<std::size_t>(w) * h;
  for (int y = 0; y < h; ++y) {
    const cv::Vec3b* p = rgb.ptr<cv::Vec3b>(y);
    for (int x = 0; x < w; ++x)
      for (int c = 0; c < 3; ++c)
        input.rgb[c * plane + static_cast<std::size_t>(y) * w + x] =
            static_cast<float>(p[x][c]) / 255.0f;
  }
  input.depth = prepare_input_depth(resize_nearest(frame.raw_depth, w, h), protocol);
  return input;
}

}  // namespace hdc::metrics
