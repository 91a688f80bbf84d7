// Splitting work over threads. The caller picks the thread count once per forward pass by
// running it inside a ThreadLimit; the layers only say which loops may run in parallel.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>

namespace hdc::model {

// Runs fn(begin, end) over sub-ranges of [0, n) in parallel; `grain` is the smallest useful
// piece of work (in loop iterations).
void parallel_for(std::int64_t n, std::int64_t grain,
                  const std::function<void(std::int64_t, std::int64_t)>& fn);

// Runs fn with at most `threads` worker threads (<= 0: all cores).
void run_with_threads(int threads, const std::function<void()>& fn);

}  // namespace hdc::model
