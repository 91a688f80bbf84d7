// The evaluation loop: every frame of a dataset, every method, scored under one protocol.
// Frames are decoded, prepared, predicted and scored in parallel (TBB pipeline, bounded number
// of frames in flight); results are aggregated in frame order, so the output does not depend on
// the thread count.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "io/dataset.h"
#include "io/load_policy.h"
#include "metrics/accumulator.h"
#include "metrics/extra_metrics.h"
#include "metrics/frame_metrics.h"
#include "metrics/frame_results.h"
#include "metrics/protocol.h"
#include "runs/predictor.h"

namespace hdc::runs {

// The run engine works in lib/metrics' terms (protocols, per-frame metrics, accumulators).
using namespace hdc::metrics;

struct EvaluationProgress {
  std::size_t done = 0;    // frames finished (all methods), reused ones included
  std::size_t reused = 0;  // of which taken from EvaluationOptions::previous
  std::size_t total = 0;   // frames to evaluate
  double elapsed_seconds = 0.0;
};

struct EvaluationOptions {
  Protocol protocol;
  // fail: the first unreadable frame or missing prediction stops the run with its error;
  // skip: it is counted (per method) and reported, the rest is evaluated.
  io::OnError on_error = io::OnError::kFail;
  int threads = 0;                // 0 = every available core
  std::set<std::string> exclude;  // frame ids left out (see read_frame_list)
  // Sharding: of the selection (dataset order, excluded frames removed), evaluate only the
  // frames whose position p has p % shard_count == shard_index. Shards of one selection are
  // disjoint and together cover it; merge_results() recombines them.
  std::size_t shard_index = 0;
  std::size_t shard_count = 1;
  // Frames already evaluated (by an interrupted run of the same command), by frame id: their
  // results are aggregated as they are, not recomputed. They must come from the same
  // selection, protocol and methods (their position and method count are checked).
  const std::map<std::string, FrameResults>* previous = nullptr;
  // Methods (by name) whose predictions are handed to on_frame, as predict() returned them.
  std::set<std::string> keep_predictions;
  // Called serially, in frame order, for every frame computed by this call (not for `previous`
  // ones), before it is aggregated: its results and one prediction per method (empty where the
  // method is not in keep_predictions or was skipped). An exception thrown here stops the run.
  std::function<void(const FrameResults&, const std::vector<cv::Mat>&)> on_frame;
  // Called (serially, from the aggregation stage) at most every progress_interval_seconds and
  // once at the end.
  std::function<void(const EvaluationProgress&)> progress;
  // The metrics beyond the tables (3D, normals, boundary, delta curve, aligned): computed per
  // method and frame where enabled, else absent from every output (extra_metrics.h).
  ExtraOptions extra;
  double progress_interval_seconds = 2.0;

  // "" when evaluate() can run with these options, else the first field at fault and the
  // constraint it violates ("shard_index = 2, shard_count = 2: ..."); evaluate() refuses such
  // options (MetricsError).
  std::string invalid_reason() const;
};

struct EvaluatedFrame {
  std::size_t position = 0;  // in the whole selection (all shards)
  std::string id;
  std::string camera;
  std::string scene_type;
  std::vector<std::string> objects;  // io::Frame::objects
};

// One method on one frame.
struct FrameOutcome {
  bool scored = false;                   // false: skipped (see MethodResult::skipped_frames)
  PixelSums object;                      // headline pixel set (empty set: pixels == 0)
  PixelSums whole;                       // valid-GT pixel set
  std::optional<ExtraFrameScore> extra;  // where the run computed the extra metrics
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
  // Extra metrics of the scored frames that have them (FrameResults' `extra`), in frame order.
  ExtraAccumulator extra;
  std::uint64_t extra_frames = 0;  // scored frames with extra metrics; 0 = none computed
  bool aligned = false;            // the extras include the aligned variant
  // The units sanity check (FrameScore::units): scored frames per finding, and the first such
  // frame in frame order. Empty where every frame looks like metres.
  std::map<std::string, std::uint64_t> units_findings;
  std::string units_first_frame;
};

// A method's result before any frame: its name, kind and source, an empty accumulator under
// `protocol` (what evaluate(), merge and the Python Evaluator start each method from).
MethodResult empty_method_result(std::string name, std::string kind, std::string source,
                                 const Protocol& protocol);

struct EvaluationResult {
  std::string dataset;
  Protocol protocol;
  std::vector<EvaluatedFrame> frames;  // dataset order, excluded frames (and other shards) removed
  std::size_t selected = 0;            // frames in the selection, all shards together
  std::size_t shard_index = 0;         // as in EvaluationOptions (0 of 1: not sharded)
  std::size_t shard_count = 1;
  std::size_t excluded = 0;           // frames of the dataset left out by `exclude`
  std::size_t unknown_excludes = 0;   // ids in `exclude` that the dataset does not have
  std::vector<MethodResult> methods;  // in the order given
};

// Runs the evaluation. Throws io::IoError / MetricsError (with OnError::kFail) naming the frame
// and file at fault; MetricsError for an empty method list, duplicate method names, or a
// dataset selection that is empty after exclusion.
EvaluationResult evaluate(const io::Dataset& dataset,
                          const std::vector<std::unique_ptr<Predictor>>& methods,
                          const EvaluationOptions& options);

// Aggregates per-frame results into `result`, whose header (dataset, protocol, selection
// counts, methods' name/kind/source) is filled in and whose frames and method results are empty:
// frames are sorted by position and must have distinct positions and ids. This is how
// evaluate() aggregates, so merging shards' frame results reproduces the single run exactly.
// Throws MetricsError for duplicate frames or a method count that does not match.
void aggregate_frames(EvaluationResult& result, std::vector<FrameResults> frames);

// A text file of frame ids, one per line; blank lines and '#' comments (whole-line or trailing)
// are ignored, surrounding whitespace trimmed. Throws io::IoError naming the file.
std::set<std::string> read_frame_list(const std::filesystem::path& path);

}  // namespace hdc::runs
