#include "jobs/merge.h"

#include <set>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "core/build_info.h"
#include "io/atomic_file.h"
#include "io/dataset.h"
#include "io/path_checks.h"
#include "io/prediction_store.h"
#include "jobs/error.h"
#include "jobs/evaluation_outdir.h"
#include "jobs/evaluation_run.h"
#include "jobs/output_folder.h"
#include "jobs/shards.h"
#include "metrics/protocol.h"
#include "reports/report.h"
#include "runs/output_writer.h"
#include "runs/provenance.h"
#include "runs/run_journal.h"
#include "runs/run_record.h"

namespace hdc::jobs {
namespace fs = std::filesystem;
namespace {

struct ShardRun {
  fs::path dir;
  nlohmann::json run;                // run.json as stored (to name what differs)
  nlohmann::json fingerprint;        // without its shard
  runs::RunDescription description;  // run.json, typed
  std::size_t index = 0, count = 0;
};

ShardRun read_shard(const fs::path& dir) {
  ShardRun s;
  s.dir = dir;
  const fs::path file = dir / "run.json";
  const CompletionMarker marker = require_complete(dir, "merge");
  if (marker.kind != kEvaluationKind)
    throw JobError("merge " + dir.string() + ": holds " + marker.kind +
                   " results, not an evaluation");
  try {
    s.run = nlohmann::json::parse(io::read_file(file));
    s.fingerprint = s.run.at("fingerprint");
    s.index = s.fingerprint.at("shard").at("index").get<std::size_t>();
    s.count = s.fingerprint.at("shard").at("count").get<std::size_t>();
  } catch (const nlohmann::json::exception& e) {
    throw JobError(file.string() + ": not a run description (" + e.what() + ")");
  }
  s.fingerprint.erase("shard");
  s.description = runs::run_description_from_json(s.run, file.string());
  return s;
}

}  // namespace

std::string MergeOptions::invalid_reason() const {
  if (inputs.empty()) return "merge: no shard OUTDIR given";
  if (out.empty()) return "merge: --out is required";
  return "";
}

MergeResult run_merge(const MergeOptions& options) {
  if (const std::string reason = options.invalid_reason(); !reason.empty()) throw JobError(reason);
  const std::vector<fs::path>& inputs = options.inputs;
  const fs::path& out = options.out;
  if (const auto marker = read_completion(inputs.front());
      marker && marker->kind == kAlignmentKind) {
    MergeResult merged;
    merged.alignment = run_alignment_merge(inputs, out, options.restart, options.command);
    merged.shards = merged.alignment->shards;
    return merged;
  }
  io::require_utf8_path(out, "--out");  // JSON outputs hold only UTF-8
  std::vector<ShardRun> shards;
  for (const auto& dir : inputs) shards.push_back(read_shard(dir));
  const ShardRun& first = shards.front();
  std::vector<ShardFolder> folders;
  for (const ShardRun& s : shards) {
    if (s.fingerprint != first.fingerprint || s.run["selection"] != first.run["selection"]) {
      std::string keys;
      for (const auto& [k, v] : first.fingerprint.items())
        if (!s.fingerprint.contains(k) || s.fingerprint[k] != v)
          keys += (keys.empty() ? "" : ", ") + k;
      throw JobError(s.dir.string() + " is not a shard of the same run as " + first.dir.string() +
                     " (differs in: " + (keys.empty() ? std::string("selection") : keys) + ")");
    }
    folders.push_back({s.dir, s.index, s.count});
  }
  check_shard_set(folders, out);

  const runs::RunDescription& described = first.description;
  runs::EvaluationResult result;
  result.dataset = described.fingerprint.dataset.dataset;
  result.protocol = described.fingerprint.protocol;
  result.selected = described.selection.selected;
  result.excluded = described.selection.excluded;
  result.unknown_excludes = described.selection.unknown_excludes;
  std::vector<std::string> names;
  for (const runs::RunMethod& m : described.fingerprint.methods) {
    runs::MethodResult mr = runs::empty_method_result(m.name, m.kind, m.source, result.protocol);
    names.push_back(mr.name);
    result.methods.push_back(std::move(mr));
  }
  const std::size_t bins =
      result.protocol.depth_bin_edges.size() >= 2 ? result.protocol.depth_bin_edges.size() - 1 : 0;
  std::vector<metrics::FrameResults> frames;
  std::vector<std::vector<std::string>> shard_ids(shards.size());
  for (std::size_t i = 0; i < shards.size(); ++i) {
    for (auto& f :
         runs::read_frame_scores(shards[i].dir / "frame_scores.jsonl", names.size(), bins)) {
      if (f.position % first.count != shards[i].index - 1)
        throw JobError((shards[i].dir / "frame_scores.jsonl").string() + ": frame " + f.frame_id +
                       " does not belong to shard " + std::to_string(shards[i].index));
      shard_ids[i].push_back(f.frame_id);
      frames.push_back(std::move(f));
    }
  }
  if (frames.size() != result.selected)
    throw JobError("the shards hold " + std::to_string(frames.size()) +
                   " frames, the selection has " + std::to_string(result.selected));
  runs::aggregate_frames(result, frames);

  runs::RunDescription run = described;
  run.fingerprint.shard_index = 0;
  run.fingerprint.shard_count = 1;
  OutputFolder folder(out);
  // The merged result is the unsharded run's: the same fingerprint.
  folder.claim(kEvaluationKind, runs::to_json(run.fingerprint), {.restart = options.restart});
  runs::Provenance provenance;
  provenance.hdc_eval_version = core::hdc_eval_version();
  provenance.git_commit = core::git_commit();
  provenance.dataset_root = described.fingerprint.dataset.root.string();
  provenance.date = runs::utc_timestamp();
  provenance.command = options.command;
  provenance.weights = described.weights;
  run.merged_from.clear();
  for (const auto& sh : shards)
    run.merged_from.push_back(fs::absolute(sh.dir).lexically_normal().string());

  const auto write_run_files = [&] {
    const std::vector<std::string>& kept = described.fingerprint.kept_predictions;
    if (!kept.empty()) {
      io::PredictionStoreWriter writer(out / "predictions.h5");
      writer.set_methods(kept);
      for (std::size_t i = 0; i < shards.size(); ++i) {
        for (const std::string& method : kept) {
          const auto source = io::PredictionSource::open(shards[i].dir / "predictions.h5", method);
          for (const std::string& id : shard_ids[i]) {
            if (source->contains(id)) writer.write(method + "/" + id, source->read(id));
          }
        }
      }
      writer.finish();
    }
    std::vector<const metrics::FrameResults*> order;
    for (const auto& f : frames) order.push_back(&f);
    // In selection order, as a single run writes it.
    runs::write_run_record(out, std::move(order), run);
  };
  std::unique_ptr<io::Dataset> dataset;
  EvaluationOutputs outputs{&result, &provenance, &run.fingerprint, nullptr, {}};
  if (options.write_report) {
    dataset = io::open_dataset(described.fingerprint.dataset);
    outputs.report_dataset = dataset.get();
    outputs.report.reported = described.report.reported;
    outputs.report.ablation = described.report.ablation;
  }
  finish_evaluation_outdir(folder, write_run_files, outputs);
  MergeResult merged;
  merged.shards = shards.size();
  if (options.write_report) merged.report = out / "report.html";
  merged.result = std::move(result);
  return merged;
}

}  // namespace hdc::jobs
