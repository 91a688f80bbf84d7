#include "io/load_policy.h"

#include <algorithm>
#include <stdexcept>

#include "io/error.h"

namespace hdc::io {

OnError parse_on_error(std::string_view text) {
  if (text == "fail") return OnError::kFail;
  if (text == "skip") return OnError::kSkip;
  throw std::invalid_argument("--on-error must be 'fail' or 'skip', got '" + std::string(text) +
                              "'");
}

void SkipLog::add(std::string frame_id, std::string message) {
  std::lock_guard lock(mutex_);
  entries_.push_back({std::move(frame_id), std::move(message)});
}

std::size_t SkipLog::count() const {
  std::lock_guard lock(mutex_);
  return entries_.size();
}

std::vector<SkipLog::Entry> SkipLog::entries() const {
  std::vector<Entry> copy;
  {
    std::lock_guard lock(mutex_);
    copy = entries_;
  }
  std::sort(copy.begin(), copy.end(),
            [](const Entry& a, const Entry& b) { return a.frame_id < b.frame_id; });
  return copy;
}

std::optional<Frame> load_frame(const Dataset& dataset, std::size_t index, OnError policy,
                                SkipLog* log, const LoadParts& parts) {
  if (policy == OnError::kFail) return dataset.load(index, parts);
  try {
    return dataset.load(index, parts);
  } catch (const IoError& e) {
    if (log) log->add(dataset.record(index).id, e.what());
    return std::nullopt;
  }
}

}  // namespace hdc::io
