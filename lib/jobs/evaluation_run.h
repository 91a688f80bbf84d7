// The main job (`hdc-eval --dataset ...`, and under `ablate` / `compare`): builds the methods
// (models first, then stored predictions, then the built-in baselines), runs the resumable
// evaluation (runs/run_journal.h) and writes OUTDIR: summary.json, per_frame.csv,
// summary.csv, frames.csv, frame_scores.jsonl, run.json, predictions.h5 (the models'
// predictions, and every method's with save_predictions) and, with `report`, the report
// (docs/formats.md). An unfinished run of the same options in OUTDIR is resumed.
#pragma once

#include <cstddef>
#include <filesystem>
#include <functional>
#include <memory>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "io/dataset.h"
#include "io/load_policy.h"
#include "jobs/evaluation_methods.h"  // NamedPath
#include "jobs/shards.h"              // parse_shard, for the callers that build these options
#include "model/precision.h"
#include "reports/report.h"
#include "runs/evaluation.h"
#include "runs/provenance.h"
#include "runs/run_record.h"

namespace hdc::jobs {

struct EvaluationRunOptions {
  io::DatasetOptions dataset;
  std::string protocol;                  // empty: the dataset's default protocol
  metrics::ProtocolOverrides overrides;  // depth range, empty-mask / failed-frame / RGB rules
  std::vector<NamedPath> models;         // run first, in order
  std::vector<NamedPath> predictions;    // then stored predictions
  std::vector<std::string> methods;      // then built-in methods: raw | inpaint
  std::filesystem::path exclude;         // file of frame ids to leave out; empty: none
  io::OnError on_error = io::OnError::kFail;
  int threads = 0;  // 0 = all cores
  model::Precision precision = model::Precision::F32;
  std::filesystem::path out;
  std::size_t shard_index = 0;  // 0-based, < shard_count
  std::size_t shard_count = 1;
  bool save_predictions = false;     // every method's predictions in predictions.h5
  bool restart = false;              // discard an unfinished run in `out` instead of resuming it
  double checkpoint_seconds = 10.0;  // finished frames are made durable at least this often
  bool write_report = true;
  // 3D, normals, boundary and delta-curve metrics (metrics/extra_metrics.h); `aligned` adds the
  // per-frame scale/shift-aligned metrics and implies extra_metrics.
  bool extra_metrics = false;
  bool aligned = false;
  reports::ReportOptions report;  // reported rows / ablation layout of the report
  std::string command;            // recorded in summary.json (jobs/command_line.h)

  // Progress of the evaluation (called serially at most every progress_interval_seconds) and
  // notices for the user (resuming, skipped frames, unknown excluded ids); all optional.
  std::function<void(const runs::EvaluationProgress&)> progress;
  double progress_interval_seconds = 2.0;
  std::function<void()> progress_done;
  std::function<void(const std::string&)> notice;

  // Empty when the options make a run, else what is wrong (naming the command-line option).
  std::string invalid_reason() const;
};

struct EvaluationRunResult {
  runs::EvaluationResult result;
  metrics::Protocol protocol;      // as run (overrides applied, frame set resolved)
  std::size_t resumed_frames = 0;  // frames taken from an interrupted run
  std::filesystem::path summary;   // OUTDIR/summary.json
  std::filesystem::path report;    // OUTDIR/report.html, empty without a report
  // OUTDIR already held this command's finished result with unchanged inputs: nothing was run
  // (`result` is empty; the files on disk are the result).
  bool already_finished = false;
};

// Throws JobError for invalid options, and the libraries' errors (io::IoError,
// metrics::MetricsError, model::ModelError) naming the file or frame.
EvaluationRunResult run_evaluation(const EvaluationRunOptions& options);

}  // namespace hdc::jobs
