#include "core/buffer_pool.h"

#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <new>
#include <vector>

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace hdc {
namespace {

constexpr std::size_t kAlign = 64;
constexpr std::size_t kHuge = 2u << 20;

#if defined(__SANITIZE_ADDRESS__)
constexpr bool kBypass = true;
#else
constexpr bool kBypass = false;
#endif

}  // namespace

BufferPool::BufferPool(const Options& options) : options_(options) {}

BufferPool::~BufferPool() { trim(); }

BufferPool::Block BufferPool::system_alloc(std::size_t size) const {
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  if (options_.huge_pages && size >= kHuge) {
    void* raw =
        mmap(nullptr, size + kHuge, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    if (raw == MAP_FAILED) return {};
    const auto base = reinterpret_cast<std::uintptr_t>(raw);
    const std::uintptr_t start = (base + kHuge - 1) / kHuge * kHuge;
    if (start > base) munmap(raw, start - base);
    const std::uintptr_t end = start + size, mapped_end = base + size + kHuge;
    if (mapped_end > end) munmap(reinterpret_cast<void*>(end), mapped_end - end);
    madvise(reinterpret_cast<void*>(start), size, MADV_HUGEPAGE);  // a hint: failure is harmless
    return {reinterpret_cast<void*>(start), size, true};
  }
#endif
  return {std::aligned_alloc(kAlign, size), size, false};
}

void BufferPool::system_free(const Block& b) {
#if defined(__linux__)
  if (b.mapped) {
    munmap(b.p, b.size);
    return;
  }
#endif
  std::free(b.p);
}

void* BufferPool::acquire(std::size_t bytes) {
  if (kBypass || bytes < options_.min_pooled_bytes)
    return ::operator new(std::max<std::size_t>(bytes, 1), std::align_val_t(kAlign));
  // Exact sizes (in 64-byte units) only: the same sizes come back frame after frame and pass
  // after pass, and a larger block would hold memory the request does not use.
  const std::size_t size = (std::max<std::size_t>(bytes, 1) + kAlign - 1) / kAlign * kAlign;
  std::vector<Block> to_free;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (auto it = idle_.find(size); it != idle_.end()) {
      const Block b = *it->second;
      order_.erase(it->second);
      idle_.erase(it);
      idle_bytes_ -= b.size;
      live_.emplace(b.p, b);
      live_bytes_ += b.size;
      ++reuses_;
      return b.p;
    }
    if (options_.bound_by_high_water)
      while (!order_.empty() && live_bytes_ + idle_bytes_ + size > high_water_)
        to_free.push_back(evict_oldest());
  }
  for (const Block& b : to_free) system_free(b);
  Block b = system_alloc(size);
  if (!b.p) {
    trim();  // idle blocks of other sizes may be what stands in the way
    b = system_alloc(size);
    if (!b.p) throw std::bad_alloc();
  }
  std::lock_guard<std::mutex> lock(mutex_);
  live_.emplace(b.p, b);
  live_bytes_ += b.size;
  high_water_ = std::max(high_water_, live_bytes_);
  ++system_allocs_;
  return b.p;
}

void BufferPool::release(void* p, std::size_t bytes) noexcept {
  if (!p) return;
  if (kBypass || bytes < options_.min_pooled_bytes) {
    ::operator delete(p, std::align_val_t(kAlign));
    return;
  }
  std::vector<Block> to_free;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    const auto live = live_.find(p);
    if (live == live_.end()) return;  // not from this pool: a caller's bug, nothing to free
    const Block b = live->second;
    live_.erase(live);
    live_bytes_ -= b.size;
    order_.push_back(b);
    idle_.emplace(b.size, std::prev(order_.end()));
    idle_bytes_ += b.size;
    while (idle_bytes_ > options_.max_idle_bytes) to_free.push_back(evict_oldest());
  }
  for (const Block& b : to_free) system_free(b);
}

void BufferPool::trim() noexcept {
  std::vector<Block> to_free;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    while (!order_.empty()) to_free.push_back(evict_oldest());
  }
  for (const Block& b : to_free) system_free(b);
}

BufferPool::Counters BufferPool::counters() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return {idle_bytes_, system_allocs_, reuses_};
}

BufferPool::Block BufferPool::evict_oldest() {
  const Block b = order_.front();
  for (auto [it, end] = idle_.equal_range(b.size); it != end; ++it)
    if (it->second == order_.begin()) {
      idle_.erase(it);
      break;
    }
  order_.pop_front();
  idle_bytes_ -= b.size;
  return b;
}

}  // namespace hdc
