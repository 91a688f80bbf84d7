#include "core/home_thread.h"

namespace hdc::core {

HomeThread::HomeThread() : thread_([this] { loop(); }) {}

HomeThread::~HomeThread() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
  }
  ready_.notify_one();
  thread_.join();
}

void HomeThread::submit(std::function<void()> work) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    queue_.push(std::move(work));
  }
  ready_.notify_one();
}

void HomeThread::loop() {
  for (;;) {
    std::function<void()> work;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      ready_.wait(lock, [this] { return stopping_ || !queue_.empty(); });
      if (queue_.empty()) return;  // stopping, and nothing left
      work = std::move(queue_.front());
      queue_.pop();
    }
    work();  // a packaged_task: its exception goes to the caller's future
  }
}

}  // namespace hdc::core
