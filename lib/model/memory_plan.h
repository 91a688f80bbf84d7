// A static memory plan for one forward pass, in the manner of ONNX Runtime's memory planner and
// ggml's graph allocator: the pass's buffer requests and their lifetimes, recorded once per input
// size (a pass is deterministic for a given size, thread count and precision), are laid out in
// one arena so that later passes take every intermediate from it: no allocation, no page fault.
#pragma once

#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

namespace hdc::model {

// The order in which a pass acquired and released its buffers. Request i is the i-th acquire.
struct AllocationTrace {
  struct Event {
    std::size_t request = 0;
    bool acquire = true;
    bool operator==(const Event&) const = default;
  };
  std::vector<std::size_t> sizes;  // bytes of each request
  std::vector<Event> events;

  std::size_t add_acquire(std::size_t bytes);  // returns the request's index
  void add_release(std::size_t request);
};

struct MemoryPlan {
  static constexpr std::size_t kUnplanned = std::numeric_limits<std::size_t>::max();
  static constexpr std::size_t kAlignment = 64;

  AllocationTrace trace;  // what a pass served by this plan must do again, event for event
  // Arena offset of each request, 64-byte aligned; kUnplanned for a request still held when the
  // pass ended (the output, which outlives the pass: it comes from elsewhere).
  std::vector<std::size_t> offsets;
  std::size_t arena_bytes = 0;
  // The most bytes held at once by planned requests (sizes rounded to the alignment): no plan
  // can use a smaller arena, and for a pass whose buffers nest or chain the plan meets it.
  std::size_t peak_live_bytes = 0;
};

// What a model's plans hold (for `hdc-eval bench` and the tests).
struct MemoryPlanStats {
  std::size_t plans = 0;
  std::size_t arena_bytes = 0;      // all arenas together (one per concurrent caller and size)
  std::size_t peak_live_bytes = 0;  // largest over the plans
  std::size_t last_from_arena = 0, last_from_pool = 0;  // requests of the latest pass
  std::size_t replans = 0;  // plans dropped because a pass did not repeat them
};

// Greedy by size: the largest request first, each at the lowest offset where it overlaps no
// placed request whose lifetime intersects its own.
MemoryPlan plan_memory(AllocationTrace trace);

}  // namespace hdc::model
