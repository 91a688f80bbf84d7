// A frame's reference data (GT, masks, sensor input) at scoring resolution, prepared by the
// rules of a protocol.
#pragma once

#include <opencv2/core.hpp>

#include "io/frame.h"
#include "metrics/protocol.h"

namespace hdc::metrics {

struct ScoringReference {
  cv::Mat gt;           // CV_32FC1 metres; 0 where there is no usable GT
  cv::Mat mask;         // CV_8UC1, the frame's object mask resized (255 = object)
  cv::Mat valid;        // CV_8UC1, 255 = the zero mask (valid GT): whole-image pixel set
  cv::Mat object;       // CV_8UC1, 255 = object mask AND valid GT: the headline pixel set
  cv::Mat input_depth;  // CV_32FC1 metres: the prepared sensor depth (see prepare_input_depth)
};

// The protocol's resize chain (resize_nearest): to the loader size first where the protocol has
// one, then to the scoring size. An image already at the scoring size is returned as it is.
cv::Mat resize_to_scoring_size(const cv::Mat& image, const Protocol& protocol);

// Resizes GT, mask and raw depth to the scoring size (resize_to_scoring_size), then applies the
// protocol: GT non-finite -> 0, outside [gt_min_depth, gt_max_depth] -> 0 (where set), valid =
// GT >= / > valid_gt_min, object = valid AND mask > 0. Throws MetricsError naming the frame
// when a part is missing or has the wrong type.
ScoringReference prepare_reference(const io::Frame& frame, const Protocol& protocol);

// Sensor depth as the protocol feeds it to a model (any resolution, pixel-wise): non-finite or
// negative -> 0, below input_min_depth -> 0, above input_max_depth -> 0 or clamped.
cv::Mat prepare_input_depth(const cv::Mat& raw_depth, const Protocol& protocol);

// Refuses a prediction whose shape no documented resize explains: it must have the aspect ratio
// (to within 1 %: a scaled, rounded copy) of the frame, of the protocol's loader, scoring or
// model input size; anything else (a 7x1000 or 3x3 array for a 1280x720 frame) would be stretched and scored
// as if it were a depth map of this frame. Throws MetricsError naming the frame, the sizes and
// `source` (where the prediction came from).
void check_prediction_shape(cv::Size prediction, cv::Size frame, const Protocol& protocol,
                            const std::string& frame_id, const std::string& source);

// A prediction (CV_32FC1 metres, any size; CV_64FC1 accepted and converted) resized to the
// scoring size (resize_to_scoring_size). Values are not altered: invalid ones are handled by
// score_frame().
cv::Mat prediction_at_scoring_size(const cv::Mat& prediction, const Protocol& protocol,
                                   const std::string& frame_id);

}  // namespace hdc::metrics
