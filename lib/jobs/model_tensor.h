// The one conversion between OpenCV images and the model runner's tensors (the main job's
// model methods, `hdc-eval run-model`, the Python module's predict_frame).
#pragma once

#include <opencv2/core.hpp>
#include <string>

#include "metrics/model_input.h"
#include "model/tensor.h"

namespace hdc::jobs {

// Depth (1, H, W) from a CV_32FC1 image (metres).
model::Tensor depth_tensor(const cv::Mat& depth);
// RGB (1, 3, H, W) in [0, 1] from an 8-bit 3-channel image in R, G, B order: value / 255.
model::Tensor rgb_tensor(const cv::Mat& rgb);

struct ModelTensors {
  model::Tensor rgb;    // (1, 3, H, W)
  model::Tensor depth;  // (1, H, W)
};
// A frame's model input (metrics::model_input) as the runner's input tensors.
ModelTensors model_tensors(const metrics::ModelInput& input);

// The value checks of a model input given by the user (run-model's files, the Python module's
// Model.predict): out-of-range inputs give a prediction of hundreds of metres without a word, so
// they are refused. RGB must be in [0, 1] (an 8-bit image saved as float is named), depth in
// metres (values beyond 20 m are taken for millimetres); NaN, Inf and negative values are
// refused. Throws io::IoError naming `where` (the file, or "rgb" / "depth").
void check_model_rgb(const model::Tensor& rgb, const std::string& where);
void check_model_depth(const model::Tensor& depth, const std::string& where);

// The runner's output (..., H, W) as a CV_32FC1 image (its last two dimensions).
cv::Mat prediction_image(const model::Tensor& output);

}  // namespace hdc::jobs
