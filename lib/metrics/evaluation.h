// The evaluation loop: every frame of a dataset, every method, scored under one protocol.
// Frames are decoded, prepared, predicted and scored in parallel (TBB pipeline, bounded number
// of frames in flight); results are aggregated in frame order, so the output does not depend on
// the thread count.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "io/dataset.h"
#include "io/load_policy.h"
#include "metrics/accumulator.h"
#include "metrics/frame_metrics.h"
#include "metrics/predictor.h"
#include "metrics/protocol.h"

namespace hdc::metrics {

struct EvaluationProgress {
  std::size_t done = 0;   // frames finished (all methods)
  std::size_t total = 0;  // frames to evaluate
  double elapsed_seconds = 0.0;
};

struct EvaluationOptions {
  Protocol protocol;
  // fail: the first unreadable frame or missing prediction stops the run with its error;
  // skip: it is counted (per method) and reported, the rest is evaluated.
  io::OnError on_error = io::OnError::kFail;
  int threads = 0;                // 0 = every available core
  std::set<std::string> exclude;  // frame ids left out (see read_frame_list)
  // When set, each method's predictions at scoring size are written to <dir>/<method>.h5
  // (a PredictionStoreWriter store), so they can be re-scored or inspected.
  std::filesystem::path save_predictions_dir;
  // Called (serially, from the aggregation stage) at most every progress_interval_seconds and
  // once at the end.
  std::function<void(const EvaluationProgress&)> progress;
  double progress_interval_seconds = 2.0;
};

struct EvaluatedFrame {
  std::string id;
  std::string camera;
  std::string scene_type;
};

// One method on one frame.
struct FrameOutcome {
  bool scored = false;  // false: skipped (see MethodResult::skipped_frames)
  PixelSums object;     // headline pixel set (empty set: pixels == 0)
  PixelSums whole;      // valid-GT pixel set
};

struct SkippedFrame {
  std::string frame_id;
  std::string message;  // the error, naming the file and the problem
};

struct MethodResult {
  std::string name;
  std::string kind;
  std::string source;
  std::vector<FrameOutcome> frames;          // parallel to EvaluationResult::frames
  std::vector<SkippedFrame> skipped_frames;  // in frame order
  DatasetAccumulator accumulator;            // scored frames, added in frame order
  DatasetSummary summary;
};

struct EvaluationResult {
  std::string dataset;
  Protocol protocol;
  std::vector<EvaluatedFrame> frames;  // dataset order, excluded frames removed
  std::size_t excluded = 0;            // frames of the dataset left out by `exclude`
  std::size_t unknown_excludes = 0;    // ids in `exclude` that the dataset does not have
  std::vector<MethodResult> methods;   // in the order given
};

// Runs the evaluation. Throws io::IoError / MetricsError (with OnError::kFail) naming the frame
// and file at fault; MetricsError for an empty method list, duplicate method names, or a
// dataset selection that is empty after exclusion.
EvaluationResult evaluate(const io::Dataset& dataset,
                          const std::vector<std::unique_ptr<Predictor>>& methods,
                          const EvaluationOptions& options);

// A text file of frame ids, one per line; blank lines and '#' comments (whole-line or trailing)
// are ignored, surrounding whitespace trimmed. Throws io::IoError naming the file.
std::set<std::string> read_frame_list(const std::filesystem::path& path);

}  // namespace hdc::metrics
