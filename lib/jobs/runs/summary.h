// summary.json as one type: what an evaluation's OUTDIR says about its results (docs/formats.md).
// The OUTDIR writer (runs/output_writer.h) writes to_json(make_summary(...)); the reports read
// it back with summary_from_json (reports/eval_run.h), or take make_summary's value directly
// when the report is written by the job that scored the frames.
#pragma once

#include <cstddef>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "metrics/accumulator.h"
#include "runs/evaluation.h"
#include "runs/provenance.h"

namespace hdc::runs {

// The run engine works in lib/metrics' terms (protocols, per-frame metrics, accumulators).
using namespace hdc::metrics;

// One method of summary.json ("methods" {NAME: ...}).
struct SummaryMethod {
  std::string kind;    // model | store | raw | inpaint | python; "" where not recorded
  std::string source;  // weights file, prediction store or the built-in's description
  // frames, empty_mask, pixels, invalid_predictions, metrics (the headline means),
  // whole_image, whole_image_frames, whole_image_empty, pooled, depth_bins.
  DatasetSummary summary;
  std::uint64_t skipped = 0;                 // frames the method could not predict
  std::vector<SkippedFrame> skipped_frames;  // each with its error (hdc-eval writes all)
  // The extra metrics' dataset values (ExtraAccumulator::summary()); null where the
  // run did not compute them (the key is then absent, so other outputs stay byte for byte).
  nlohmann::json extra;
  // The units sanity check (frame_metrics.h FrameScore::units): {frames, findings {finding:
  // frames}, first_frame, likely_cause}; null (key absent) where every frame looked like metres.
  nlohmann::json units_check;
};

struct Summary {
  std::string dataset;
  // to_json(Protocol): every parameter. Kept as JSON, not as a Protocol: a report shows every
  // parameter as recorded, also of folders written by other versions.
  nlohmann::json protocol;
  std::uint64_t frames_total = 0;     // frames of this run
  std::uint64_t frames_selected = 0;  // frames of the whole selection (more in a shard)
  std::uint64_t shard_index = 0;      // 0-based (written 1-based)
  std::uint64_t shard_count = 1;
  std::uint64_t excluded = 0;
  std::uint64_t unknown_excludes = 0;
  std::map<std::string, SummaryMethod> methods;  // by name (the JSON object's order)
  Provenance provenance;
};

// The summary of `result`. Non-finite numbers in the protocol and extras become null, as
// summary.json has them: the value equals what summary_from_json reads back from the file.
Summary make_summary(const EvaluationResult& result, const Provenance& provenance);

// The units sanity check's warning for a method ("" where it found nothing): how many scored
// frames look like the wrong depth unit, the first one and the likely cause; it says that no
// number was changed. The main job prints it, the Python Evaluator warns with it.
std::string units_warning(const MethodResult& method);

nlohmann::json to_json(const Summary& summary);
// Inverse of to_json. Keys that older versions did not write are optional (counts 0,
// frames_selected = frames_total, one shard); dataset, protocol (with a name) and a non-empty
// methods object with each method's frames and metrics are required. Throws MetricsError
// "<where>: <field path> <problem>", e.g. "x/summary.json: methods.A.metrics.rmse is not a
// number".
Summary summary_from_json(const nlohmann::json& json, const std::string& where);

}  // namespace hdc::runs
