// What an evaluation writes beside the metrics contract so that `hdc-eval merge` can combine it
// and a resumed run can check it: run.json (RunDescription: the run's fingerprint, selection,
// weights provenance, report options and, after a merge, its shards) and the per-frame record
// frame_scores.jsonl. One definition for the main job, merge and the Python module's Evaluator,
// so their OUTDIRs are interchangeable. The files: docs/formats.md.
#pragma once

#include <cstddef>
#include <filesystem>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "io/dataset.h"
#include "metrics/frame_results.h"
#include "metrics/protocol.h"
#include "runs/evaluation.h"
#include "runs/provenance.h"

namespace hdc::runs {

// The run engine works in lib/metrics' terms (protocols, per-frame metrics, accumulators).
using namespace hdc::metrics;

// One evaluated method as run.json names it.
struct RunMethod {
  std::string name;
  std::string kind;       // model | store | raw | inpaint | python
  std::string source;     // weights file, prediction store, or the built-in's description
  std::string sha256;     // models: of the weights file
  std::string precision;  // models: fp32 | bf16
  std::string file;       // stored predictions: the store as given (absolute)
};

// Everything that decides a run's results (run.json "fingerprint"; a resumed run must match it).
struct RunFingerprint {
  io::DatasetOptions dataset;  // root absolute
  Protocol protocol;
  std::vector<RunMethod> methods;
  std::vector<std::string> kept_predictions;  // methods whose predictions are in predictions.h5
  std::set<std::string> exclude;              // excluded frame ids
  std::string on_error = "fail";              // fail | skip
  std::size_t shard_index = 0;                // 0-based (written 1-based)
  std::size_t shard_count = 1;
  // Runs with the extra metrics resume only into runs with the same; absent for the
  // others, so their run.json is unchanged.
  struct ExtraMetrics {
    bool aligned = false;
    std::size_t max_chamfer_points = 0;
    bool operator==(const ExtraMetrics&) const = default;
  };
  std::optional<ExtraMetrics> extra_metrics;
};

// The fingerprint of a run of `methods` over `dataset` (its root made absolute, its reader's
// defaults filled in).
RunFingerprint run_fingerprint(const io::DatasetOptions& dataset, const Protocol& protocol,
                               std::vector<RunMethod> methods,
                               std::vector<std::string> kept_predictions,
                               std::set<std::string> exclude, std::string on_error,
                               std::size_t shard_index, std::size_t shard_count);

// A dataset selection as run.json's fingerprint records it (`name`, `root` absolute, `split`,
// `camera`, `subsets`); also the dataset part of other jobs' fingerprints.
nlohmann::json dataset_selection_json(const io::DatasetOptions& dataset);

struct RunSelection {
  std::size_t selected = 0;          // frames of the whole selection (all shards)
  std::size_t excluded = 0;          // left out by the exclude list
  std::size_t unknown_excludes = 0;  // excluded ids not in the selection
};
RunSelection run_selection(const EvaluationResult& result);

// How the report was asked for (so `merge` writes the same report). No constraint here: the
// table name is reports::reported_table's to check, in the library above this one.
struct RunReportOptions {
  std::string reported;  // paper table shown beside the measured rows; empty: none
  bool ablation = false;
};

struct RunDescription {
  RunFingerprint fingerprint;
  RunSelection selection;
  std::map<std::string, WeightsProvenance> weights;  // model methods, by name
  RunReportOptions report;
  std::vector<std::string> merged_from;  // the shards' OUTDIRs (absolute) after a merge
};

nlohmann::json to_json(const RunMethod& method);
nlohmann::json to_json(const RunFingerprint& fingerprint);
nlohmann::json to_json(const RunDescription& run);
// Inverses of to_json; throw MetricsError naming `where` (the file) and the field at fault.
RunFingerprint run_fingerprint_from_json(const nlohmann::json& json, const std::string& where);
RunDescription run_description_from_json(const nlohmann::json& json, const std::string& where);

// Writes OUTDIR/frame_scores.jsonl (the frames in position order, one JSON line each) and then
// OUTDIR/run.json (to_json(run)), each atomically. Throws io::IoError.
void write_run_record(const std::filesystem::path& out_dir, std::vector<const FrameResults*> frames,
                      const RunDescription& run);
// Reads OUTDIR/run.json. Throws io::IoError (missing, unreadable) or MetricsError (malformed).
RunDescription read_run_description(const std::filesystem::path& out_dir);

}  // namespace hdc::runs
