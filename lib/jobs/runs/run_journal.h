// Resumable evaluation runs. While the main job runs, OUTDIR/.hdc-partial/ holds what is
// finished: run.json (the fingerprint of the command: dataset selection, protocol, methods and
// their sources, shard), frame_scores.jsonl (one line per finished frame, appended in batches,
// flushed and fsync'd) and predictions-NNNNNN.h5 (the kept predictions of each batch, written
// atomically before the batch's lines). A run that is killed keeps every completed batch; the
// same command run again loads them and computes only the rest, so the final outputs are those
// of an uninterrupted run. finish() writes OUTDIR/predictions.h5, OUTDIR/frame_scores.jsonl and
// OUTDIR/run.json; close() then removes .hdc-partial/.
#pragma once

#include <chrono>
#include <cstddef>
#include <filesystem>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "metrics/frame_results.h"
#include "runs/run_record.h"

namespace hdc::runs {

// The run engine works in lib/metrics' terms (protocols, per-frame metrics, accumulators).
using namespace hdc::metrics;

struct RunJournalOptions {
  std::size_t methods = 0;                // method count of every frame's results
  std::size_t bins = 0;                   // depth bins of every score
  std::vector<std::string> method_names;  // in order (names of the kept predictions' groups)
  std::vector<std::string> kept_methods;  // methods whose predictions go to predictions.h5
  std::size_t batch_frames = 32;          // a batch is written after this many frames ...
  double batch_seconds = 10.0;            // ... or this long after the previous one
  // The current fingerprint of a frame's input files (io::input_fingerprint), recorded with each
  // finished frame; on resume a frame whose fingerprint changed is dropped from previous() (and
  // from the journal) so that it is scored again. Empty: no check.
  std::function<std::string(const std::string& frame_id)> input_fingerprint;

  // "" when valid, else the field and its constraint ("batch_frames = 0: ..."); the journal
  // refuses invalid options (MetricsError).
  std::string invalid_reason() const;
};

class RunJournal {
 public:
  // Opens OUTDIR's journal for the run `fingerprint` describes. An unfinished run with the same
  // fingerprint is resumed (its frames are in previous()); one with another fingerprint is an
  // error (MetricsError naming what differs: resuming it would mix two runs' results).
  RunJournal(std::filesystem::path out_dir, nlohmann::json fingerprint, RunJournalOptions options);
  ~RunJournal();
  RunJournal(const RunJournal&) = delete;
  RunJournal& operator=(const RunJournal&) = delete;

  // Frames finished by the interrupted run, by frame id.
  const std::map<std::string, FrameResults>& previous() const { return previous_; }
  bool resumed() const { return !previous_.empty(); }
  // Frames of the interrupted run left out of previous() because their input files changed.
  const std::vector<std::string>& changed() const { return changed_; }

  // A newly finished frame and its predictions (one per method, empty = none), in frame order
  // (EvaluationOptions::on_frame). Writes a batch when one is due. Throws io::IoError.
  void add(const FrameResults& frame, const std::vector<cv::Mat>& predictions);

  // Writes the last batch, then OUTDIR/predictions.h5 (when some method's predictions are kept:
  // a multi-method store, /<method>/<frame id>), OUTDIR/frame_scores.jsonl (every frame, in
  // position order) and OUTDIR/run.json (`run`, whose fingerprint is this journal's), each
  // atomically.
  void finish(const RunDescription& run);
  // Removes .hdc-partial/ (call once every output of the run is written).
  void close();

  const std::filesystem::path& partial_dir() const { return partial_; }

 private:
  void load_previous();
  void write_batch();

  std::filesystem::path out_dir_;
  std::filesystem::path partial_;
  nlohmann::json fingerprint_;
  RunJournalOptions options_;
  std::vector<bool> kept_;
  std::map<std::string, FrameResults> previous_;
  // Every frame known (previous and new) with the batch holding its predictions (0 = none).
  struct Entry {
    FrameResults frame;
    std::size_t batch = 0;
    std::vector<std::size_t> predictions;  // method indices with a stored prediction
    std::string inputs;                    // input_fingerprint when the frame was scored
  };
  std::vector<std::string> changed_;
  std::vector<Entry> entries_;
  std::vector<std::size_t> pending_;                    // indices into entries_ not yet written
  std::map<std::size_t, cv::Mat> pending_predictions_;  // (entry * methods + k) -> prediction
  std::size_t next_batch_ = 1;
  std::chrono::steady_clock::time_point last_batch_;
};

// The top-level keys in which two run fingerprints (run.json `fingerprint`) differ, e.g.
// "methods, kept_predictions"; "the run description" when no key can be named.
std::string fingerprint_difference(const nlohmann::json& a, const nlohmann::json& b);

// The lines of a frame_scores.jsonl file, each checked (frame_results_from_json). Throws
// MetricsError naming the file and line.
std::vector<FrameResults> read_frame_scores(const std::filesystem::path& path, std::size_t methods,
                                            std::size_t bins);

}  // namespace hdc::runs
