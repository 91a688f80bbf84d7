// Where a forward pass's buffers come from. Every feature map, token matrix and kernel
// temporary of the runner is taken with acquire_buffer() and given back with release_buffer().
// Outside a planned pass they come from the runner's buffer pool (model/buffer_pool.h). Model
// runs each pass under a PassMemory: the first pass at an input size records its requests and
// builds a MemoryPlan (model/memory_plan.h); later passes at that size take every planned
// buffer from the plan's arena, so that they allocate nothing and fault no page in.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <unordered_map>
#include <vector>

#include "model/buffer_pool.h"  // acquire_buffer, release_buffer
#include "model/memory_plan.h"

namespace hdc::model {

// One pass's allocations on the thread that runs it (the layers allocate on the calling thread;
// only their inner loops run on workers, which allocate nothing from here). A replay follows
// its plan while the pass repeats the recorded requests exactly; at the first difference it goes
// on with the pool (diverged()), so a plan can never hand out memory that is still in use.
class PassMemory {
 public:
  // Thrown by a recording pass whose planned buffers would hold more than its limit at once
  // (Model turns it into a ModelError that names the input size).
  struct LimitExceeded {
    std::size_t needed = 0, limit = 0;  // bytes live with the refused request; the limit
  };

  // Records; `limit` > 0 caps the bytes its planned buffers may hold at once.
  explicit PassMemory(std::size_t limit = 0);
  PassMemory(const MemoryPlan& plan, char* arena);  // replays
  ~PassMemory();
  PassMemory(const PassMemory&) = delete;
  PassMemory& operator=(const PassMemory&) = delete;

  void* acquire(std::size_t bytes);
  // false: not a buffer of this pass (the caller gives it to the pool).
  bool release(void* p) noexcept;

  AllocationTrace take_trace() { return std::move(trace_); }
  bool diverged() const { return diverged_; }
  std::size_t arena_blocks_held() const { return arena_held_; }
  std::size_t from_arena() const { return from_arena_; }
  std::size_t from_pool() const { return from_pool_; }

  // The pass running on this thread, or nullptr.
  static PassMemory* current();

 private:
  friend class PassMemoryScope;
  bool expect(const AllocationTrace::Event& e);

  const MemoryPlan* plan_ = nullptr;
  char* arena_ = nullptr;
  AllocationTrace trace_;
  std::size_t next_ = 0;
  bool diverged_ = false;
  std::unordered_map<void*, std::size_t> held_;  // request of each buffer held, by address
  std::size_t arena_held_ = 0, from_arena_ = 0, from_pool_ = 0;
  std::size_t limit_ = 0, live_bytes_ = 0;  // recording only
  PassMemory* outer_ = nullptr;
};

// Makes `memory` the calling thread's current pass for its lifetime.
class PassMemoryScope {
 public:
  explicit PassMemoryScope(PassMemory& memory);
  ~PassMemoryScope();
  PassMemoryScope(const PassMemoryScope&) = delete;
  PassMemoryScope& operator=(const PassMemoryScope&) = delete;

 private:
  PassMemory& memory_;
};

// A model's plans, one per (height, width, threads, precision). Thread-safe: concurrent passes
// of one size each get an arena of their own.
class MemoryPlans {
 public:
  using Key = std::array<std::int64_t, 4>;
  MemoryPlans() = default;
  ~MemoryPlans();
  MemoryPlans(const MemoryPlans&) = delete;
  MemoryPlans& operator=(const MemoryPlans&) = delete;

  // Runs `pass` under the plan for `key`, recording one where there is none yet; a recording
  // pass whose planned buffers would exceed `limit` bytes at once (0: no limit) throws
  // PassMemory::LimitExceeded, and so does a plan whose arena exceeds it.
  template <class T>
  T run(const Key& key, const std::function<T()>& pass, std::size_t limit = 0) {
    T result;
    run_erased(
        key, [&] { result = pass(); }, limit);
    return result;
  }
  MemoryPlanStats stats() const;

 private:
  struct Entry {
    std::shared_ptr<const MemoryPlan> plan;
    std::vector<char*> idle_arenas;  // each plan->arena_bytes long
  };
  void run_erased(const Key& key, const std::function<void()>& pass, std::size_t limit);

  mutable std::mutex mutex_;
  std::map<Key, Entry> entries_;
  std::size_t last_from_arena_ = 0, last_from_pool_ = 0, replans_ = 0;
};

}  // namespace hdc::model
