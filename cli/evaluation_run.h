// The main job's machinery, shared by `hdc-eval --dataset ...`, `ablate` and `compare`: the
// evaluation options, building the methods, the resumable run (metrics/run_journal.h), the
// OUTDIR contract and the report.
#pragma once

#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include <CLI/CLI.hpp>

#include "io/dataset.h"
#include "reports/report.h"

namespace hdc::cli {

struct EvaluationArgs {
  io::DatasetOptions dataset;
  std::string protocol;
  double min_depth = -1.0;  // < 0: the protocol's default
  double max_depth = -1.0;
  std::string empty_mask;    // empty: the protocol's rule (metrics::empty_mask_rule_names())
  bool compat = false;       // alias of --empty-mask zero-error-full-delta
  std::string failed_frame;  // empty: the protocol's rule (metrics::failed_frame_rule_names())
  std::string rgb_input;     // empty: the protocol's rule (metrics::rgb_input_names())
  std::vector<std::string> weights;      // NAME=FILE.h5
  std::vector<std::string> predictions;  // NAME=PATH
  std::vector<std::string> methods;      // raw | inpaint
  std::filesystem::path exclude;
  std::string on_error = "fail";
  int threads = 0;
  std::string precision = "fp32";  // of the models: fp32 | bf16
  std::filesystem::path out;
  std::string shard;  // "K/N", empty = the whole selection
  bool save_predictions = false;
  bool restart = false;
  double checkpoint_seconds = 10.0;  // finished frames are made durable at least this often
  bool report = true;
  bool extra_metrics = false;  // 3D, normals, boundary, delta curve (issue 17)
  bool aligned = false;        // also the scale/shift-aligned metrics (implies extra_metrics)
};

// Adds the dataset, protocol, method and output options to `app` (the root app for the main
// job, a subcommand for ablate / compare). `with_weights`: also --weights.
void add_evaluation_options(CLI::App& app, EvaluationArgs& args, const std::string& group,
                            bool with_weights);

// A model method: NAME and weights file.
using ModelSpec = std::pair<std::string, std::filesystem::path>;

// The command line as the kernel saw it, shell-quoted (for provenance; argv is not reachable from
// a CLI11 callback).
std::string command_line();

// "NAME=VALUE" -> (NAME, VALUE); throws std::runtime_error naming `option` otherwise.
std::pair<std::string, std::string> split_assignment(const std::string& text,
                                                     const std::string& option);

// Runs the evaluation of `models` (first, in order), then args' --pred and --method methods, and
// writes OUTDIR: summary.json, per_frame.csv, summary.csv, frames.csv, frame_scores.jsonl,
// run.json, predictions.h5 (the models' predictions, and every method's with
// --save-predictions) and, unless --no-report, the report written with `report`.
// An unfinished run of the same command in OUTDIR is resumed.
void run_evaluation(const EvaluationArgs& args, const std::vector<ModelSpec>& models,
                    const reports::ReportOptions& report);

}  // namespace hdc::cli
