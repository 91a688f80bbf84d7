// What the TransCG-family networks are given for a frame under a protocol (the main job's model
// methods, the Python module and the trainer's validation all prepare inputs with this).
#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "io/frame.h"
#include "metrics/protocol.h"

namespace hdc::metrics {

struct ModelInput {
  int width = 0;  // the protocol's model input size
  int height = 0;
  std::vector<float> rgb;  // planar R, G, B (3 x height x width), value / 255 in [0, 1]
  cv::Mat depth;           // CV_32FC1 metres, prepared by prepare_input_depth
};

// RGB resized to the protocol's model input size by its rgb_input rule (8-bit or float32 first,
// bilinear or nearest) and divided by 255; sensor depth resized with the floor nearest rule (resize_nearest), then
// prepare_input_depth. Throws MetricsError naming the frame when it has no 8-bit RGB.
ModelInput model_input(const io::Frame& frame, const Protocol& protocol);

}  // namespace hdc::metrics
