// What an evaluation writes beside the metrics contract so that `hdc-eval merge` can combine it
// and a resumed run can check it: the run's fingerprint (OUTDIR/run.json "fingerprint") and the
// per-frame record (OUTDIR/frame_scores.jsonl). One definition for the main job, merge and the
// Python module's Evaluator, so their OUTDIRs are interchangeable. The files: docs/formats.md.
#pragma once

#include <cstddef>
#include <filesystem>
#include <set>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "io/dataset.h"
#include "metrics/evaluation.h"
#include "metrics/frame_results.h"
#include "metrics/protocol.h"

namespace hdc::metrics {

// The main job's protocol options on top of a named protocol: a depth range (< 0: the protocol's
// default; TransCG-like protocols, which range-limit the GT, apply it to GT and input, the
// others to the input only) and the official empty-mask behaviour. Validated; throws
// MetricsError.
struct ProtocolOverrides {
  double min_depth = -1.0;
  double max_depth = -1.0;
  bool compat = false;       // = empty_mask "zero-error-full-delta" (an error if empty_mask differs)
  std::string empty_mask;    // EmptyMaskRule name; empty: the preset's
  std::string failed_frame;  // FailedFrameRule name; empty: the preset's
  std::string rgb_input;     // RgbInput name; empty: the preset's
};
Protocol make_protocol(const std::string& name, const ProtocolOverrides& overrides);

// A protocol that names its frame set (the ClearGrasp real protocols) selects it as the
// dataset's subsets; subsets given explicitly must agree (MetricsError otherwise). A plain
// cleargrasp evaluation records its subsets (or "all") in protocol.frame_set.
void resolve_frame_set(Protocol& protocol, io::DatasetOptions& dataset);

// Everything that decides a run's results: dataset selection (root made absolute), protocol,
// methods (JSON objects with at least name, kind and source), kept predictions, excluded ids,
// the on-error policy and the shard (shard_index 0-based).
nlohmann::json run_fingerprint(const io::DatasetOptions& dataset, const Protocol& protocol,
                               const nlohmann::json& methods,
                               const std::vector<std::string>& kept_predictions,
                               const std::set<std::string>& exclude, const std::string& on_error,
                               std::size_t shard_index, std::size_t shard_count);

// run.json's "selection": selected, excluded and unknown_excludes of `result`.
nlohmann::json run_selection(const EvaluationResult& result);

// Writes OUTDIR/frame_scores.jsonl (the frames in position order, one JSON line each) and then
// OUTDIR/run.json (`run`, which holds the fingerprint), each atomically. Throws io::IoError.
void write_run_record(const std::filesystem::path& out_dir, std::vector<const FrameResults*> frames,
                      const nlohmann::json& run);

}  // namespace hdc::metrics
