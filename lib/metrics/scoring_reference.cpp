#include "metrics/scoring_reference.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <string>

#include "metrics/error.h"
#include "metrics/nearest_resize.h"

namespace hdc::metrics {
namespace {

void require(const cv::Mat& m, int type, const std::string& part, const io::Frame& frame) {
  if (m.empty()) throw MetricsError("frame " + frame.id + ": " + part + " is missing");
  if (m.type() != type) {
    throw MetricsError("frame " + frame.id + ": " + part + " has OpenCV type " +
                       std::to_string(m.type()) + ", expected " + std::to_string(type));
  }
}

}  // namespace

cv::Mat resize_to_scoring_size(const cv::Mat& image, const Protocol& p) {
  if (p.loader_width > 0 && !(image.cols == p.score_width && image.rows == p.score_height)) {
    return resize_nearest(resize_nearest(image, p.loader_width, p.loader_height), p.score_width,
                          p.score_height);
  }
  return resize_nearest(image, p.score_width, p.score_height);
}

cv::Mat prepare_input_depth(const cv::Mat& raw_depth, const Protocol& p) {
  if (raw_depth.type() != CV_32FC1) throw MetricsError("input depth must be CV_32FC1");
  cv::Mat out(raw_depth.size(), CV_32FC1);
  const bool clamp = p.input_above_max == "clamp";
  const float lo = static_cast<float>(p.input_min_depth);
  const float hi = static_cast<float>(p.input_max_depth);
  for (int y = 0; y < raw_depth.rows; ++y) {
    const float* in = raw_depth.ptr<float>(y);
    float* o = out.ptr<float>(y);
    for (int x = 0; x < raw_depth.cols; ++x) {
      float d = in[x];
      if (!std::isfinite(d) || d < 0.0f) d = 0.0f;
      if (d < lo) d = 0.0f;
      if (hi > 0.0f && d > hi) d = clamp ? hi : 0.0f;
      o[x] = d;
    }
  }
  return out;
}

ScoringReference prepare_reference(const io::Frame& frame, const Protocol& p) {
  require(frame.gt_depth, CV_32FC1, "GT depth", frame);
  require(frame.mask, CV_8UC1, "mask", frame);
  if (frame.mask.size() != frame.gt_depth.size()) {
    throw MetricsError("frame " + frame.id + ": mask and GT depth differ in size");
  }
  const int w = p.score_width;
  const int h = p.score_height;
  ScoringReference ref;
  const cv::Mat gt = resize_to_scoring_size(frame.gt_depth, p);
  const cv::Mat mask = resize_to_scoring_size(frame.mask, p);
  ref.mask = mask;
  ref.gt.create(h, w, CV_32FC1);
  ref.valid.create(h, w, CV_8UC1);
  ref.object.create(h, w, CV_8UC1);
  const float lo = static_cast<float>(p.gt_min_depth);
  const float hi = static_cast<float>(p.gt_max_depth);
  const float vmin = static_cast<float>(p.valid_gt_min);
  for (int y = 0; y < h; ++y) {
    const float* g_in = gt.ptr<float>(y);
    const std::uint8_t* m_in = mask.ptr<std::uint8_t>(y);
    float* g_out = ref.gt.ptr<float>(y);
    std::uint8_t* v_out = ref.valid.ptr<std::uint8_t>(y);
    std::uint8_t* o_out = ref.object.ptr<std::uint8_t>(y);
    for (int x = 0; x < w; ++x) {
      float g = g_in[x];
      if (!std::isfinite(g) || g < 0.0f) g = 0.0f;
      if (lo > 0.0f && g < lo) g = 0.0f;
      if (hi > 0.0f && g > hi) g = 0.0f;
      const bool valid = p.valid_gt_min_inclusive ? g >= vmin : g > vmin;
      // A valid pixel always has GT > 0, so every division in score_frame() is well defined.
      const bool usable = valid && g > 0.0f;
      g_out[x] = g;
      v_out[x] = usable ? 255 : 0;
      o_out[x] = (usable && m_in[x] > 0) ? 255 : 0;
    }
  }
  if (!frame.raw_depth.empty()) {
    require(frame.raw_depth, CV_32FC1, "raw depth", frame);
    ref.input_depth = prepare_input_depth(resize_to_scoring_size(frame.raw_depth, p), p);
  }
  return ref;
}

namespace {

std::string size_text(cv::Size s) {
  return std::to_string(s.width) + "x" + std::to_string(s.height);
}

// `a` has the aspect ratio of `reference` to within 1 % (a scaled copy, rounded).
bool same_aspect(cv::Size a, cv::Size reference) {
  if (reference.width <= 0 || reference.height <= 0 || a.width <= 0 || a.height <= 0) return false;
  const double ratio = (static_cast<double>(a.width) * reference.height) /
                       (static_cast<double>(a.height) * reference.width);
  return std::abs(ratio - 1.0) <= 0.01;
}

}  // namespace

void check_prediction_shape(cv::Size prediction, cv::Size frame, const Protocol& protocol,
                            const std::string& frame_id, const std::string& source) {
  const cv::Size loader(protocol.loader_width, protocol.loader_height);
  const cv::Size scoring(protocol.score_width, protocol.score_height);
  const cv::Size model(protocol.model_input_width, protocol.model_input_height);
  if (prediction == frame || same_aspect(prediction, frame) || same_aspect(prediction, loader) ||
      same_aspect(prediction, scoring) || same_aspect(prediction, model))
    return;
  std::string shapes = "the frame's " + size_text(frame);
  if (model.width > 0) shapes += ", the model input size " + size_text(model);
  if (loader.width > 0) shapes += ", the protocol's loader size " + size_text(loader);
  if (scoring.width > 0) shapes += ", its scoring size " + size_text(scoring);
  throw MetricsError("frame " + frame_id + ": prediction is " + size_text(prediction) +
                     (source.empty() ? std::string() : " (" + source + ")") +
                     ", which has the aspect ratio of none of " + shapes +
                     "; resizing it would stretch it (a prediction of another frame or a "
                     "transposed array?)");
}

cv::Mat prediction_at_scoring_size(const cv::Mat& prediction, const Protocol& p,
                                   const std::string& frame_id) {
  if (prediction.empty()) throw MetricsError("frame " + frame_id + ": empty prediction");
  cv::Mat pred = prediction;
  if (pred.type() == CV_64FC1) {
    pred.convertTo(pred, CV_32FC1);
  } else if (pred.type() != CV_32FC1) {
    throw MetricsError("frame " + frame_id + ": prediction must be a single-channel float image");
  }
  return resize_to_scoring_size(pred, p);
}

}  // namespace hdc::metrics
