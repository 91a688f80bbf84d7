// `hdc-eval align`: the camera/depth alignment checks of lib/calib over a dataset, parallel over
// frames (core/for_each_frame.h), with overlay pictures of the first flagged frames; writes
// alignment.csv, alignment.json, flagged.txt, alignment.html (calib/alignment_report.h),
// alignment_frames.jsonl and alignment_run.json (docs/formats.md) into `out`, an output folder
// with the main job's life cycle (jobs/output_folder.h): one writer at a time, `--shard K/N`,
// resume after any kill (.hdc-partial/, jobs/frame_journal.h) with byte-identical results, and
// `hdc-eval merge` of the shards (run_alignment_merge).
#pragma once

#include <cstddef>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "calib/alignment.h"
#include "io/dataset.h"
#include "io/load_policy.h"
#include "runs/evaluation.h"

namespace hdc::jobs {

struct AlignmentRunOptions {
  io::DatasetOptions dataset;
  std::filesystem::path out;
  calib::AlignmentOptions checks;
  int threads = 0;  // 0 = all cores
  int max_overlays = 100;
  io::OnError on_error = io::OnError::kFail;
  std::size_t shard_index = 0;  // 0-based, < shard_count: frames at positions p % count == index
  std::size_t shard_count = 1;
  bool restart = false;              // discard an unfinished or finished run in `out`
  double checkpoint_seconds = 10.0;  // finished frames are made durable at least this often
  std::string command;               // recorded in alignment_run.json (jobs/command_line.h)

  // Progress (called serially at most every progress_interval_seconds) and notices for the
  // user (resuming, nothing to do); all optional.
  std::function<void(const runs::EvaluationProgress&)> progress;
  double progress_interval_seconds = 2.0;
  std::function<void()> progress_done;
  std::function<void(const std::string&)> notice;

  // Empty when the options make a run, else what is wrong (naming the command-line option).
  std::string invalid_reason() const;
};

struct AlignmentRunResult {
  calib::AlignmentReport report;            // as written
  std::size_t by_status[4] = {0, 0, 0, 0};  // ok, flagged, insufficient, not_converged
  std::size_t units_errors = 0;             // frames with a depth units finding
  std::size_t skipped = 0;                  // unreadable frames (OnError::kSkip)
  std::size_t resumed_frames = 0;           // frames taken from an interrupted run
  std::size_t shards = 1;                   // merged shards (run_alignment_merge)
  // `out` already held this command's complete result with unchanged inputs: nothing was run
  // (`report` is empty; the files on disk are the result).
  bool already_finished = false;
};

// Throws JobError for invalid options and the libraries' errors (io::IoError naming the first
// unreadable frame in dataset order with OnError::kFail, calib::CalibError).
AlignmentRunResult run_alignment(const AlignmentRunOptions& options);

// Combines the complete OUTDIRs of all N `--shard K/N` align runs into `out`: exactly the files
// the unsharded run writes (overlays copied from the shards). Throws JobError naming the folder
// and what differs when they are not the shards of one run.
AlignmentRunResult run_alignment_merge(const std::vector<std::filesystem::path>& inputs,
                                       const std::filesystem::path& out, bool restart,
                                       const std::string& command);

}  // namespace hdc::jobs
