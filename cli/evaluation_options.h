// The main job's command-line side, shared by `hdc-eval --dataset ...`, `ablate` and `compare`:
// the evaluation options, their translation into the job's typed options
// (jobs/evaluation_run.h, which does the work), progress display and the printed summary.
#pragma once

#include <filesystem>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include <CLI/CLI.hpp>

#include "io/dataset.h"
#include "jobs/evaluation_run.h"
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
  bool extra_metrics = false;  // 3D, normals, boundary, delta curve
  bool aligned = false;        // also the scale/shift-aligned metrics (implies extra_metrics)
};

// Adds the dataset, protocol, method and output options to `app` (the root app for the main
// job, a subcommand for ablate / compare). `with_weights`: also --weights.
void add_evaluation_options(CLI::App& app, EvaluationArgs& args, const std::string& group,
                            bool with_weights);

// A model method: NAME and weights file.
using ModelSpec = jobs::NamedPath;

// "NAME=VALUE" -> (NAME, VALUE); throws std::runtime_error naming `option` otherwise.
std::pair<std::string, std::string> split_assignment(const std::string& text,
                                                     const std::string& option);

// The job's options for `args`, with `models` (first, in order) and the report layout; the
// command line and the progress meter's interval are filled in by run_evaluation_job below.
// Checks the dataset options first (cli/dataset_options.h).
jobs::EvaluationRunOptions job_options(const EvaluationArgs& args,
                                       const std::vector<ModelSpec>& models,
                                       const reports::ReportOptions& report);

// Runs `job` (jobs::run_evaluation, run_ablation or run_comparison over `options`) with the
// command line recorded, a progress meter and notices on stderr, then prints the summary table
// and the files written.
using EvaluationJob = std::function<jobs::EvaluationRunResult(const jobs::EvaluationRunOptions&)>;
void run_evaluation_job(jobs::EvaluationRunOptions options,
                        const EvaluationJob& job = jobs::run_evaluation);

}  // namespace hdc::cli
