// The one exception type of the job layer: a job's options or inputs do not make a run (a bad
// shard, a mislabelled ablation variant, shards of different runs). Errors of the libraries a
// job calls (io::IoError, metrics::MetricsError, model::ModelError, ...) pass through unchanged.
#pragma once

#include <stdexcept>
#include <string>

namespace hdc::jobs {

class JobError : public std::runtime_error {
 public:
  explicit JobError(const std::string& what) : std::runtime_error(what) {}
};

}  // namespace hdc::jobs
