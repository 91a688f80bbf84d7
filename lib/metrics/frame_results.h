// What one frame contributes to an evaluation, for every method: the sufficient statistics of
// its pixel sets (or why it was skipped). Aggregating these in frame order gives the dataset
// result, so they are what an interrupted run resumes from and what shards are merged from
// (OUTDIR/frame_scores.jsonl, one JSON object per line, doubles written to round-trip exactly).
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "metrics/extra_metrics.h"
#include "metrics/frame_metrics.h"

namespace hdc::metrics {

struct MethodFrameResult {
  std::optional<FrameScore> score;       // nullopt: skipped, see error
  std::string error;                     // the reason, naming the file (skipped frames only)
  std::optional<ExtraFrameScore> extra;  // --extra-metrics / --aligned only
};

struct FrameResults {
  std::size_t position = 0;  // index in the whole selection (all shards), dataset order
  std::string frame_id;
  std::string camera;
  std::string scene_type;
  std::vector<std::string> objects;        // io::Frame::objects (TransCG model_list)
  std::vector<MethodFrameResult> methods;  // in the evaluation's method order
};

// {"position", "frame_id", "camera", "scene_type", "methods": [{"score": {"object": sums,
// "whole": sums, "bins": [sums...]}} | {"error": text}]}, sums = {"pixels", "sse", "sae", "sre",
// "within": [3], "invalid"}; a method's object also holds "extra" (extra_metrics.h to_json)
// where the run computed the extra metrics. "objects" (a list of strings, after "scene_type") is
// written only where the frame has some, and read as empty where absent.
nlohmann::json to_json(const FrameResults& frame);

// One pixel-sum record {"pixels", "sse", "sae", "sre", "within": [3], "invalid"} (doubles
// round-trip); the inverse throws MetricsError naming `where` and `field`.
nlohmann::json to_json(const PixelSums& sums);
PixelSums pixel_sums_from_json(const nlohmann::json& json, const std::string& where,
                               const std::string& field);
// Inverse of to_json. Throws MetricsError naming `where` (file and line) and the field at fault,
// also when the frame does not have exactly `methods` method entries or `bins` depth bins.
FrameResults frame_results_from_json(const nlohmann::json& json, std::size_t methods,
                                     std::size_t bins, const std::string& where);

}  // namespace hdc::metrics
