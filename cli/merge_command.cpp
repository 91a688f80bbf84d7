// `hdc-eval merge OUT1 OUT2 ... --out OUTDIR`: combines the OUTDIRs of `--shard K/N` runs into
// the result of one run over the whole selection. Each shard's frame_scores.jsonl holds the
// sufficient statistics of its frames; aggregated in selection order they give exactly what a
// single run aggregates (same sums in the same order), and predictions.h5 files are joined.
#include <algorithm>
#include <filesystem>
#include <iostream>
#include <map>
#include <memory>
#include <set>
#include <stdexcept>

#include "cli/commands.h"
#include "cli/evaluation_report.h"
#include "cli/evaluation_run.h"
#include "io/atomic_file.h"
#include "io/dataset.h"
#include "io/prediction_store.h"
#include "metrics/evaluation.h"
#include "metrics/output_writer.h"
#include "metrics/protocol.h"
#include "metrics/provenance.h"
#include "metrics/run_journal.h"
#include "metrics/run_record.h"

namespace hdc::cli {
namespace fs = std::filesystem;
namespace {

struct ShardRun {
  fs::path dir;
  nlohmann::json run;          // run.json
  nlohmann::json fingerprint;  // without its shard
  std::size_t index = 0, count = 0;
};

ShardRun read_shard(const fs::path& dir) {
  ShardRun s;
  s.dir = dir;
  const fs::path file = dir / "run.json";
  std::error_code ec;
  if (fs::exists(dir / ".hdc-partial", ec))
    throw std::runtime_error(dir.string() + ": the run there is unfinished (" +
                             (dir / ".hdc-partial").string() +
                             " exists); run its command again to finish it");
  if (!fs::exists(file, ec))
    throw std::runtime_error(file.string() + ": not found (not an OUTDIR of a finished run?)");
  try {
    s.run = nlohmann::json::parse(io::read_file(file));
    s.fingerprint = s.run.at("fingerprint");
    s.index = s.fingerprint.at("shard").at("index").get<std::size_t>();
    s.count = s.fingerprint.at("shard").at("count").get<std::size_t>();
    s.run.at("selection").at("selected").get<std::size_t>();
  } catch (const nlohmann::json::exception& e) {
    throw std::runtime_error(file.string() + ": not a run description (" + e.what() + ")");
  }
  s.fingerprint.erase("shard");
  return s;
}

void run_merge(const std::vector<fs::path>& inputs, const fs::path& out, bool report) {
  std::vector<ShardRun> shards;
  for (const auto& dir : inputs) shards.push_back(read_shard(dir));
  const ShardRun& first = shards.front();
  std::set<std::size_t> indices;
  for (const ShardRun& s : shards) {
    if (s.fingerprint != first.fingerprint || s.run["selection"] != first.run["selection"]) {
      std::string keys;
      for (const auto& [k, v] : first.fingerprint.items())
        if (!s.fingerprint.contains(k) || s.fingerprint[k] != v)
          keys += (keys.empty() ? "" : ", ") + k;
      throw std::runtime_error(
          s.dir.string() + " is not a shard of the same run as " + first.dir.string() +
          " (differs in: " + (keys.empty() ? std::string("selection") : keys) + ")");
    }
    if (s.count != first.count)
      throw std::runtime_error(s.dir.string() + " is shard " + std::to_string(s.index) + "/" +
                               std::to_string(s.count) + ", " + first.dir.string() + " is of " +
                               std::to_string(first.count));
    if (!indices.insert(s.index).second)
      throw std::runtime_error(s.dir.string() + ": shard " + std::to_string(s.index) + "/" +
                               std::to_string(s.count) + " given twice");
  }
  for (std::size_t k = 1; k <= first.count; ++k) {
    if (!indices.count(k))
      throw std::runtime_error("shard " + std::to_string(k) + "/" + std::to_string(first.count) +
                               " is missing");
  }

  const nlohmann::json& fp = first.fingerprint;
  metrics::EvaluationResult result;
  result.dataset = fp.at("dataset").at("name").get<std::string>();
  result.protocol = metrics::protocol_from_json(fp.at("protocol"));
  const nlohmann::json& selection = first.run.at("selection");
  result.selected = selection.at("selected").get<std::size_t>();
  result.excluded = selection.at("excluded").get<std::size_t>();
  result.unknown_excludes = selection.at("unknown_excludes").get<std::size_t>();
  std::vector<std::string> names;
  for (const auto& m : fp.at("methods")) {
    metrics::MethodResult mr{m.at("name").get<std::string>(),
                             m.at("kind").get<std::string>(),
                             m.at("source").get<std::string>(),
                             {},
                             {},
                             metrics::DatasetAccumulator(result.protocol),
                             {},
                             {},
                             0,
                             false};
    names.push_back(mr.name);
    result.methods.push_back(std::move(mr));
  }
  const std::size_t bins =
      result.protocol.depth_bin_edges.size() >= 2 ? result.protocol.depth_bin_edges.size() - 1 : 0;
  std::vector<metrics::FrameResults> frames;
  std::vector<std::vector<std::string>> shard_ids(shards.size());
  for (std::size_t i = 0; i < shards.size(); ++i) {
    for (auto& f :
         metrics::read_frame_scores(shards[i].dir / "frame_scores.jsonl", names.size(), bins)) {
      if (f.position % first.count != shards[i].index - 1)
        throw std::runtime_error((shards[i].dir / "frame_scores.jsonl").string() + ": frame " +
                                 f.frame_id + " does not belong to shard " +
                                 std::to_string(shards[i].index));
      shard_ids[i].push_back(f.frame_id);
      frames.push_back(std::move(f));
    }
  }
  if (frames.size() != result.selected)
    throw std::runtime_error("the shards hold " + std::to_string(frames.size()) +
                             " frames, the selection has " + std::to_string(result.selected));
  metrics::aggregate_frames(result, frames);

  fs::create_directories(out);
  const auto kept = fp.at("kept_predictions").get<std::vector<std::string>>();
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
  nlohmann::json run = first.run;
  run["fingerprint"]["shard"] = {{"index", 1}, {"count", 1}};
  nlohmann::json from = nlohmann::json::array();
  for (const auto& s : shards) from.push_back(fs::absolute(s.dir).lexically_normal().string());
  run["merged_from"] = from;
  // In selection order, as a single run writes it.
  metrics::write_run_record(out, std::move(order), run);

  metrics::Provenance provenance;
  provenance.hdc_eval_version = HDC_EVAL_VERSION;
  provenance.git_commit = HDC_GIT_COMMIT;
  provenance.dataset_root = fp.at("dataset").at("root").get<std::string>();
  provenance.date = metrics::utc_timestamp();
  provenance.command = command_line();
  const nlohmann::json weights = first.run.value("weights", nlohmann::json::object());
  for (const auto& [name, w] : weights.items())
    provenance.weights[name] = metrics::weights_provenance_from_json(w);
  metrics::write_evaluation_outputs(result, provenance, out);
  std::cout << "merged " << shards.size() << " shard(s), " << result.frames.size()
            << " frames, into " << out.string() << "\n";

  if (report) {
    io::DatasetOptions options;
    const nlohmann::json& d = fp.at("dataset");
    options.dataset = d.at("name").get<std::string>();
    options.root = d.at("root").get<std::string>();
    options.split = d.at("split").get<std::string>();
    options.camera = d.at("camera").get<std::string>();
    options.subsets = d.at("subsets").get<std::vector<std::string>>();
    const auto dataset = io::open_dataset(options);
    reports::ReportOptions report_options;
    const nlohmann::json r = first.run.value("report", nlohmann::json::object());
    report_options.reported = r.value("reported", "");
    report_options.ablation = r.value("ablation", false);
    write_evaluation_report(*dataset, run["fingerprint"], result.protocol, out, report_options);
    std::cout << "wrote " << out.string() << "/report.html\n";
  }
}

}  // namespace

void add_merge_command(CLI::App& app) {
  auto inputs = std::make_shared<std::vector<fs::path>>();
  auto out = std::make_shared<fs::path>();
  auto report = std::make_shared<bool>(true);
  CLI::App* cmd = app.add_subcommand(
      "merge", "Combine the OUTDIRs of --shard K/N runs into the single-run result");
  cmd->add_option("inputs", *inputs, "The shards' OUTDIRs (all N of them)")
      ->required()
      ->check(CLI::ExistingDirectory);
  cmd->add_option("--out", *out, "Output folder")->required();
  cmd->add_flag("!--no-report", *report,
                "Skip the report (it needs the dataset at the root the shards recorded)");
  cmd->callback([inputs, out, report] { run_merge(*inputs, *out, *report); });
}

}  // namespace hdc::cli
