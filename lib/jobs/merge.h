// `hdc-eval merge`: combines the OUTDIRs of `--shard K/N` runs into the result of one run over
// the whole selection. Each shard's frame_scores.jsonl holds the sufficient statistics of its
// frames; aggregated in selection order they give exactly what a single run aggregates (same
// sums in the same order), and the predictions.h5 files are joined. The merged OUTDIR has the
// single run's files (docs/formats.md), its run.json naming the shards in merged_from. Shards of
// `hdc-eval align` are merged the same way (jobs/alignment_run.h).
#pragma once

#include <cstddef>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "jobs/alignment_run.h"
#include "runs/evaluation.h"

namespace hdc::jobs {

struct MergeOptions {
  std::vector<std::filesystem::path> inputs;  // the shards' OUTDIRs, all N of them
  std::filesystem::path out;
  bool write_report = true;  // needs the dataset at the root the shards recorded
  std::string command;       // recorded in summary.json (jobs/command_line.h)
  bool restart = false;      // replace another complete result in `out`

  // "" when valid, else the option at fault (no input, no --out); the inputs' contents are
  // checked by the job.
  std::string invalid_reason() const;
};

struct MergeResult {
  std::size_t shards = 0;
  runs::EvaluationResult result;
  // Set instead of `result` when the shards are align runs (run_alignment_merge).
  std::optional<AlignmentRunResult> alignment;
  std::filesystem::path report;  // OUTDIR/report.html, empty without a report
};

// Throws JobError when the inputs are not the complete, finished shards of one run (naming the
// folder and what differs), and the libraries' errors for unreadable files.
MergeResult run_merge(const MergeOptions& options);

}  // namespace hdc::jobs
