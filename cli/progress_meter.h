// Progress of a long run on stderr: a bar redrawn in place on a terminal (frames done,
// frames/s, ETA), plain periodic lines otherwise (logs, Slurm, CI).
#pragma once

#include <cstddef>
#include <cstdio>
#include <string>

#include "runs/evaluation.h"

namespace hdc::cli {

class ProgressMeter {
 public:
  // `label` starts every line. Frames reused from an interrupted run count as done but not in
  // the rate.
  ProgressMeter(std::string label, std::FILE* out = stderr);

  // How often update() should be called (the evaluation's progress_interval_seconds).
  double interval_seconds() const { return terminal_ ? 0.25 : 10.0; }
  void update(const runs::EvaluationProgress& progress);
  // Ends the bar's line on a terminal.
  void finish();

 private:
  std::string label_;
  std::FILE* out_;
  bool terminal_;
  bool drawn_ = false;
};

// "1h02m", "3m07s", "12s".
std::string format_duration(double seconds);

}  // namespace hdc::cli
