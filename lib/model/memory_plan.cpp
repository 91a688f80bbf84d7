#include "model/memory_plan.h"

#include <algorithm>
#include <numeric>

namespace hdc::model {
namespace {

std::size_t aligned(std::size_t bytes) {
  return (std::max<std::size_t>(bytes, 1) + MemoryPlan::kAlignment - 1) / MemoryPlan::kAlignment *
         MemoryPlan::kAlignment;
}

}  // namespace

std::size_t AllocationTrace::add_acquire(std::size_t bytes) {
  sizes.push_back(bytes);
  events.push_back({sizes.size() - 1, true});
  return sizes.size() - 1;
}

void AllocationTrace::add_release(std::size_t request) { events.push_back({request, false}); }

MemoryPlan plan_memory(AllocationTrace trace) {
  const std::size_t n = trace.sizes.size();
  // Lifetime of each request in event positions: [first, last); last = npos while held at the end.
  constexpr std::size_t npos = MemoryPlan::kUnplanned;
  std::vector<std::size_t> first(n, npos), last(n, npos);
  for (std::size_t i = 0; i < trace.events.size(); ++i) {
    const auto& e = trace.events[i];
    (e.acquire ? first : last)[e.request] = i;
  }
  MemoryPlan plan;
  plan.offsets.assign(n, npos);

  std::size_t live = 0;
  for (const auto& e : trace.events) {
    if (last[e.request] == npos) continue;
    if (e.acquire) {
      live += aligned(trace.sizes[e.request]);
      plan.peak_live_bytes = std::max(plan.peak_live_bytes, live);
    } else {
      live -= aligned(trace.sizes[e.request]);
    }
  }

  std::vector<std::size_t> order;
  for (std::size_t r = 0; r < n; ++r)
    if (last[r] != npos) order.push_back(r);
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return trace.sizes[a] > trace.sizes[b]; });
  struct Placed {
    std::size_t offset, size, first, last;
  };
  std::vector<Placed> placed;
  std::vector<const Placed*> overlapping;
  for (std::size_t r : order) {
    const std::size_t size = aligned(trace.sizes[r]);
    overlapping.clear();
    for (const Placed& p : placed)
      if (p.first < last[r] && first[r] < p.last) overlapping.push_back(&p);
    std::sort(overlapping.begin(), overlapping.end(),
              [](const Placed* a, const Placed* b) { return a->offset < b->offset; });
    std::size_t offset = 0;
    for (const Placed* p : overlapping) {
      if (p->offset >= offset + size) break;  // the gap before p holds it
      offset = std::max(offset, p->offset + p->size);
    }
    plan.offsets[r] = offset;
    plan.arena_bytes = std::max(plan.arena_bytes, offset + size);
    placed.push_back({offset, size, first[r], last[r]});
  }
  plan.trace = std::move(trace);
  return plan;
}

}  // namespace hdc::model
