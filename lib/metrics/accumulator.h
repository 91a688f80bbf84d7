// Dataset aggregation of per-frame scores: mean of per-frame metrics (the published rule),
// pixel-pooled metrics and the GT-depth-bin breakdown. Mergeable: accumulating two halves and
// merging them gives the whole to ~1e-15 relative, whatever the order of frames or merges.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <vector>

#include "metrics/compensated_sum.h"
#include "metrics/frame_metrics.h"
#include "metrics/protocol.h"

namespace hdc::metrics {

// PixelSums summed over frames, with compensated floating-point sums.
class PooledSums {
 public:
  void add(const PixelSums& sums);
  void merge(const PooledSums& other);
  PixelSums total() const;

 private:
  std::uint64_t pixels_ = 0;
  CompensatedSum squared_;
  CompensatedSum absolute_;
  CompensatedSum relative_;
  std::array<std::uint64_t, 3> within_ = {0, 0, 0};
  std::uint64_t invalid_ = 0;
};

// Mean over frames of per-frame MetricValues for one pixel set, with the empty-set rule.
class FrameMean {
 public:
  void add(const std::optional<MetricValues>& frame_values, EmptyMaskRule rule);
  // A frame counted with every value 0 (FailedFrameRule::kCountAsZero).
  void add_zero() { ++frames_; }
  void merge(const FrameMean& other);
  std::uint64_t frames() const { return frames_; }  // frames in the mean
  std::uint64_t empty() const { return empty_; }    // frames whose set was empty
  // nullopt when frames() == 0, or under EmptyMaskRule::kNan when a frame was empty (the
  // upstream mean is NaN; no NaN ever reaches an output).
  std::optional<MetricValues> mean() const;

 private:
  std::uint64_t frames_ = 0;
  std::uint64_t empty_ = 0;
  bool nan_ = false;
  std::array<CompensatedSum, 6> sums_;
};

struct DepthBinSummary {
  double lo = 0.0;
  double hi = 0.0;
  std::uint64_t pixels = 0;
  std::optional<MetricValues> metrics;  // nullopt for an empty bin
};

struct DatasetSummary {
  std::uint64_t frames = 0;      // frames in the headline mean (empty ones included unless the
                                 // protocol's empty-mask rule is `exclude`)
  std::uint64_t empty_mask = 0;  // frames whose object set was empty
  std::uint64_t whole_image_frames = 0;
  std::uint64_t whole_image_empty = 0;
  std::uint64_t pixels = 0;                 // object-set pixels over all frames
  std::uint64_t invalid_predictions = 0;    // of which the prediction was non-finite or <= 0
  std::optional<MetricValues> metrics;      // mean of per-frame values, object set
  std::optional<MetricValues> whole_image;  // mean of per-frame values, valid-GT set
  std::optional<MetricValues> pooled;       // pixel-pooled over the object set
  std::vector<DepthBinSummary> depth_bins;  // pixel-pooled per GT bin, object set
};

class DatasetAccumulator {
 public:
  explicit DatasetAccumulator(const Protocol& protocol);

  void add(const FrameScore& score);
  // A frame the method could not predict: nothing under FailedFrameRule::kExclude; a frame with
  // every value 0 in both means under kCountAsZero (pooled sums and bins are unchanged).
  void add_failed();
  // `other` must come from the same protocol (same bins, same empty-mask rule).
  void merge(const DatasetAccumulator& other);
  DatasetSummary summary() const;

 private:
  std::vector<double> bin_edges_;
  EmptyMaskRule empty_mask_;
  FailedFrameRule failed_frame_;
  FrameMean object_mean_;
  FrameMean whole_mean_;
  PooledSums object_pooled_;
  std::vector<PooledSums> bins_;
};

}  // namespace hdc::metrics
