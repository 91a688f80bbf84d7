// The one exception type of the job layer: a job's options or inputs do not make a run (a bad
// shard, a mislabelled ablation variant, shards of different runs). Errors of the libraries a
// job calls (io::IoError, metrics::MetricsError, model::ModelError, ...) pass through unchanged.
#pragma once

#include "core/error.h"
#include <string>

namespace hdc::jobs {

class JobError : public hdc::Error {
 public:
  explicit JobError(const std::string& what) : hdc::Error(what) {}
};

}  // namespace hdc::jobs
