#include "cli/evaluation_options.h"

#include <cstdio>
#include <iostream>
#include <tuple>

#include "cli/dataset_options.h"
#include "cli/progress_meter.h"

#if defined(__GLIBC__)
#include <malloc.h>
#endif
#include "jobs/command_line.h"
#include "jobs/evaluation_run.h"
#include "metrics/protocol.h"
#include "runs/evaluation.h"

namespace hdc::cli {
namespace fs = std::filesystem;
namespace {

std::string cell(const std::optional<metrics::MetricValues>& v, double metrics::MetricValues::*f,
                 int decimals) {
  if (!v) return "-";
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.*f", decimals, (*v).*f);
  return buffer;
}

void print_summary(const runs::EvaluationResult& result, std::ostream& out) {
  out << "protocol " << result.protocol.name << " (" << result.protocol.description
      << "; empty-mask rule " << metrics::empty_mask_rule_name(result.protocol.empty_mask) << "), "
      << result.frames.size() << " frames";
  if (result.shard_count > 1)
    out << " (shard " << result.shard_index + 1 << "/" << result.shard_count << " of "
        << result.selected << ")";
  if (result.excluded) out << " (" << result.excluded << " excluded)";
  out << "\n";
  out << "method            frames  empty skipped    RMSE     REL     MAE    d105    d110    "
         "d125\n";
  for (const auto& m : result.methods) {
    char line[256];
    const auto& v = m.summary.metrics;
    std::snprintf(line, sizeof line, "%-16s %7llu %6llu %7zu %7s %7s %7s %7s %7s %7s\n",
                  m.name.c_str(), static_cast<unsigned long long>(m.summary.frames),
                  static_cast<unsigned long long>(m.summary.empty_mask), m.skipped_frames.size(),
                  cell(v, &metrics::MetricValues::rmse, 4).c_str(),
                  cell(v, &metrics::MetricValues::rel, 4).c_str(),
                  cell(v, &metrics::MetricValues::mae, 4).c_str(),
                  cell(v, &metrics::MetricValues::d105, 2).c_str(),
                  cell(v, &metrics::MetricValues::d110, 2).c_str(),
                  cell(v, &metrics::MetricValues::d125, 2).c_str());
    out << line;
  }
}

}  // namespace

std::pair<std::string, std::string> split_assignment(const std::string& text,
                                                     const std::string& option) {
  const auto eq = text.find('=');
  if (eq == std::string::npos || eq == 0 || eq + 1 == text.size())
    throw std::runtime_error(option + " '" + text + "': expected NAME=PATH");
  return {text.substr(0, eq), text.substr(eq + 1)};
}

void add_evaluation_options(CLI::App& app, EvaluationArgs& a, const std::string& group,
                            bool with_weights) {
  EvaluationArgs* args = &a;
  add_dataset_options(app, args->dataset, false, group,
                      "; a protocol that names its frame set selects it");
  std::string names;
  for (const auto& n : metrics::protocol_names()) names += (names.empty() ? "" : ", ") + n;
  app.add_option("--protocol", args->protocol,
                 "Evaluation protocol (" + names + "); default: the dataset's own")
      ->check(CLI::IsMember(metrics::protocol_names()))
      ->group(group);
  app.add_option("--min-depth", args->min_depth,
                 "Depth range lower bound, metres (transcg: GT and input, default 0.3; "
                 "cleargrasp: input, default 0.1)")
      ->check(CLI::Range(0.0, 100.0))
      ->group(group);
  app.add_option("--max-depth", args->max_depth,
                 "Depth range upper bound, metres (transcg: GT and input, default 1.5; later "
                 "TransCG code uses 1.0; cleargrasp: input clamp, default 1.5)")
      ->check(CLI::Range(0.0, 100.0))
      ->group(group);
  app.add_option("--empty-mask", args->empty_mask,
                 "A frame with no scored pixel: exclude (left out, counted), zero-error-full-delta "
                 "(error 0, deltas 100%), zero-error-zero-delta (error 0, deltas 0%: TDCNet's "
                 "utils/metrics.py), nan (the mean becomes NaN, reported as null: TransCG's "
                 "utils/metrics.py); default: the protocol's rule")
      ->check(CLI::IsMember(metrics::empty_mask_rule_names()))
      ->group(group);
  app.add_flag("--compat", args->compat,
               "Alias of --empty-mask zero-error-full-delta (the rule spec/protocols.md gives for "
               "the official TransCG code; kept for existing scripts)")
      ->group(group);
  app.add_option("--failed-frame", args->failed_frame,
                 "A frame skipped for a method (--on-error skip): exclude (default of the paper "
                 "protocols) or count-as-zero (ClearGrasp's eval script: error 0, deltas 0%)")
      ->check(CLI::IsMember(metrics::failed_frame_rule_names()))
      ->group(group);
  app.add_option("--rgb-input", args->rgb_input,
                 "Model RGB input: u8-bilinear (8-bit resized, then /255), f32-bilinear (float32 "
                 "first: TDCNet), f32-nearest (TransCG); default: the protocol's rule")
      ->check(CLI::IsMember(metrics::rgb_input_names()))
      ->group(group);
  if (with_weights) {
    app.add_option("--weights", args->weights,
                   "Model NAME=FILE.h5 (TDCNet/HDCNet/DFNet weights, format v1), run on the CPU")
        ->group(group);
  }
  app.add_option("--pred", args->predictions,
                 "Stored predictions NAME=PATH (folder of <frame id>.png/.exr/.npy, or .h5, "
                 "e.g. an earlier OUTDIR/predictions.h5)")
      ->group(group);
  app.add_option("--method", args->methods, "Built-in method: raw (sensor depth) or inpaint")
      ->check(CLI::IsMember({"raw", "inpaint"}))
      ->group(group);
  app.add_option("--exclude", args->exclude, "File of frame ids to leave out ('#' comments)")
      ->check(CLI::ExistingFile)
      ->group(group);
  app.add_option("--on-error", args->on_error,
                 "Unreadable frame or missing prediction: fail, or skip and count")
      ->capture_default_str()
      ->check(CLI::IsMember({"fail", "skip"}))
      ->group(group);
  app.add_option("--threads", args->threads, "Worker threads (0 = all cores)")
      ->capture_default_str()
      ->check(CLI::Range(0, 1024))
      ->group(group);
  app.add_option("--precision", args->precision,
                 "Precision of the models' convolutions and linear layers: fp32, or bf16 on CPUs "
                 "with native bf16 (AVX512-BF16/AMX; ~1 mm max error on TDCNet's ClearGrasp frame)")
      ->capture_default_str()
      ->check(CLI::IsMember({"fp32", "bf16"}))
      ->group(group);
  app.add_option("--shard", args->shard,
                 "Evaluate shard K of N (K/N): every N-th frame of the selection from the K-th; "
                 "combine the shards' OUTDIRs with `hdc-eval merge`")
      ->group(group);
  app.add_option("--out", args->out,
                 "Output folder (summary.json, per_frame.csv, predictions.h5, report, ...)")
      ->group(group);
  app.add_flag("--save-predictions", args->save_predictions,
               "Keep every method's predictions in OUTDIR/predictions.h5 (models' always are)")
      ->group(group);
  app.add_flag("--restart", args->restart,
               "Start over in OUTDIR: discard an unfinished run there instead of resuming it, "
               "and remove every file an earlier run wrote there (summary files, tables, "
               "predictions.h5, error maps, plots, report.html; other files are kept) before "
               "writing new ones. Without it, a different command into a finished OUTDIR is "
               "refused")
      ->group(group);
  app.add_option("--checkpoint-seconds", args->checkpoint_seconds,
                 "Make finished frames durable (for resuming) at least this often; 0 = after "
                 "every frame")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 3600.0))
      ->group(group);
  app.add_flag("--extra-metrics", args->extra_metrics,
               "Also score 3D bias / Chamfer (mm), surface normals against the GT normals, "
               "depth-edge boundary F1 and the delta curve 1.00-1.25 (summary.json `extra`, "
               "extra CSV columns)")
      ->group(group);
  app.add_flag("--aligned", args->aligned,
               "Also score each prediction after a per-frame least-squares scale and shift to "
               "the GT (reported beside the absolute metrics, as `aligned`); implies "
               "--extra-metrics")
      ->group(group);
  app.add_flag("!--no-report", args->report,
               "Skip the report (tables, error maps, report.html) in OUTDIR")
      ->group(group);
}

jobs::EvaluationRunOptions job_options(const EvaluationArgs& args,
                                       const std::vector<ModelSpec>& models,
                                       const reports::ReportOptions& report) {
  check_dataset_arguments(args.dataset);
  jobs::EvaluationRunOptions o;
  o.dataset = args.dataset;
  o.protocol = args.protocol;
  // CLI11 leaves an option not given at its default, -1: "not given".
  const auto given = [](double v) { return v == -1.0 ? std::nullopt : std::optional<double>(v); };
  o.overrides =
      metrics::ProtocolOverrides{given(args.min_depth), given(args.max_depth), args.compat,
                                 args.empty_mask,       args.failed_frame,     args.rgb_input};
  o.models = models;
  for (const std::string& spec : args.predictions)
    o.predictions.push_back(split_assignment(spec, "--pred"));
  o.methods = args.methods;
  o.exclude = args.exclude;
  o.on_error = io::parse_on_error(args.on_error);
  o.threads = args.threads;
  o.precision = model::parse_precision(args.precision);
  o.out = args.out;
  std::tie(o.shard_index, o.shard_count) = jobs::parse_shard(args.shard);
  o.save_predictions = args.save_predictions;
  o.restart = args.restart;
  o.checkpoint_seconds = args.checkpoint_seconds;
  o.write_report = args.report;
  o.extra_metrics = args.extra_metrics;
  o.aligned = args.aligned;
  o.report = report;
  return o;
}

void run_evaluation_job(jobs::EvaluationRunOptions options, const EvaluationJob& job) {
#if defined(__GLIBC__)
  // The evaluation loop frees and allocates the same image buffers (0.3-4 MB: decoded maps,
  // model inputs, predictions, HDF5 chunks) for every frame. Kept in the heap, they are reused;
  // above main.cpp's 256 KB threshold each one would be mapped and faulted in again per frame
  // (~3500 minor faults per 640x360 frame with a model).
  mallopt(M_MMAP_THRESHOLD, 16 * 1024 * 1024);
  mallopt(M_TRIM_THRESHOLD, 64 * 1024 * 1024);
#endif
  ProgressMeter meter("hdc-eval");
  options.command = jobs::process_command_line();
  options.progress_interval_seconds = meter.interval_seconds();
  options.progress = [&meter](const runs::EvaluationProgress& p) { meter.update(p); };
  options.progress_done = [&meter] { meter.finish(); };
  options.notice = [](const std::string& text) { std::cerr << "hdc-eval: " << text << "\n"; };
  const jobs::EvaluationRunResult run = job(options);
  if (run.already_finished) return;
  print_summary(run.result, std::cout);
  std::cout << "wrote " << options.out.string() << "/summary.json\n";
  if (!run.report.empty()) std::cout << "wrote " << options.out.string() << "/report.html\n";
}

}  // namespace hdc::cli
