#include "jobs/evaluation_run.h"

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
#include "core/file_names.h"
#include "io/dataset_registry.h"
#include "io/input_fingerprint.h"
#include "io/path_checks.h"
#include "io/prediction_store.h"
#include "jobs/error.h"
#include "jobs/evaluation_methods.h"
#include "jobs/evaluation_outdir.h"
#include "jobs/input_changes.h"
#include "jobs/output_folder.h"
#include "jobs/run_outputs.h"
#include "metrics/protocol.h"
#include "model/model.h"
#include "runs/output_writer.h"
#include "runs/predictor.h"
#include "runs/run_journal.h"
#include "runs/summary.h"

namespace hdc::jobs {
namespace fs = std::filesystem;
namespace {

// True when `out` holds the complete result (jobs/output_folder.h) of the run `fingerprint`
// describes and no input file (the dataset's, or a stored prediction's) changed after it was
// written: a resubmitted Slurm task has nothing to do. A report asked for but not there (an
// earlier --no-report run) is something to do.
bool finished_run_is_current(const fs::path& out, const nlohmann::json& fingerprint,
                             const io::Dataset& dataset,
                             const std::vector<const io::PredictionSource*>& stores,
                             bool write_report) {
  std::error_code ec;
  const std::optional<CompletionMarker> marker = read_completion(out);
  if (!marker || marker->kind != kEvaluationKind || marker->fingerprint != fingerprint ||
      fs::exists(out / ".hdc-partial", ec) ||
      (write_report && !fs::exists(out / "report.html", ec)))
    return false;
  const auto finished = fs::last_write_time(out / kCompletionMarker, ec);
  return !ec && !inputs_modified_since(dataset, stores, finished);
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

MethodSpecs method_specs(const EvaluationRunOptions& args) {
  return {args.models, args.predictions, args.methods, args.threads, args.precision};
}

}  // namespace

std::string EvaluationRunOptions::invalid_reason() const {
  if (dataset.dataset.empty()) return "--dataset is required";
  if (dataset.root.empty()) return "--root is required with --dataset";
  if (out.empty()) return "--out is required with --dataset";
  if (shard_count < 1 || shard_index >= shard_count)
    return "--shard " + std::to_string(shard_index + 1) + "/" + std::to_string(shard_count) +
           ": expected K/N with 1 <= K <= N";
  // The protocol's own check, named as the command line spells the fields.
  if (std::string reason = overrides.invalid_reason(); !reason.empty()) {
    for (const auto& [field, option] :
         {std::pair{"min_depth", "--min-depth"}, {"max_depth", "--max-depth"}})
      if (const auto at = reason.find(field); at != std::string::npos)
        reason.replace(at, std::string(field).size(), option);
    return reason;
  }
  if (!std::isfinite(checkpoint_seconds) || checkpoint_seconds < 0.0)
    return "--checkpoint-seconds must be a number >= 0";
  if (!(std::isfinite(progress_interval_seconds) && progress_interval_seconds >= 0.0))
    return "progress_interval_seconds must be a number >= 0";
  return method_specs(*this).invalid_reason();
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
  const EvaluationMethods evaluated(method_specs(args), protocol);
  const auto& methods = evaluated.predictors();
  const std::vector<runs::RunMethod>& method_list = evaluated.list();
  const std::vector<const io::PredictionSource*> stores = evaluated.stores();
  runs::Provenance provenance;
  provenance.weights = evaluated.weights();
  std::vector<std::string> kept = evaluated.model_names();
  if (args.save_predictions) {
    kept.clear();
    for (const auto& m : methods) kept.push_back(m->name());
  }

  const std::unique_ptr<io::Dataset> dataset = io::open_dataset(selection);

  runs::EvaluationOptions options;
  options.protocol = protocol;
  options.on_error = args.on_error;
  options.threads = args.threads;
  options.shard_index = args.shard_index;
  options.shard_count = args.shard_count;
  if (!args.exclude.empty()) options.exclude = runs::read_frame_list(args.exclude);
  options.keep_predictions = std::set<std::string>(kept.begin(), kept.end());
  options.extra.enabled = args.extra_metrics || args.aligned;
  options.extra.aligned = args.aligned;

  // Everything that decides the results: resuming is allowed only into the same run.
  const std::string on_error = args.on_error == io::OnError::kSkip ? "skip" : "fail";
  runs::RunDescription description;
  description.fingerprint =
      runs::run_fingerprint(selection, protocol, method_list, kept, options.exclude, on_error,
                            args.shard_index, args.shard_count);
  if (options.extra.enabled)
    description.fingerprint.extra_metrics = runs::RunFingerprint::ExtraMetrics{
        options.extra.aligned, options.extra.geometry.max_chamfer_points};
  const runs::RunFingerprint& fingerprint = description.fingerprint;

  EvaluationRunResult run;
  if (!args.restart && finished_run_is_current(args.out, runs::to_json(fingerprint), *dataset,
                                               stores, args.write_report)) {
    notice(args.out.string() +
           " already holds the finished result of this command; nothing to do (--restart "
           "computes it again)");
    run.already_finished = true;
    run.protocol = protocol;
    run.summary = args.out / "summary.json";
    return run;
  }
  // One run per OUTDIR at a time, for the whole run (journal, outputs, report).
  OutputFolder folder(args.out);
  folder.claim(kEvaluationKind, runs::to_json(fingerprint), {.restart = args.restart});
  runs::RunJournalOptions journal_options;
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
  runs::RunJournal journal(args.out, runs::to_json(fingerprint), journal_options);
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
  run.result = runs::evaluate(*dataset, methods, options);
  if (args.progress_done) args.progress_done();
  const runs::EvaluationResult& result = run.result;

  if (result.unknown_excludes) {
    notice("warning: " + std::to_string(result.unknown_excludes) + " id(s) in " +
           args.exclude.string() + " are not in the selected frames");
  }
  for (const auto& m : result.methods)
    if (const std::string units = runs::units_warning(m); !units.empty())
      notice("warning: " + units);
  for (const auto& m : result.methods) {
    if (!m.skipped_frames.empty()) {
      notice("warning: method " + m.name + ": skipped " + std::to_string(m.skipped_frames.size()) +
             " frame(s), first: " + m.skipped_frames.front().message);
    }
  }

  provenance.hdc_eval_version = core::hdc_eval_version();
  provenance.git_commit = core::git_commit();
  provenance.dataset_root = fs::absolute(selection.root).lexically_normal().string();
  provenance.date = runs::utc_timestamp();
  provenance.command = args.command;
  description.selection = runs::run_selection(result);
  description.weights = provenance.weights;
  description.report = {args.report.reported, args.report.ablation};
  // Files of an earlier result in OUTDIR (the same command on older inputs, or a report that is
  // not written this time) must not outlive it; from here until the marker the folder is not
  // complete.
  EvaluationOutputs outputs{&result, &provenance, &fingerprint,
                            args.write_report ? dataset.get() : nullptr, args.report};
  finish_evaluation_outdir(
      folder, [&] { journal.finish(description); }, outputs);
  run.summary = args.out / "summary.json";
  if (args.write_report) run.report = args.out / "report.html";
  journal.close();
  run.protocol = protocol;
  return run;
}

}  // namespace hdc::jobs
