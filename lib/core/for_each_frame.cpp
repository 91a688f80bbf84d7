#include "core/for_each_frame.h"

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <atomic>
#include <exception>
#include <limits>
#include <mutex>

namespace hdc::core {

void for_each_frame(std::size_t count, int threads, const std::function<void(std::size_t)>& body) {
  std::atomic<std::size_t> first_failed{std::numeric_limits<std::size_t>::max()};
  std::exception_ptr error;
  std::mutex mutex;
  tbb::task_arena arena(threads > 0 ? threads : tbb::task_arena::automatic);
  arena.execute([&] {
    tbb::parallel_for(std::size_t{0}, count, [&](std::size_t i) {
      if (i > first_failed.load(std::memory_order_relaxed)) return;
      try {
        body(i);
      } catch (...) {
        std::lock_guard<std::mutex> lock(mutex);
        if (i < first_failed.load(std::memory_order_relaxed)) {
          first_failed.store(i, std::memory_order_relaxed);
          error = std::current_exception();
        }
      }
    });
  });
  if (error) std::rethrow_exception(error);
}

}  // namespace hdc::core
