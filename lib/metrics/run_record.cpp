#include "metrics/run_record.h"

#include <algorithm>

#include "io/atomic_file.h"
#include "metrics/error.h"

namespace hdc::metrics {
namespace fs = std::filesystem;

Protocol make_protocol(const std::string& name, const ProtocolOverrides& overrides) {
  Protocol p = make_protocol(name);
  const bool transcg_like = p.gt_max_depth > 0.0;
  if (overrides.min_depth >= 0.0) {
    p.input_min_depth = overrides.min_depth;
    if (transcg_like) p.gt_min_depth = overrides.min_depth;
  }
  if (overrides.max_depth >= 0.0) {
    p.input_max_depth = overrides.max_depth;
    if (transcg_like) p.gt_max_depth = overrides.max_depth;
  }
  if (overrides.compat) {
    if (!overrides.empty_mask.empty() && overrides.empty_mask != "zero-error-full-delta")
      throw MetricsError("--compat means --empty-mask zero-error-full-delta; --empty-mask " +
                         overrides.empty_mask + " contradicts it");
    p.empty_mask = EmptyMaskRule::kZeroErrorFullDelta;
  }
  if (!overrides.empty_mask.empty()) p.empty_mask = parse_empty_mask_rule(overrides.empty_mask);
  if (!overrides.failed_frame.empty())
    p.failed_frame = parse_failed_frame_rule(overrides.failed_frame);
  if (!overrides.rgb_input.empty()) p.rgb_input = parse_rgb_input(overrides.rgb_input);
  validate(p);
  return p;
}

void resolve_frame_set(Protocol& protocol, io::DatasetOptions& dataset) {
  if (!protocol.frame_set.empty()) {
    if (dataset.subsets.empty()) {
      dataset.subsets = protocol.frame_set;
    } else if (std::set<std::string>(dataset.subsets.begin(), dataset.subsets.end()) !=
               std::set<std::string>(protocol.frame_set.begin(), protocol.frame_set.end())) {
      throw MetricsError("protocol " + protocol.name +
                         " defines its frame set; --subset disagrees with it");
    }
  } else if (dataset.dataset == "cleargrasp") {
    protocol.frame_set =
        dataset.subsets.empty() ? std::vector<std::string>{"all"} : dataset.subsets;
  }
}

nlohmann::json run_fingerprint(const io::DatasetOptions& dataset, const Protocol& protocol,
                               const nlohmann::json& methods,
                               const std::vector<std::string>& kept_predictions,
                               const std::set<std::string>& exclude, const std::string& on_error,
                               std::size_t shard_index, std::size_t shard_count) {
  const std::string root = fs::absolute(dataset.root).lexically_normal().string();
  return {{"dataset",
           {{"name", dataset.dataset},
            {"root", root},
            {"split", dataset.split},
            {"camera", dataset.camera},
            {"subsets", dataset.subsets}}},
          {"protocol", to_json(protocol)},
          {"methods", methods},
          {"kept_predictions", kept_predictions},
          {"exclude", exclude},
          {"on_error", on_error},
          {"shard", {{"index", shard_index + 1}, {"count", shard_count}}}};
}

nlohmann::json run_selection(const EvaluationResult& result) {
  return {{"selected", result.selected},
          {"excluded", result.excluded},
          {"unknown_excludes", result.unknown_excludes}};
}

void write_run_record(const fs::path& out_dir, std::vector<const FrameResults*> frames,
                      const nlohmann::json& run) {
  std::sort(frames.begin(), frames.end(),
            [](const FrameResults* a, const FrameResults* b) { return a->position < b->position; });
  std::string lines;
  for (const FrameResults* f : frames) {
    lines += to_json(*f).dump();
    lines += '\n';
  }
  io::write_file_atomically(out_dir / "frame_scores.jsonl", lines);
  io::write_file_atomically(out_dir / "run.json", run.dump(1) + "\n");
}

}  // namespace hdc::metrics
