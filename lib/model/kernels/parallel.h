// Splitting work over threads. The caller picks the thread count once per forward pass by
// running it inside run_with_threads; the layers only say which loops may run in parallel.
// OpenMP, the threading runtime of Debian's oneDNN build, runs both these loops and the oneDNN
// kernels, so one team of threads serves the whole pass (a second runtime's workers would only
// compete with it for the cores).
#pragma once

#include <cstdint>
#include <functional>
#include <memory>

namespace hdc::model {

// Runs fn(begin, end) over sub-ranges of [0, n) in parallel; `grain` is the smallest useful
// piece of work (in loop iterations); pieces of that size go to whichever thread is free, so fn
// must not depend on how [0, n) is split (no reductions across pieces).
void parallel_for(std::int64_t n, std::int64_t grain,
                  const std::function<void(std::int64_t, std::int64_t)>& fn);

// The most threads a parallel_for started now would use, and the index (0 .. that - 1) of the
// thread running the calling piece (0 outside a parallel_for): for per-thread scratch, taken
// before the loop on the calling thread (workers allocate nothing).
int parallel_slots();
int parallel_slot();

// Runs fn with at most `threads` worker threads (<= 0: all cores) on the calling thread.
void run_with_threads(int threads, const std::function<void()>& fn);

}  // namespace hdc::model
