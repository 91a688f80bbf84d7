// A thread of its own for work that must always run on the same thread, handed over from any
// other thread: HomeThread::run(f) runs f there, waits, and returns its result (or rethrows).
// Why: the CPU runner parallelises with OpenMP, and libgomp keeps one team of worker threads per
// thread that starts a parallel region. Forward passes started from the evaluation pipeline's
// TBB threads would create a team for each of them; with more OpenMP threads than cores, libgomp
// stops spinning between parallel regions and its workers sleep and wake hundreds of times per
// pass, leaving the cores idle for a fifth of the time. One home thread keeps one team.
#pragma once

#include <condition_variable>
#include <functional>
#include <future>
#include <memory>
#include <mutex>
#include <queue>
#include <thread>
#include <type_traits>

namespace hdc::core {

class HomeThread {
 public:
  HomeThread();
  ~HomeThread();  // finishes the work already handed over, then joins
  HomeThread(const HomeThread&) = delete;
  HomeThread& operator=(const HomeThread&) = delete;

  // Runs `f` on the home thread after the work handed over before it; blocks the caller (it
  // does not take other tasks meanwhile) until `f` is done. Called from the home thread itself,
  // it runs `f` directly.
  template <typename F>
  std::invoke_result_t<F&> run(F&& f) {
    using R = std::invoke_result_t<F&>;
    if (std::this_thread::get_id() == thread_.get_id()) return f();
    std::packaged_task<R()> task(std::forward<F>(f));
    std::future<R> result = task.get_future();
    submit([&task] { task(); });
    return result.get();
  }

  // Hands `f` over to run after the work handed over before it and returns at once; the
  // future gives its result or rethrows its exception. (Work handed over later runs after it.)
  template <typename F>
  std::future<std::invoke_result_t<F&>> post(F&& f) {
    using R = std::invoke_result_t<F&>;
    auto task = std::make_shared<std::packaged_task<R()>>(std::forward<F>(f));
    std::future<R> result = task->get_future();
    submit([task] { (*task)(); });
    return result;
  }

 private:
  void submit(std::function<void()> work);
  void loop();

  std::mutex mutex_;
  std::condition_variable ready_;
  std::queue<std::function<void()>> queue_;
  bool stopping_ = false;
  std::thread thread_;  // last: starts once the members above exist
};

}  // namespace hdc::core
