#include "runs/run_record.h"

#include <algorithm>

#include "io/atomic_file.h"
#include "io/dataset_registry.h"
#include "metrics/error.h"

namespace hdc::runs {
namespace fs = std::filesystem;

namespace {

// run.json names every selection option, with the reader's defaults filled in. An option the
// reader does not take holds what DatasetOptions held for it before readers declared their
// options, so that earlier runs' fingerprints still match.
constexpr char kSplitNotTaken[] = "test";
constexpr char kCameraNotTaken[] = "both";

// The inverse of dataset_selection_json: the options a known reader does not take are left unset,
// so that the selection opens again (merge). An unknown reader's options are kept as recorded.
io::DatasetOptions dataset_from_json(const nlohmann::json& d) {
  io::DatasetOptions o;
  o.dataset = d.at("name").get<std::string>();
  o.root = d.at("root").get<std::string>();
  const io::DatasetReaderInfo* reader = io::dataset_reader(o.dataset);
  const auto read = [&](io::DatasetOption option) {
    return !reader || io::find_option(*reader, option) != nullptr;
  };
  const auto split = d.at("split").get<std::string>();
  const auto camera = d.at("camera").get<std::string>();
  const auto subsets = d.at("subsets").get<std::vector<std::string>>();
  if (read(io::DatasetOption::kSplit)) o.split = split;
  if (read(io::DatasetOption::kCamera)) o.camera = camera;
  if (read(io::DatasetOption::kSubsets)) o.subsets = subsets;
  return o;
}

}  // namespace

RunFingerprint run_fingerprint(const io::DatasetOptions& dataset, const Protocol& protocol,
                               std::vector<RunMethod> methods,
                               std::vector<std::string> kept_predictions,
                               std::set<std::string> exclude, std::string on_error,
                               std::size_t shard_index, std::size_t shard_count) {
  RunFingerprint f;
  f.dataset = io::with_reader_defaults(dataset);
  f.dataset.root = fs::absolute(dataset.root).lexically_normal();
  f.protocol = protocol;
  f.methods = std::move(methods);
  f.kept_predictions = std::move(kept_predictions);
  f.exclude = std::move(exclude);
  f.on_error = std::move(on_error);
  f.shard_index = shard_index;
  f.shard_count = shard_count;
  return f;
}

nlohmann::json dataset_selection_json(const io::DatasetOptions& options) {
  const io::DatasetOptions d = io::with_reader_defaults(options);
  return {
      {"name", d.dataset},
      {"root", d.root.empty() ? std::string() : fs::absolute(d.root).lexically_normal().string()},
      {"split", d.split.value_or(kSplitNotTaken)},
      {"camera", d.camera.value_or(kCameraNotTaken)},
      {"subsets", d.subsets}};
}

RunSelection run_selection(const EvaluationResult& result) {
  return {result.selected, result.excluded, result.unknown_excludes};
}

nlohmann::json to_json(const RunMethod& m) {
  nlohmann::json j = {{"name", m.name}, {"kind", m.kind}, {"source", m.source}};
  if (!m.sha256.empty()) {
    j["sha256"] = m.sha256;
    j["precision"] = m.precision;
  }
  if (!m.file.empty()) j["file"] = m.file;
  return j;
}

nlohmann::json to_json(const RunFingerprint& f) {
  nlohmann::json methods = nlohmann::json::array();
  for (const RunMethod& m : f.methods) methods.push_back(to_json(m));
  nlohmann::json j = {{"dataset", dataset_selection_json(f.dataset)},
                      {"protocol", to_json(f.protocol)},
                      {"methods", methods},
                      {"kept_predictions", f.kept_predictions},
                      {"exclude", f.exclude},
                      {"on_error", f.on_error},
                      {"shard", {{"index", f.shard_index + 1}, {"count", f.shard_count}}}};
  if (f.extra_metrics)
    j["extra_metrics"] = {{"aligned", f.extra_metrics->aligned},
                          {"max_chamfer_points", f.extra_metrics->max_chamfer_points}};
  return j;
}

nlohmann::json to_json(const RunDescription& r) {
  nlohmann::json j = {
      {"fingerprint", to_json(r.fingerprint)},
      {"selection",
       {{"selected", r.selection.selected},
        {"excluded", r.selection.excluded},
        {"unknown_excludes", r.selection.unknown_excludes}}},
      {"weights", to_json(r.weights)},
      {"report", {{"reported", r.report.reported}, {"ablation", r.report.ablation}}}};
  if (!r.merged_from.empty()) j["merged_from"] = r.merged_from;
  return j;
}

RunFingerprint run_fingerprint_from_json(const nlohmann::json& j, const std::string& where) {
  try {
    RunFingerprint f;
    f.dataset = dataset_from_json(j.at("dataset"));
    f.protocol = protocol_from_json(j.at("protocol"));
    for (const auto& m : j.at("methods")) {
      f.methods.push_back({m.at("name").get<std::string>(), m.at("kind").get<std::string>(),
                           m.at("source").get<std::string>(), m.value("sha256", ""),
                           m.value("precision", ""), m.value("file", "")});
    }
    f.kept_predictions = j.at("kept_predictions").get<std::vector<std::string>>();
    f.exclude = j.at("exclude").get<std::set<std::string>>();
    f.on_error = j.at("on_error").get<std::string>();
    const auto index = j.at("shard").at("index").get<std::size_t>();
    f.shard_count = j.at("shard").at("count").get<std::size_t>();
    if (index < 1 || f.shard_count < 1 || index > f.shard_count)
      throw MetricsError(where + ": shard " + std::to_string(index) + "/" +
                         std::to_string(f.shard_count) + " is not K/N with 1 <= K <= N");
    f.shard_index = index - 1;
    if (j.contains("extra_metrics")) {
      const nlohmann::json& e = j.at("extra_metrics");
      f.extra_metrics = RunFingerprint::ExtraMetrics{e.at("aligned").get<bool>(),
                                                     e.at("max_chamfer_points").get<std::size_t>()};
    }
    return f;
  } catch (const nlohmann::json::exception& e) {
    throw MetricsError(where + ": not a run description (" + e.what() + ")");
  }
}

RunDescription run_description_from_json(const nlohmann::json& j, const std::string& where) {
  try {
    RunDescription r;
    r.fingerprint = run_fingerprint_from_json(j.at("fingerprint"), where);
    const nlohmann::json& s = j.at("selection");
    r.selection = {s.at("selected").get<std::size_t>(), s.at("excluded").get<std::size_t>(),
                   s.at("unknown_excludes").get<std::size_t>()};
    r.weights = method_weights_from_json(j.value("weights", nlohmann::json::object()));
    const nlohmann::json report = j.value("report", nlohmann::json::object());
    r.report.reported = report.value("reported", "");
    r.report.ablation = report.value("ablation", false);
    r.merged_from = j.value("merged_from", std::vector<std::string>{});
    return r;
  } catch (const nlohmann::json::exception& e) {
    throw MetricsError(where + ": not a run description (" + e.what() + ")");
  }
}

void write_run_record(const fs::path& out_dir, std::vector<const FrameResults*> frames,
                      const RunDescription& run) {
  std::sort(frames.begin(), frames.end(),
            [](const FrameResults* a, const FrameResults* b) { return a->position < b->position; });
  std::string lines;
  for (const FrameResults* f : frames) {
    lines += to_json(*f).dump();
    lines += '\n';
  }
  io::write_file_atomically(out_dir / "frame_scores.jsonl", lines);
  io::write_file_atomically(out_dir / "run.json", to_json(run).dump(1) + "\n");
}

RunDescription read_run_description(const fs::path& out_dir) {
  const fs::path file = out_dir / "run.json";
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(io::read_file(file));
  } catch (const nlohmann::json::exception& e) {
    throw MetricsError(file.string() + ": not JSON (" + e.what() + ")");
  }
  return run_description_from_json(j, file.string());
}

}  // namespace hdc::runs
