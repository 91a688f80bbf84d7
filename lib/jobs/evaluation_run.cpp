#include "jobs/evaluation_run.h"

#include <charconv>
#include <cmath>
#include <memory>
#include <set>
#include <string_view>
#include <system_error>
#include <vector>

#include "core/atomic_file.h"
#include "core/build_info.h"
#include "core/directory_lock.h"
#include "core/file_error.h"
#include "io/dataset_registry.h"
#include "io/input_fingerprint.h"
#include "io/path_checks.h"
#include "io/prediction_store.h"
#include "jobs/error.h"
#include "jobs/evaluation_report.h"
#include "jobs/model_method.h"
#include "jobs/run_outputs.h"
#include "metrics/output_writer.h"
#include "metrics/predictor.h"
#include "metrics/protocol.h"
#include "metrics/run_journal.h"

namespace hdc::jobs {
namespace fs = std::filesystem;
namespace {

// True when `file` was modified at or after `time` (or cannot be read): conservative, since
// file times are coarser than the run.
bool modified_since(const fs::path& file, fs::file_time_type time) {
  std::error_code ec;
  const auto modified = fs::last_write_time(file, ec);
  return ec || modified >= time;
}

// True when `out` holds the finished result of the run `fingerprint` describes and no input file
// (the dataset's, or a stored prediction's) changed after it was written: a resubmitted Slurm
// task has nothing to do. A report asked for but not there (an earlier --no-report run) is
// something to do.
bool finished_run_is_current(const fs::path& out, const nlohmann::json& fingerprint,
                             const io::Dataset& dataset,
                             const std::vector<const io::PredictionSource*>& stores,
                             bool write_report) {
  std::error_code ec;
  const fs::path run_file = out / "run.json";
  if (fs::exists(out / ".hdc-partial", ec) || !fs::exists(out / "summary.json", ec) ||
      !fs::exists(run_file, ec) || (write_report && !fs::exists(out / "report.html", ec)))
    return false;
  try {
    if (nlohmann::json::parse(core::read_file(run_file)).at("fingerprint") != fingerprint)
      return false;
  } catch (const std::exception&) {
    return false;
  }
  const auto finished = fs::last_write_time(run_file, ec);
  if (ec) return false;
  std::set<fs::path> store_files;  // an .h5 store is one file for every frame: checked once
  for (std::size_t i = 0; i < dataset.size(); ++i) {
    const io::FrameRecord& record = dataset.record(i);
    const io::FrameSources& s = record.sources;
    for (const std::string* f : {&s.rgb, &s.raw_depth, &s.gt_depth, &s.mask, &s.intrinsics})
      if (!f->empty() && modified_since(*f, finished)) return false;
    for (const io::PredictionSource* store : stores)
      for (const fs::path& f : store->files(record.id))
        if (store_files.insert(f).second && modified_since(f, finished)) return false;
  }
  return true;
}

// An OUTDIR holding the finished result of another command is not overwritten silently: the
// new files would sit beside the old run's (another method's predictions, error maps, tables)
// and the folder would no longer agree with itself. Throws JobError naming the folder, what
// differs and --restart.
void refuse_another_finished_run(const fs::path& out, const nlohmann::json& fingerprint) {
  std::error_code ec;
  if (fs::exists(out / ".hdc-partial", ec)) return;  // the journal checks its own fingerprint
  const fs::path run_file = out / "run.json";
  const bool has_run = fs::exists(run_file, ec), has_summary = fs::exists(out / "summary.json", ec);
  if (!has_run && !has_summary) return;
  std::string differs;
  try {
    const nlohmann::json earlier =
        nlohmann::json::parse(core::read_file(run_file)).at("fingerprint");
    if (earlier == fingerprint) return;
    differs = "it differs in: " + metrics::fingerprint_difference(earlier, fingerprint);
  } catch (const std::exception&) {
    differs = has_run ? run_file.string() + " is not a run description"
                      : "it has summary.json but no run.json";
  }
  throw JobError(out.string() + " holds the finished result of a different command (" + differs +
                 "); give --restart to replace it (the files the earlier run wrote are removed "
                 "first; other files are kept), or choose another --out");
}

// A stored prediction read from a file this run replaces (OUTDIR/predictions.h5 rescored into
// its own OUTDIR) would be removed under the run.
void refuse_inputs_among_outputs(const EvaluationRunOptions& args) {
  std::error_code ec;
  const fs::path out = fs::weakly_canonical(fs::absolute(args.out), ec);
  if (ec) return;
  for (const auto& [name, path] : args.predictions) {
    const fs::path file = fs::weakly_canonical(fs::absolute(path), ec);
    if (ec) continue;
    const fs::path relative = file.lexically_relative(out);
    if (!relative.empty() && *relative.begin() != ".." && is_run_output(relative))
      throw JobError("--pred " + name + "=" + path.string() + ": the file is one that a run into " +
                     args.out.string() +
                     " replaces; copy it out of that folder or choose another --out");
  }
}

}  // namespace

std::string EvaluationRunOptions::invalid_reason() const {
  if (dataset.dataset.empty()) return "--dataset is required";
  if (dataset.root.empty()) return "--root is required with --dataset";
  if (out.empty()) return "--out is required with --dataset";
  if (shard_count < 1 || shard_index >= shard_count)
    return "--shard " + std::to_string(shard_index + 1) + "/" + std::to_string(shard_count) +
           ": expected K/N with 1 <= K <= N";
  if (std::isnan(overrides.min_depth)) return "--min-depth: not a number";
  if (std::isnan(overrides.max_depth)) return "--max-depth: not a number";
  if (!std::isfinite(checkpoint_seconds) || checkpoint_seconds < 0.0)
    return "--checkpoint-seconds must be a number >= 0";
  for (const std::string& m : methods)
    if (m != "raw" && m != "inpaint")
      return "--method '" + m + "': built-in methods are raw and inpaint";
  return {};
}

std::unique_ptr<core::DirectoryLock> lock_output_folder(const fs::path& out) {
  try {
    return std::make_unique<core::DirectoryLock>(out);
  } catch (const core::FileError& e) {
    throw JobError("--out " + e.file() + ": " + e.problem() +
                   "; wait for the other hdc-eval run to end or choose another folder");
  }
}

std::pair<std::size_t, std::size_t> parse_shard(const std::string& text) {
  if (text.empty()) return {0, 1};
  // Digits only (no sign, no space), each number within range: sscanf's %lu would take "-2" as
  // a huge N and saturate an overflowing one silently.
  const auto number = [&text](std::string_view digits) {
    std::size_t value = 0;
    const auto [end, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), value);
    if (digits.empty() || ec != std::errc() || end != digits.data() + digits.size())
      throw JobError("--shard '" + text + "': expected K/N with 1 <= K <= N, e.g. 2/8");
    return value;
  };
  const auto slash = text.find('/');
  if (slash == std::string::npos)
    throw JobError("--shard '" + text + "': expected K/N with 1 <= K <= N, e.g. 2/8");
  const std::string_view view(text);
  const std::size_t k = number(view.substr(0, slash)), n = number(view.substr(slash + 1));
  if (k < 1 || n < 1 || k > n)
    throw JobError("--shard '" + text + "': expected K/N with 1 <= K <= N, e.g. 2/8");
  return {k - 1, n};
}

EvaluationRunResult run_evaluation(const EvaluationRunOptions& args) {
  if (const std::string reason = args.invalid_reason(); !reason.empty()) throw JobError(reason);
  io::require_utf8_path(args.out, "OUTDIR");  // before any scoring: JSON outputs hold UTF-8
  refuse_inputs_among_outputs(args);
  const auto notice = [&args](const std::string& text) {
    if (args.notice) args.notice(text);
  };
  io::DatasetOptions selection = io::resolve_dataset_options(args.dataset);  // before any work
  metrics::Protocol protocol = metrics::make_protocol(
      args.protocol.empty() ? metrics::default_protocol_for(selection.dataset) : args.protocol,
      args.overrides);
  // A protocol that names its frame set selects it; an explicit --subset must agree.
  metrics::resolve_frame_set(protocol, selection);

  // Methods: models first, then stored predictions, then the built-in baselines.
  std::vector<std::unique_ptr<metrics::Predictor>> methods;
  metrics::Provenance provenance;
  std::vector<metrics::RunMethod> method_list;
  std::vector<std::string> kept;
  for (const auto& [name, file] : args.models) {
    ModelMethod m = make_model_method(name, file, protocol, args.threads, args.precision);
    provenance.weights[name] = m.provenance;
    method_list.push_back(
        {name, "model", m.predictor->source(), m.provenance.sha256, m.provenance.precision, ""});
    kept.push_back(name);
    methods.push_back(std::move(m.predictor));
  }
  std::vector<const io::PredictionSource*> stores;  // owned by their methods; for fingerprints
  for (const auto& [name, path] : args.predictions) {
    std::unique_ptr<io::PredictionSource> source = io::PredictionSource::open(path, name);
    stores.push_back(source.get());
    methods.push_back(metrics::make_store_predictor(name, std::move(source)));
    method_list.push_back({name, methods.back()->kind(), methods.back()->source(), "", "",
                           fs::absolute(path).lexically_normal().string()});
  }
  for (const std::string& m : args.methods) {
    methods.push_back(m == "raw" ? metrics::make_raw_predictor()
                                 : metrics::make_inpaint_predictor());
    method_list.push_back(
        {methods.back()->name(), methods.back()->kind(), methods.back()->source(), "", "", ""});
  }
  if (methods.empty()) throw JobError("no method to evaluate (give --weights, --pred or --method)");
  if (args.save_predictions) {
    kept.clear();
    for (const auto& m : methods) kept.push_back(m->name());
  }

  const std::unique_ptr<io::Dataset> dataset = io::open_dataset(selection);

  metrics::EvaluationOptions options;
  options.protocol = protocol;
  options.on_error = args.on_error;
  options.threads = args.threads;
  options.shard_index = args.shard_index;
  options.shard_count = args.shard_count;
  if (!args.exclude.empty()) options.exclude = metrics::read_frame_list(args.exclude);
  options.keep_predictions = std::set<std::string>(kept.begin(), kept.end());
  options.extra.enabled = args.extra_metrics || args.aligned;
  options.extra.aligned = args.aligned;

  // Everything that decides the results: resuming is allowed only into the same run.
  const std::string on_error = args.on_error == io::OnError::kSkip ? "skip" : "fail";
  metrics::RunDescription description;
  description.fingerprint =
      metrics::run_fingerprint(selection, protocol, method_list, kept, options.exclude, on_error,
                               args.shard_index, args.shard_count);
  if (options.extra.enabled)
    description.fingerprint.extra_metrics = metrics::RunFingerprint::ExtraMetrics{
        options.extra.aligned, options.extra.geometry.max_chamfer_points};
  const metrics::RunFingerprint& fingerprint = description.fingerprint;

  EvaluationRunResult run;
  if (!args.restart && finished_run_is_current(args.out, metrics::to_json(fingerprint), *dataset,
                                               stores, args.write_report)) {
    notice(args.out.string() +
           " already holds the finished result of this command; nothing to do (--restart "
           "computes it again)");
    run.already_finished = true;
    run.protocol = protocol;
    run.summary = args.out / "summary.json";
    return run;
  }
  fs::create_directories(args.out);
  // One run per OUTDIR at a time, for the whole run (journal, outputs, report).
  const std::unique_ptr<core::DirectoryLock> lock = lock_output_folder(args.out);
  if (args.restart) {
    // Everything the earlier run wrote goes before anything new is written.
    fs::remove_all(args.out / ".hdc-partial");
    remove_run_outputs(args.out);
  } else {
    refuse_another_finished_run(args.out, metrics::to_json(fingerprint));
  }
  metrics::RunJournalOptions journal_options;
  journal_options.methods = methods.size();
  journal_options.bins =
      protocol.depth_bin_edges.size() >= 2 ? protocol.depth_bin_edges.size() - 1 : 0;
  for (const auto& m : methods) journal_options.method_names.push_back(m->name());
  journal_options.kept_methods = kept;
  journal_options.batch_seconds = args.checkpoint_seconds;
  if (args.checkpoint_seconds == 0.0) journal_options.batch_frames = 1;
  journal_options.input_fingerprint = [&dataset, &stores](const std::string& id) {
    const auto index = dataset->find(id);
    if (!index) return std::string();
    std::string inputs = io::input_fingerprint(dataset->record(*index).sources);
    // Where each stored-prediction method read this frame's prediction from.
    for (const io::PredictionSource* store : stores)
      inputs.append(1, '|').append(io::input_fingerprint(store->files(id)));
    return inputs;
  };
  metrics::RunJournal journal(args.out, metrics::to_json(fingerprint), journal_options);
  if (!journal.changed().empty())
    notice(std::to_string(journal.changed().size()) +
           " finished frame(s) whose input files changed since are scored again (first: " +
           journal.changed().front() + ")");
  run.resumed_frames = journal.previous().size();
  if (journal.resumed()) {
    notice("resuming the unfinished run in " + args.out.string() + ": " +
           std::to_string(journal.previous().size()) + " frame(s) already done");
  }
  options.previous = &journal.previous();
  options.on_frame = [&journal](const metrics::FrameResults& f, const std::vector<cv::Mat>& p) {
    journal.add(f, p);
  };
  options.progress_interval_seconds = args.progress_interval_seconds;
  options.progress = args.progress;
  run.result = metrics::evaluate(*dataset, methods, options);
  if (args.progress_done) args.progress_done();
  const metrics::EvaluationResult& result = run.result;

  if (result.unknown_excludes) {
    notice("warning: " + std::to_string(result.unknown_excludes) + " id(s) in " +
           args.exclude.string() + " are not in the selected frames");
  }
  for (const auto& m : result.methods) {
    if (!m.skipped_frames.empty()) {
      notice("warning: method " + m.name + ": skipped " + std::to_string(m.skipped_frames.size()) +
             " frame(s), first: " + m.skipped_frames.front().message);
    }
  }

  provenance.hdc_eval_version = core::hdc_eval_version();
  provenance.git_commit = core::git_commit();
  provenance.dataset_root = fs::absolute(selection.root).lexically_normal().string();
  provenance.date = metrics::utc_timestamp();
  provenance.command = args.command;
  description.selection = metrics::run_selection(result);
  description.weights = provenance.weights;
  description.report = {args.report.reported, args.report.ablation};
  // Files of an earlier result in OUTDIR (the same command on older inputs, or a report that is
  // not written this time) must not outlive it.
  remove_run_outputs(args.out);
  journal.finish(description);
  metrics::write_evaluation_outputs(result, provenance, args.out);
  run.summary = args.out / "summary.json";
  if (args.write_report) {
    write_evaluation_report(*dataset, fingerprint, protocol, result, provenance, args.out,
                            args.report);
    run.report = args.out / "report.html";
  }
  journal.close();
  run.protocol = protocol;
  return run;
}

}  // namespace hdc::jobs
