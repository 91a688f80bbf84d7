#include "engine/pass_memory.h"

#include "model/buffer_pool.h"

namespace hdc::model {
namespace {

// Smaller requests (shapes, small vectors) come from operator new: the C library's heap serves
// them from memory it already holds, and planning them would only lengthen the trace.
constexpr std::size_t kMinPlannedBytes = 64u << 10;

thread_local PassMemory* current_pass = nullptr;

std::size_t rounded(std::size_t bytes) {
  return (std::max<std::size_t>(bytes, 1) + MemoryPlan::kAlignment - 1) / MemoryPlan::kAlignment *
         MemoryPlan::kAlignment;
}

// Arenas that a diverged pass left with buffers still held (which then outlive the pass): never
// reused nor freed, so that those buffers stay valid. A plan diverges only if a pass at the same
// size, threads and precision allocates differently, which the runner's passes do not.
std::mutex retired_mutex;
std::vector<char*>& retired_arenas() {
  static auto* arenas = new std::vector<char*>;
  return *arenas;
}

}  // namespace

void* acquire_buffer(std::size_t bytes) {
  PassMemory* pass = current_pass;
  if (pass && bytes >= kMinPlannedBytes) return pass->acquire(bytes);
  return buffer_pool().acquire(bytes);
}

void release_buffer(void* p, std::size_t bytes) noexcept {
  if (!p) return;
  PassMemory* pass = current_pass;
  if (pass && bytes >= kMinPlannedBytes && pass->release(p)) return;
  buffer_pool().release(p, bytes);
}

PassMemory::PassMemory(std::size_t limit) : limit_(limit) {}

PassMemory::PassMemory(const MemoryPlan& plan, char* arena) : plan_(&plan), arena_(arena) {}

PassMemory::~PassMemory() = default;

PassMemory* PassMemory::current() { return current_pass; }

bool PassMemory::expect(const AllocationTrace::Event& e) {
  if (diverged_) return false;
  if (next_ < plan_->trace.events.size() && plan_->trace.events[next_] == e) {
    ++next_;
    return true;
  }
  diverged_ = true;
  return false;
}

void* PassMemory::acquire(std::size_t bytes) {
  if (!plan_) {  // recording
    if (limit_ && live_bytes_ + rounded(bytes) > limit_)
      throw LimitExceeded{live_bytes_ + rounded(bytes), limit_};
    void* p = buffer_pool().acquire(bytes);
    held_.emplace(p, trace_.add_acquire(bytes));
    live_bytes_ += rounded(bytes);
    ++from_pool_;
    return p;
  }
  // The request the plan expects next, if the pass still follows it.
  std::size_t request = MemoryPlan::kUnplanned;
  if (!diverged_ && next_ < plan_->trace.events.size()) {
    const auto& e = plan_->trace.events[next_];
    if (e.acquire && rounded(plan_->trace.sizes[e.request]) == rounded(bytes)) request = e.request;
  }
  if (request == MemoryPlan::kUnplanned || !expect({request, true})) {
    diverged_ = true;
    ++from_pool_;
    return buffer_pool().acquire(bytes);
  }
  if (plan_->offsets[request] == MemoryPlan::kUnplanned) {
    void* p = buffer_pool().acquire(bytes);
    held_.emplace(p, request);
    ++from_pool_;
    return p;
  }
  void* p = arena_ + plan_->offsets[request];
  held_.emplace(p, request);
  ++arena_held_;
  ++from_arena_;
  return p;
}

bool PassMemory::release(void* p) noexcept {
  const auto it = held_.find(p);
  const bool in_arena = arena_ && p >= static_cast<void*>(arena_) &&
                        p < static_cast<void*>(arena_ + plan_->arena_bytes);
  if (it == held_.end()) return in_arena;  // pool buffers from before a divergence: the pool's
  const std::size_t request = it->second;
  held_.erase(it);
  if (!plan_) {
    live_bytes_ -= rounded(trace_.sizes[request]);
    trace_.add_release(request);
    return false;  // the pool takes it back
  }
  expect({request, false});
  if (in_arena) {
    --arena_held_;
    return true;
  }
  return false;
}

PassMemoryScope::PassMemoryScope(PassMemory& memory) : memory_(memory) {
  memory_.outer_ = current_pass;
  current_pass = &memory_;
}

PassMemoryScope::~PassMemoryScope() { current_pass = memory_.outer_; }

MemoryPlans::~MemoryPlans() {
  for (auto& [key, entry] : entries_)
    if (entry.plan)
      for (char* a : entry.idle_arenas) buffer_pool().release(a, entry.plan->arena_bytes);
}

void MemoryPlans::run_erased(const Key& key, const std::function<void()>& pass, std::size_t limit) {
  std::shared_ptr<const MemoryPlan> plan;
  char* arena = nullptr;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    Entry& e = entries_[key];
    plan = e.plan;
    if (plan && !e.idle_arenas.empty()) {
      arena = e.idle_arenas.back();
      e.idle_arenas.pop_back();
    }
  }
  if (!plan) {
    PassMemory memory(limit);
    {
      const PassMemoryScope scope(memory);
      pass();
    }
    auto built = std::make_shared<const MemoryPlan>(plan_memory(memory.take_trace()));
    // Idle pool blocks of the recorded pass would sit beside the arena the next pass takes.
    buffer_pool().trim();
    std::lock_guard<std::mutex> lock(mutex_);
    Entry& e = entries_[key];
    if (!e.plan) e.plan = std::move(built);
    last_from_arena_ = 0;
    last_from_pool_ = memory.from_pool();
    return;
  }
  if (!arena && plan->arena_bytes) {
    if (limit && plan->arena_bytes > limit)
      throw PassMemory::LimitExceeded{plan->arena_bytes, limit};
    arena = static_cast<char*>(buffer_pool().acquire(plan->arena_bytes));
  }
  PassMemory memory(*plan, arena);
  // Hands the arena back (or retires it) however the pass ends.
  struct Return {
    MemoryPlans& self;
    const Key& key;
    const std::shared_ptr<const MemoryPlan>& plan;
    PassMemory& memory;
    char* arena;
    ~Return() {
      std::lock_guard<std::mutex> lock(self.mutex_);
      Entry& e = self.entries_[key];
      self.last_from_arena_ = memory.from_arena();
      self.last_from_pool_ = memory.from_pool();
      if (memory.diverged() && e.plan == plan) {
        e.plan.reset();  // the next pass records again; the idle arenas have the old size
        for (char* a : e.idle_arenas) buffer_pool().release(a, plan->arena_bytes);
        e.idle_arenas.clear();
        ++self.replans_;
      }
      if (!arena) return;
      if (memory.arena_blocks_held()) {
        std::lock_guard<std::mutex> retired(retired_mutex);
        retired_arenas().push_back(arena);
      } else if (e.plan == plan) {
        e.idle_arenas.push_back(arena);
      } else {
        buffer_pool().release(arena, plan->arena_bytes);
      }
    }
  } give_back{*this, key, plan, memory, arena};
  const PassMemoryScope scope(memory);
  pass();
}

MemoryPlanStats MemoryPlans::stats() const {
  std::lock_guard<std::mutex> lock(mutex_);
  MemoryPlanStats s;
  for (const auto& [key, e] : entries_) {
    if (!e.plan) continue;
    ++s.plans;
    s.arena_bytes += e.idle_arenas.size() * e.plan->arena_bytes;
    s.peak_live_bytes = std::max(s.peak_live_bytes, e.plan->peak_live_bytes);
  }
  s.last_from_arena = last_from_arena_;
  s.last_from_pool = last_from_pool_;
  s.replans = replans_;
  return s;
}

}  // namespace hdc::model
