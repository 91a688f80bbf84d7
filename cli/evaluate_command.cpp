// The main job: `hdc-eval --dataset transcg|cleargrasp --root DIR ... --out OUTDIR` scores
// existing predictions (--pred NAME=PATH) and built-in baselines (--method raw|inpaint) under
// a named protocol and writes the OUTDIR contract (metrics/output_writer.h). Options live on
// the root app; the run happens when no subcommand was given.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "cli/commands.h"
#include "cli/evaluation_report.h"
#include "io/dataset.h"
#include "io/load_policy.h"
#include "io/prediction_store.h"
#include "metrics/evaluation.h"
#include "metrics/output_writer.h"
#include "metrics/predictor.h"
#include "metrics/protocol.h"
#include "metrics/provenance.h"

namespace hdc::cli {
namespace {

struct EvaluateArgs {
  io::DatasetOptions dataset;
  std::string protocol;
  double min_depth = -1.0;  // < 0: the protocol's default
  double max_depth = -1.0;
  bool compat = false;
  std::vector<std::string> predictions;  // NAME=PATH
  std::vector<std::string> methods;      // raw | inpaint
  std::filesystem::path exclude;
  std::string on_error = "fail";
  int threads = 0;
  std::filesystem::path out;
  bool save_predictions = false;
  bool report = true;
};

// The command line as the kernel saw it (for provenance); argv is not reachable from a CLI11
// callback.
std::string command_line() {
  std::ifstream in("/proc/self/cmdline", std::ios::binary);
  std::vector<std::string> parts;
  std::string part;
  while (std::getline(in, part, '\0')) parts.push_back(part);
  std::vector<const char*> argv;
  for (const auto& p : parts) argv.push_back(p.c_str());
  return metrics::quoted_command_line(static_cast<int>(argv.size()), argv.data());
}

metrics::Protocol build_protocol(const EvaluateArgs& args) {
  metrics::Protocol p = metrics::make_protocol(
      args.protocol.empty() ? metrics::default_protocol_for(args.dataset.dataset) : args.protocol);
  const bool transcg_like = p.gt_max_depth > 0.0;
  if (args.min_depth >= 0.0) {
    p.input_min_depth = args.min_depth;
    if (transcg_like) p.gt_min_depth = args.min_depth;
  }
  if (args.max_depth >= 0.0) {
    p.input_max_depth = args.max_depth;
    if (transcg_like) p.gt_max_depth = args.max_depth;
  }
  p.compat_empty_mask = args.compat;
  metrics::validate(p);
  return p;
}

std::vector<std::unique_ptr<metrics::Predictor>> build_methods(const EvaluateArgs& args) {
  std::vector<std::unique_ptr<metrics::Predictor>> methods;
  for (const std::string& spec : args.predictions) {
    const auto eq = spec.find('=');
    if (eq == std::string::npos || eq == 0 || eq + 1 == spec.size()) {
      throw std::runtime_error("--pred '" + spec + "': expected NAME=PATH");
    }
    methods.push_back(metrics::make_store_predictor(
        spec.substr(0, eq), io::PredictionSource::open(spec.substr(eq + 1))));
  }
  for (const std::string& m : args.methods) {
    if (m == "raw") {
      methods.push_back(metrics::make_raw_predictor());
    } else if (m == "inpaint") {
      methods.push_back(metrics::make_inpaint_predictor());
    } else {
      throw std::runtime_error("--method '" + m + "': built-in methods are raw and inpaint");
    }
  }
  return methods;
}

std::string cell(const std::optional<metrics::MetricValues>& v, double metrics::MetricValues::*f,
                 int decimals) {
  if (!v) return "-";
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.*f", decimals, (*v).*f);
  return buffer;
}

void print_summary(const metrics::EvaluationResult& result, std::ostream& out) {
  out << "protocol " << result.protocol.name << ", " << result.frames.size() << " frames";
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

void run_evaluate(const EvaluateArgs& args_in) {
  EvaluateArgs args = args_in;
  if (args.dataset.root.empty()) throw std::runtime_error("--root is required with --dataset");
  if (args.out.empty()) throw std::runtime_error("--out is required with --dataset");
  metrics::Protocol protocol = build_protocol(args);
  // A protocol that names its frame set selects it; an explicit --subset must agree.
  if (!protocol.frame_set.empty()) {
    if (args.dataset.subsets.empty()) {
      args.dataset.subsets = protocol.frame_set;
    } else if (std::set<std::string>(args.dataset.subsets.begin(), args.dataset.subsets.end()) !=
               std::set<std::string>(protocol.frame_set.begin(), protocol.frame_set.end())) {
      throw std::runtime_error("protocol " + protocol.name +
                               " defines its frame set; --subset disagrees with it");
    }
  } else if (args.dataset.dataset == "cleargrasp") {
    protocol.frame_set =
        args.dataset.subsets.empty() ? std::vector<std::string>{"all"} : args.dataset.subsets;
  }

  const auto methods = build_methods(args);
  const std::unique_ptr<io::Dataset> dataset = io::open_dataset(args.dataset);

  metrics::EvaluationOptions options;
  options.protocol = protocol;
  options.on_error = io::parse_on_error(args.on_error);
  options.threads = args.threads;
  if (!args.exclude.empty()) options.exclude = metrics::read_frame_list(args.exclude);
  if (args.save_predictions) options.save_predictions_dir = args.out / "predictions";
  options.progress = [](const metrics::EvaluationProgress& p) {
    const double rate = p.elapsed_seconds > 0 ? p.done / p.elapsed_seconds : 0.0;
    std::fprintf(stderr, "hdc-eval: %zu/%zu frames, %.1f frames/s, %.1f s\n", p.done, p.total, rate,
                 p.elapsed_seconds);
  };

  const metrics::EvaluationResult result = metrics::evaluate(*dataset, methods, options);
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

  metrics::Provenance provenance;
  provenance.hdc_eval_version = HDC_EVAL_VERSION;
  provenance.git_commit = HDC_GIT_COMMIT;
  provenance.dataset_root =
      std::filesystem::absolute(args.dataset.root).lexically_normal().string();
  provenance.date = metrics::utc_timestamp();
  provenance.command = command_line();
  metrics::write_evaluation_outputs(result, provenance, args.out);
  print_summary(result, std::cout);
  std::cout << "wrote " << args.out.string() << "/summary.json\n";
  if (args.report) {
    write_evaluation_report(*dataset, methods, protocol, args.out);
    std::cout << "wrote " << args.out.string() << "/report.html\n";
  }
}

}  // namespace

void add_evaluate_options(CLI::App& app) {
  auto args = std::make_shared<EvaluateArgs>();
  const std::string group = "Evaluation (the main job, no subcommand)";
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
  app.add_flag("--compat", args->compat,
               "Official empty-mask behaviour: a frame with no scored pixel counts with error 0 "
               "and thresholds 100% (default: excluded and counted)")
      ->group(group);
  app.add_option("--pred", args->predictions,
                 "Stored predictions NAME=PATH (folder of <frame id>.png/.exr/.npy, or .h5)")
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
  app.add_option("--out", args->out, "Output folder (summary.json, per_frame.csv, ...)")
      ->group(group);
  app.add_flag("--save-predictions", args->save_predictions,
               "Also write each method's predictions at scoring size to OUTDIR/predictions/"
               "<method>.h5")
      ->group(group);
  app.add_flag("!--no-report", args->report,
               "Skip the report (tables, error maps, report.html) in OUTDIR")
      ->group(group);
  app.callback([&app, args] {
    if (!app.get_subcommands().empty()) return;
    if (args->dataset.dataset.empty()) throw CLI::CallForHelp();
    run_evaluate(*args);
  });
}

}  // namespace hdc::cli
