// `hdc-eval align`: the camera/depth alignment checks of lib/calib over a dataset, parallel over
// frames (core/for_each_frame.h), with overlay pictures of the first flagged frames; writes
// alignment.csv, alignment.json, flagged.txt and alignment.html (docs/formats.md) into `out`.
#pragma once

#include <cstddef>
#include <filesystem>
#include <string>

#include "calib/alignment.h"
#include "io/dataset.h"
#include "io/load_policy.h"

namespace hdc::jobs {

struct AlignmentRunOptions {
  io::DatasetOptions dataset;
  std::filesystem::path out;
  calib::AlignmentOptions checks;
  int threads = 0;  // 0 = all cores
  int max_overlays = 100;
  io::OnError on_error = io::OnError::kFail;
  std::string command;  // recorded in alignment.json (jobs/command_line.h)

  // Empty when the options make a run, else what is wrong (naming the command-line option).
  std::string invalid_reason() const;
};

struct AlignmentRunResult {
  calib::AlignmentReport report;            // as written
  std::size_t by_status[4] = {0, 0, 0, 0};  // ok, flagged, insufficient, not_converged
  std::size_t units_errors = 0;             // frames with a depth units finding
  std::size_t skipped = 0;                  // unreadable frames (OnError::kSkip)
};

// Throws JobError for invalid options and the libraries' errors (io::IoError naming the first
// unreadable frame in dataset order with OnError::kFail, calib::CalibError).
AlignmentRunResult run_alignment(const AlignmentRunOptions& options);

}  // namespace hdc::jobs
