#include "metrics/accumulator.h"

#include "metrics/error.h"

namespace hdc::metrics {

void PooledSums::add(const PixelSums& s) {
  pixels_ += s.pixels;
  squared_.add(s.sum_squared_error);
  absolute_.add(s.sum_absolute_error);
  relative_.add(s.sum_relative_error);
  for (int k = 0; k < 3; ++k) within_[k] += s.within_threshold[k];
  invalid_ += s.invalid_predictions;
}

void PooledSums::merge(const PooledSums& o) {
  pixels_ += o.pixels_;
  squared_.merge(o.squared_);
  absolute_.merge(o.absolute_);
  relative_.merge(o.relative_);
  for (int k = 0; k < 3; ++k) within_[k] += o.within_[k];
  invalid_ += o.invalid_;
}

PixelSums PooledSums::total() const {
  PixelSums s;
  s.pixels = pixels_;
  s.sum_squared_error = squared_.value();
  s.sum_absolute_error = absolute_.value();
  s.sum_relative_error = relative_.value();
  s.within_threshold = within_;
  s.invalid_predictions = invalid_;
  return s;
}

void FrameMean::add(const std::optional<MetricValues>& v, EmptyMaskRule rule) {
  if (!v) {
    ++empty_;
    switch (rule) {
      case EmptyMaskRule::kExclude:
        return;
      case EmptyMaskRule::kZeroErrorFullDelta:  // error 0, every threshold met
        for (int k = 3; k < 6; ++k) sums_[k].add(100.0);
        break;
      case EmptyMaskRule::kZeroErrorZeroDelta:  // sum / (0 + eps): all six values 0
        break;
      case EmptyMaskRule::kNan:  // 0/0: the whole mean becomes NaN upstream
        nan_ = true;
        break;
    }
    ++frames_;
    return;
  }
  ++frames_;
  sums_[0].add(v->rmse);
  sums_[1].add(v->rel);
  sums_[2].add(v->mae);
  sums_[3].add(v->d105);
  sums_[4].add(v->d110);
  sums_[5].add(v->d125);
}

void FrameMean::merge(const FrameMean& o) {
  frames_ += o.frames_;
  empty_ += o.empty_;
  nan_ = nan_ || o.nan_;
  for (int k = 0; k < 6; ++k) sums_[k].merge(o.sums_[k]);
}

std::optional<MetricValues> FrameMean::mean() const {
  if (frames_ == 0 || nan_) return std::nullopt;
  const double n = static_cast<double>(frames_);
  return MetricValues{sums_[0].value() / n, sums_[1].value() / n, sums_[2].value() / n,
                      sums_[3].value() / n, sums_[4].value() / n, sums_[5].value() / n};
}

DatasetAccumulator::DatasetAccumulator(const Protocol& protocol)
    : bin_edges_(protocol.depth_bin_edges),
      empty_mask_(protocol.empty_mask),
      failed_frame_(protocol.failed_frame) {
  bins_.resize(bin_edges_.size() >= 2 ? bin_edges_.size() - 1 : 0);
}

void DatasetAccumulator::add(const FrameScore& score) {
  if (score.bins.size() != bins_.size()) {
    throw MetricsError("DatasetAccumulator: frame score has " + std::to_string(score.bins.size()) +
                       " depth bins, protocol has " + std::to_string(bins_.size()));
  }
  object_mean_.add(metric_values(score.object), empty_mask_);
  whole_mean_.add(metric_values(score.whole), empty_mask_);
  object_pooled_.add(score.object);
  for (std::size_t k = 0; k < bins_.size(); ++k) bins_[k].add(score.bins[k]);
}

void DatasetAccumulator::add_failed() {
  if (failed_frame_ != FailedFrameRule::kCountAsZero) return;
  object_mean_.add_zero();
  whole_mean_.add_zero();
}

void DatasetAccumulator::merge(const DatasetAccumulator& o) {
  if (o.bin_edges_ != bin_edges_ || o.empty_mask_ != empty_mask_ ||
      o.failed_frame_ != failed_frame_) {
    throw MetricsError("DatasetAccumulator: cannot merge results of different protocols");
  }
  object_mean_.merge(o.object_mean_);
  whole_mean_.merge(o.whole_mean_);
  object_pooled_.merge(o.object_pooled_);
  for (std::size_t k = 0; k < bins_.size(); ++k) bins_[k].merge(o.bins_[k]);
}

DatasetSummary DatasetAccumulator::summary() const {
  DatasetSummary s;
  s.frames = object_mean_.frames();
  s.empty_mask = object_mean_.empty();
  s.whole_image_frames = whole_mean_.frames();
  s.whole_image_empty = whole_mean_.empty();
  const PixelSums pooled = object_pooled_.total();
  s.pixels = pooled.pixels;
  s.invalid_predictions = pooled.invalid_predictions;
  s.metrics = object_mean_.mean();
  s.whole_image = whole_mean_.mean();
  s.pooled = metric_values(pooled);
  for (std::size_t k = 0; k < bins_.size(); ++k) {
    const PixelSums b = bins_[k].total();
    s.depth_bins.push_back({bin_edges_[k], bin_edges_[k + 1], b.pixels, metric_values(b)});
  }
  return s;
}

}  // namespace hdc::metrics
