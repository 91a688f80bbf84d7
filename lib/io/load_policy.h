// What to do when one frame of a dataset cannot be read: stop (the default) or skip it, count it
// and report it. Evaluation and `hdc-eval info` share this so `--on-error skip` means one thing.
#pragma once

#include <cstddef>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "io/dataset.h"

namespace hdc::io {

enum class OnError { kFail, kSkip };

// "fail" | "skip"; anything else throws std::invalid_argument.
OnError parse_on_error(std::string_view text);

// Thread-safe record of skipped frames.
class SkipLog {
 public:
  struct Entry {
    std::string frame_id;
    std::string message;  // the IoError's what(): names the file and the problem
  };
  void add(std::string frame_id, std::string message);
  std::size_t count() const;
  // Entries sorted by frame id (deterministic whatever the load order was).
  std::vector<Entry> entries() const;

 private:
  mutable std::mutex mutex_;
  std::vector<Entry> entries_;
};

// Loads frame `index`. With OnError::kFail an IoError propagates; with kSkip it is recorded in
// `log` (if given) and nullopt is returned. Errors other than IoError always propagate.
std::optional<Frame> load_frame(const Dataset& dataset, std::size_t index, OnError policy,
                                SkipLog* log = nullptr, const LoadParts& parts = {});

}  // namespace hdc::io
