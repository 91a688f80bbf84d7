#include "model/buffer_pool.h"

#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <list>
#include <map>
#include <mutex>
#include <unordered_map>
#include <vector>

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace hdc::model {
namespace {

constexpr std::size_t kAlign = 64;
constexpr std::size_t kPage = 4096;

// Huge-page buffers of at least 2 MB are mapped on 2 MB boundaries and marked for transparent
// huge pages: the kernel then faults them in 2 MB at a time instead of 4 KB (the per-page cost,
// not the zeroing, was most of the kernel time of a forward pass). Only the whole 2 MB extents
// inside the buffer become huge pages.
constexpr std::size_t kHuge = 2u << 20;

// Idle bytes kept at most, whatever the high water mark: idle buffers are memory that other
// allocations (token matrices, oneDNN's own) cannot use, so they stay few.
constexpr std::size_t kIdleCap = 32u << 20;

struct Block {
  void* p = nullptr;
  std::size_t size = 0;
  bool mapped = false;  // mmap'd on 2 MB boundaries with MADV_HUGEPAGE (else aligned_alloc)
  bool huge = false;    // asked for as PoolPages::Huge
};

Block system_alloc(std::size_t size, bool huge) {
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  if (huge && size >= kHuge) {
    void* raw =
        mmap(nullptr, size + kHuge, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    if (raw == MAP_FAILED) return {};
    const auto base = reinterpret_cast<std::uintptr_t>(raw);
    const std::uintptr_t start = (base + kHuge - 1) / kHuge * kHuge;
    if (start > base) munmap(raw, start - base);
    const std::uintptr_t end = start + size, mapped_end = base + size + kHuge;
    if (mapped_end > end) munmap(reinterpret_cast<void*>(end), mapped_end - end);
    madvise(reinterpret_cast<void*>(start), size, MADV_HUGEPAGE);  // a hint: failure is harmless
    return {reinterpret_cast<void*>(start), size, true, true};
  }
#endif
  return {std::aligned_alloc(kAlign, size), size, false, huge};
}

void system_free(const Block& b) {
#if defined(__linux__)
  if (b.mapped) {
    munmap(b.p, b.size);
    return;
  }
#endif
  std::free(b.p);
}

// Only a buffer of the same size (in pages) is reused: the same sizes come back in every pass,
// and a larger buffer would hold memory the request does not use (with huge pages, its partly
// written last 2 MB would be committed in full).
bool fits(std::size_t have, std::size_t want) { return have == want; }

// What the pool holds (live + idle) never exceeds the high water mark of live bytes: a released
// buffer stays idle (up to kIdleCap in all), and idle buffers, oldest first, go back to the
// system before a new one would push past that mark.
class Pool {
 public:
  void* acquire(std::size_t bytes, bool huge) {
    const std::size_t size = (bytes + kPage - 1) / kPage * kPage;
    std::vector<Block> to_free;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      auto& idle = idle_[huge];
      auto it = idle.lower_bound(size);
      if (it != idle.end() && fits(it->first, size)) {
        const Block b = *it->second;
        order_.erase(it->second);
        idle.erase(it);
        idle_bytes_ -= b.size;
        take(b);
        ++reuses_;
        return b.p;
      }
      while (!order_.empty() && live_bytes_ + idle_bytes_ + size > high_water_)
        to_free.push_back(evict_oldest());
    }
    for (const Block& b : to_free) system_free(b);
    Block b = system_alloc(size, huge);
    if (!b.p) {
      trim();  // idle buffers of other sizes may be what stands in the way
      b = system_alloc(size, huge);
      if (!b.p) throw std::bad_alloc();
    }
    std::lock_guard<std::mutex> lock(mutex_);
    take(b);
    high_water_ = std::max(high_water_, live_bytes_);
    ++system_allocs_;
    return b.p;
  }

  void release(void* p) noexcept {
    std::vector<Block> to_free;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      auto live = live_.find(p);
      if (live == live_.end()) return;  // not ours: cannot happen through pool_acquire
      const Block b = live->second;
      live_.erase(live);
      live_bytes_ -= b.size;
      order_.push_back(b);
      idle_[b.huge].emplace(b.size, std::prev(order_.end()));
      idle_bytes_ += b.size;
      while (idle_bytes_ > kIdleCap) to_free.push_back(evict_oldest());
    }
    for (const Block& b : to_free) system_free(b);
  }

  void trim() noexcept {
    std::vector<Block> to_free;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      while (!order_.empty()) to_free.push_back(evict_oldest());
    }
    for (const Block& b : to_free) system_free(b);
  }

  PoolCounters counters() {
    std::lock_guard<std::mutex> lock(mutex_);
    return {idle_bytes_, system_allocs_, reuses_};
  }

 private:
  // The callers below hold mutex_.
  void take(const Block& b) {
    live_.emplace(b.p, b);
    live_bytes_ += b.size;
  }

  Block evict_oldest() {
    const Block b = order_.front();
    auto& idle = idle_[b.huge];
    for (auto [it, end] = idle.equal_range(b.size); it != end; ++it)
      if (it->second == order_.begin()) {
        idle.erase(it);
        break;
      }
    order_.pop_front();
    idle_bytes_ -= b.size;
    return b;
  }

  std::mutex mutex_;
  std::list<Block> order_;  // idle buffers, oldest first
  // Idle buffers by size, for huge-page (true) and plain (false) requests apart.
  std::multimap<std::size_t, std::list<Block>::iterator> idle_[2];
  std::unordered_map<void*, Block> live_;
  std::size_t live_bytes_ = 0, idle_bytes_ = 0, high_water_ = 0, system_allocs_ = 0, reuses_ = 0;
};

// Never destroyed: tensors in static storage may outlive any destruction order.
Pool& pool() {
  static Pool* p = new Pool;
  return *p;
}

}  // namespace

// Under AddressSanitizer every buffer comes from operator new, so that reads past a tensor's end
// are caught (memory the pool maps itself, or hands out again, is not watched).
#if defined(__SANITIZE_ADDRESS__)
constexpr bool kBypass = true;
#else
constexpr bool kBypass = false;
#endif

void* pool_acquire(std::size_t bytes, PoolPages pages) {
  if (kBypass || bytes < kPoolMinBytes) return ::operator new(bytes, std::align_val_t(kAlign));
  return pool().acquire(bytes, pages == PoolPages::Huge);
}

void pool_release(void* p, std::size_t bytes) noexcept {
  if (!p) return;
  if (kBypass || bytes < kPoolMinBytes) {
    ::operator delete(p, std::align_val_t(kAlign));
    return;
  }
  pool().release(p);
}

void pool_trim() noexcept { pool().trim(); }

PoolCounters pool_counters() noexcept { return pool().counters(); }

}  // namespace hdc::model
