#include "kernels/parallel.h"

#include <omp.h>

#include <algorithm>
#include <exception>

namespace hdc::model {

void parallel_for(std::int64_t n, std::int64_t grain,
                  const std::function<void(std::int64_t, std::int64_t)>& fn) {
  if (n <= 0) return;
  if (grain < 1) grain = 1;
  const std::int64_t pieces = (n + grain - 1) / grain;
  const int threads = static_cast<int>(std::min<std::int64_t>(omp_get_max_threads(), pieces));
  if (threads <= 1 || omp_in_parallel()) {
    fn(0, n);
    return;
  }
  // Pieces of `grain` iterations handed out on demand: when a worker is descheduled (a loaded
  // machine) the others take its share. No piece depends on another, so which thread runs it
  // does not change the result. Exceptions may not leave an OpenMP region: the first one is
  // carried out.
  std::exception_ptr error;
#pragma omp parallel for num_threads(threads) schedule(dynamic, 1)
  for (std::int64_t piece = 0; piece < pieces; ++piece) {
    const std::int64_t begin = piece * grain, end = std::min(n, begin + grain);
    try {
      fn(begin, end);
    } catch (...) {
#pragma omp critical(hdc_model_parallel_for_error)
      if (!error) error = std::current_exception();
    }
  }
  if (error) std::rethrow_exception(error);
}

// Inside an enclosing parallel region a parallel_for runs on its caller, whose index in that
// region's team is below the team's size.
int parallel_slots() {
  return omp_in_parallel() ? omp_get_num_threads() : std::max(1, omp_get_max_threads());
}

int parallel_slot() { return omp_get_thread_num(); }

void run_with_threads(int threads, const std::function<void()>& fn) {
  if (threads <= 0) {
    fn();
    return;
  }
  // The thread count is a per-thread OpenMP setting: it affects only this call's thread.
  struct Restore {
    int previous;
    ~Restore() { omp_set_num_threads(previous); }
  } restore{omp_get_max_threads()};
  omp_set_num_threads(threads);
  fn();
}

}  // namespace hdc::model
