#include "cli/evaluation_run.h"

#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>
#include <set>
#include <stdexcept>

#include "cli/evaluation_report.h"
#include "cli/model_predictor.h"
#include "cli/progress_meter.h"
#include "io/load_policy.h"
#include "io/prediction_store.h"
#include "metrics/evaluation.h"
#include "metrics/output_writer.h"
#include "metrics/predictor.h"
#include "metrics/protocol.h"
#include "metrics/provenance.h"
#include "metrics/run_journal.h"
#include "metrics/run_record.h"

namespace hdc::cli {
namespace fs = std::filesystem;
namespace {

metrics::Protocol build_protocol(const EvaluationArgs& args) {
  return metrics::make_protocol(
      args.protocol.empty() ? metrics::default_protocol_for(args.dataset.dataset) : args.protocol,
      metrics::ProtocolOverrides{args.min_depth, args.max_depth, args.compat, args.empty_mask,
                                 args.failed_frame, args.rgb_input});
}

// "K/N" with 1 <= K <= N -> (K - 1, N).
std::pair<std::size_t, std::size_t> parse_shard(const std::string& text) {
  unsigned long k = 0, n = 0;
  char tail = 0;
  if (text.empty()) return {0, 1};
  if (std::sscanf(text.c_str(), "%lu/%lu%c", &k, &n, &tail) != 2 || k < 1 || n < 1 || k > n)
    throw std::runtime_error("--shard '" + text + "': expected K/N with 1 <= K <= N, e.g. 2/8");
  return {k - 1, n};
}

std::string cell(const std::optional<metrics::MetricValues>& v, double metrics::MetricValues::*f,
                 int decimals) {
  if (!v) return "-";
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.*f", decimals, (*v).*f);
  return buffer;
}

void print_summary(const metrics::EvaluationResult& result, std::ostream& out) {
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

std::string command_line() {
  std::ifstream in("/proc/self/cmdline", std::ios::binary);
  std::vector<std::string> parts;
  std::string part;
  while (std::getline(in, part, '\0')) parts.push_back(part);
  std::vector<const char*> argv;
  for (const auto& p : parts) argv.push_back(p.c_str());
  return metrics::quoted_command_line(static_cast<int>(argv.size()), argv.data());
}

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
  app.add_option("--dataset", args->dataset.dataset, "Dataset reader: transcg or cleargrasp")
      ->check(CLI::IsMember({"transcg", "cleargrasp"}))
      ->group(group);
  app.add_option("--root", args->dataset.root, "Dataset root folder")->group(group);
  app.add_option("--split", args->dataset.split, "TransCG split: train, test or all")
      ->capture_default_str()
      ->check(CLI::IsMember({"train", "test", "all"}))
      ->group(group);
  app.add_option("--camera", args->dataset.camera, "TransCG camera: d435, l515 or both")
      ->capture_default_str()
      ->check(CLI::IsMember({"d435", "l515", "both"}))
      ->group(group);
  app.add_option("--subset", args->dataset.subsets,
                 "ClearGrasp subset(s), e.g. real-val/d435 (default: the protocol's frame set, "
                 "else all present)")
      ->group(group);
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
               "Discard an unfinished run in OUTDIR instead of resuming it")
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

void run_evaluation(const EvaluationArgs& args_in, const std::vector<ModelSpec>& models,
                    const reports::ReportOptions& report) {
  EvaluationArgs args = args_in;
  if (args.dataset.dataset.empty()) throw std::runtime_error("--dataset is required");
  if (args.dataset.root.empty()) throw std::runtime_error("--root is required with --dataset");
  if (args.out.empty()) throw std::runtime_error("--out is required with --dataset");
  metrics::Protocol protocol = build_protocol(args);
  // A protocol that names its frame set selects it; an explicit --subset must agree.
  metrics::resolve_frame_set(protocol, args.dataset);
  const auto [shard_index, shard_count] = parse_shard(args.shard);

  // Methods: models first, then stored predictions, then the built-in baselines.
  std::vector<std::unique_ptr<metrics::Predictor>> methods;
  metrics::Provenance provenance;
  nlohmann::json method_list = nlohmann::json::array();
  std::vector<std::string> kept;
  for (const auto& [name, file] : models) {
    ModelMethod m = make_model_method(name, file, protocol, args.threads,
                                      model::parse_precision(args.precision));
    provenance.weights[name] = m.provenance;
    method_list.push_back({{"name", name},
                           {"kind", "model"},
                           {"source", m.predictor->source()},
                           {"sha256", m.provenance.sha256},
                           {"precision", m.provenance.precision}});
    kept.push_back(name);
    methods.push_back(std::move(m.predictor));
  }
  for (const std::string& spec : args.predictions) {
    const auto [name, path] = split_assignment(spec, "--pred");
    methods.push_back(metrics::make_store_predictor(name, io::PredictionSource::open(path, name)));
    method_list.push_back({{"name", name},
                           {"kind", methods.back()->kind()},
                           {"source", methods.back()->source()},
                           {"file", fs::absolute(path).lexically_normal().string()}});
  }
  for (const std::string& m : args.methods) {
    if (m == "raw") {
      methods.push_back(metrics::make_raw_predictor());
    } else if (m == "inpaint") {
      methods.push_back(metrics::make_inpaint_predictor());
    } else {
      throw std::runtime_error("--method '" + m + "': built-in methods are raw and inpaint");
    }
    method_list.push_back({{"name", methods.back()->name()},
                           {"kind", methods.back()->kind()},
                           {"source", methods.back()->source()}});
  }
  if (methods.empty())
    throw std::runtime_error("no method to evaluate (give --weights, --pred or --method)");
  if (args.save_predictions) {
    kept.clear();
    for (const auto& m : methods) kept.push_back(m->name());
  }

  const std::unique_ptr<io::Dataset> dataset = io::open_dataset(args.dataset);

  metrics::EvaluationOptions options;
  options.protocol = protocol;
  options.on_error = io::parse_on_error(args.on_error);
  options.threads = args.threads;
  options.shard_index = shard_index;
  options.shard_count = shard_count;
  if (!args.exclude.empty()) options.exclude = metrics::read_frame_list(args.exclude);
  options.keep_predictions = std::set<std::string>(kept.begin(), kept.end());
  options.extra.enabled = args.extra_metrics || args.aligned;
  options.extra.aligned = args.aligned;

  // Everything that decides the results: resuming is allowed only into the same run.
  const std::string root = fs::absolute(args.dataset.root).lexically_normal().string();
  nlohmann::json fingerprint =
      metrics::run_fingerprint(args.dataset, protocol, method_list, kept, options.exclude,
                               args.on_error, shard_index, shard_count);
  // A run with extra metrics resumes only into one with the same (absent otherwise, so other
  // runs' run.json is unchanged).
  if (options.extra.enabled)
    fingerprint["extra_metrics"] = {
        {"aligned", options.extra.aligned},
        {"max_chamfer_points", options.extra.geometry.max_chamfer_points}};

  fs::create_directories(args.out);
  if (args.restart) fs::remove_all(args.out / ".hdc-partial");
  metrics::RunJournalOptions journal_options;
  journal_options.methods = methods.size();
  journal_options.bins =
      protocol.depth_bin_edges.size() >= 2 ? protocol.depth_bin_edges.size() - 1 : 0;
  for (const auto& m : methods) journal_options.method_names.push_back(m->name());
  journal_options.kept_methods = kept;
  journal_options.batch_seconds = args.checkpoint_seconds;
  if (args.checkpoint_seconds == 0.0) journal_options.batch_frames = 1;
  metrics::RunJournal journal(args.out, fingerprint, journal_options);
  if (journal.resumed()) {
    std::cerr << "hdc-eval: resuming the unfinished run in " << args.out.string() << ": "
              << journal.previous().size() << " frame(s) already done\n";
  }
  options.previous = &journal.previous();
  options.on_frame = [&journal](const metrics::FrameResults& f, const std::vector<cv::Mat>& p) {
    journal.add(f, p);
  };

  ProgressMeter meter("hdc-eval");
  options.progress_interval_seconds = meter.interval_seconds();
  options.progress = [&meter](const metrics::EvaluationProgress& p) { meter.update(p); };
  const metrics::EvaluationResult result = metrics::evaluate(*dataset, methods, options);
  meter.finish();

  if (result.unknown_excludes) {
    std::cerr << "hdc-eval: warning: " << result.unknown_excludes << " id(s) in "
              << args.exclude.string() << " are not in the selected frames\n";
  }
  for (const auto& m : result.methods) {
    if (!m.skipped_frames.empty()) {
      std::cerr << "hdc-eval: warning: method " << m.name << ": skipped " << m.skipped_frames.size()
                << " frame(s), first: " << m.skipped_frames.front().message << "\n";
    }
  }

  provenance.hdc_eval_version = HDC_EVAL_VERSION;
  provenance.git_commit = HDC_GIT_COMMIT;
  provenance.dataset_root = root;
  provenance.date = metrics::utc_timestamp();
  provenance.command = command_line();
  nlohmann::json weights = nlohmann::json::object();
  for (const auto& [name, w] : provenance.weights) weights[name] = metrics::to_json(w);
  journal.finish({{"selection", metrics::run_selection(result)},
                  {"weights", weights},
                  {"report", {{"reported", report.reported}, {"ablation", report.ablation}}}});
  metrics::write_evaluation_outputs(result, provenance, args.out);
  print_summary(result, std::cout);
  std::cout << "wrote " << args.out.string() << "/summary.json\n";
  if (args.report) {
    write_evaluation_report(*dataset, fingerprint, protocol, args.out, report);
    std::cout << "wrote " << args.out.string() << "/report.html\n";
  }
  journal.close();
}

}  // namespace hdc::cli
