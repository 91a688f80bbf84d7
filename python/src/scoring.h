// Scoring one prediction of one frame, exactly as the evaluation loop does it
// (metrics/evaluation.cpp): the protocol's reference, the prediction resized to the scoring
// size, score_frame().
#pragma once

#include <pybind11/pybind11.h>

#include <opencv2/core.hpp>
#include <string>

#include "io/frame.h"
#include "metrics/frame_metrics.h"
#include "metrics/protocol.h"
#include "metrics/scoring_reference.h"

namespace hdc::python {

metrics::FrameScore score_prediction(const cv::Mat& prediction, const io::Frame& frame,
                                     const metrics::ScoringReference& reference,
                                     const metrics::Protocol& protocol);

// The per_frame.csv values of a score: frame_id, pixels, rmse, rel, mae, d105, d110, d125 (None
// for an empty object set).
pybind11::dict per_frame_values(const std::string& frame_id, const metrics::FrameScore& score);

}  // namespace hdc::python
