// Scoring one prediction of one frame, exactly as the evaluation loop does it
// (runs/evaluation.cpp): the shape check, the protocol's reference, the prediction resized to
// the scoring size, score_frame() and, where asked, the extra metrics (score_extras()).
#pragma once

#include <pybind11/pybind11.h>

#include <opencv2/core.hpp>
#include <optional>
#include <string>

#include "io/frame.h"
#include "metrics/extra_metrics.h"
#include "metrics/frame_metrics.h"
#include "metrics/protocol.h"
#include "metrics/scoring_reference.h"

namespace hdc::python {

struct ScoredPrediction {
  metrics::FrameScore score;
  std::optional<metrics::ExtraFrameScore> extra;  // with extra.enabled only
};

// `source` names where the prediction came from in a refused shape's message.
ScoredPrediction score_prediction(const cv::Mat& prediction, const io::Frame& frame,
                                  const metrics::ScoringReference& reference,
                                  const metrics::Protocol& protocol,
                                  const metrics::ExtraOptions& extra, const std::string& source);

// The extra-metric options of score() and Evaluator: extra_metrics (3D, normals, boundary) and
// aligned (also the scale/shift-aligned metrics; implies extra_metrics), as the main job's
// --extra-metrics and --aligned.
metrics::ExtraOptions extra_options(bool extra_metrics, bool aligned);

// The per_frame.csv values of a score: frame_id, pixels, rmse, rel, mae, d105, d110, d125 (None
// for an empty object set) and, with extras, their per_frame.csv columns (None where absent)
// plus "extra_absent": {group: reason} for the groups not computable on this frame.
// Python's UserWarning for a units-check finding of `scored` ("" = none: no warning), naming
// `subject` ("frame X", "method M, frame X"). Raises if the warning is turned into an error.
void warn_units(const ScoredPrediction& scored, const std::string& subject);

pybind11::dict per_frame_values(const std::string& frame_id, const ScoredPrediction& scored);

}  // namespace hdc::python
