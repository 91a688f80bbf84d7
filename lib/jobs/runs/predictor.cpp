#include "runs/predictor.h"

#include <opencv2/imgproc.hpp>
#include <opencv2/photo.hpp>

#include "metrics/error.h"

namespace hdc::runs {
namespace {

class StorePredictor final : public Predictor {
 public:
  StorePredictor(std::string name, std::unique_ptr<io::PredictionSource> source)
      : name_(std::move(name)), source_(std::move(source)) {}
  const std::string& name() const override { return name_; }
  std::string kind() const override { return "store"; }
  std::string source() const override { return source_->path().string(); }
  cv::Mat predict(const io::Frame& frame, const ScoringReference&) const override {
    return source_->read(frame.id);
  }

 private:
  std::string name_;
  std::unique_ptr<io::PredictionSource> source_;
};

const cv::Mat& sensor_depth(const io::Frame& frame, const ScoringReference& reference,
                            const std::string& method) {
  if (reference.input_depth.empty()) {
    throw MetricsError("frame " + frame.id + ": method '" + method +
                       "' needs sensor depth, the frame has none");
  }
  return reference.input_depth;
}

class RawPredictor final : public Predictor {
 public:
  explicit RawPredictor(std::string name) : name_(std::move(name)) {}
  const std::string& name() const override { return name_; }
  std::string kind() const override { return "raw"; }
  cv::Mat predict(const io::Frame& frame, const ScoringReference& reference) const override {
    return sensor_depth(frame, reference, name_);
  }

 private:
  std::string name_;
};

class InpaintPredictor final : public Predictor {
 public:
  explicit InpaintPredictor(std::string name) : name_(std::move(name)) {}
  const std::string& name() const override { return name_; }
  std::string kind() const override { return "inpaint"; }
  std::string source() const override {
    return "cv::inpaint NS (Navier-Stokes) radius 5 px on prepared sensor depth at scoring size; "
           "holes = "
           "(depth == 0) OR object mask";
  }
  cv::Mat predict(const io::Frame& frame, const ScoringReference& reference) const override {
    const cv::Mat& depth = sensor_depth(frame, reference, name_);
    cv::Mat holes = (depth == 0.0f);
    cv::bitwise_or(holes, reference.mask, holes);
    if (cv::countNonZero(holes) == holes.rows * holes.cols) {
      return cv::Mat::zeros(depth.size(), CV_32FC1);
    }
    cv::Mat filled;
    cv::inpaint(depth, holes, filled, kInpaintRadius, cv::INPAINT_NS);
    return filled;
  }

 private:
  std::string name_;
};

}  // namespace

std::unique_ptr<Predictor> make_store_predictor(std::string name,
                                                std::unique_ptr<io::PredictionSource> source) {
  if (!source) throw MetricsError("store predictor '" + name + "' has no source");
  return std::make_unique<StorePredictor>(std::move(name), std::move(source));
}

std::unique_ptr<Predictor> make_raw_predictor(std::string name) {
  return std::make_unique<RawPredictor>(std::move(name));
}

std::unique_ptr<Predictor> make_inpaint_predictor(std::string name) {
  return std::make_unique<InpaintPredictor>(std::move(name));
}

}  // namespace hdc::runs
