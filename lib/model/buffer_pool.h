// Storage for feature maps: large float buffers are handed back to a process-wide pool when a
// tensor dies and handed out again to the next tensor of a similar size, instead of going back
// to the system and being faulted in (and zeroed by the kernel) page by page the next time.
// A forward pass allocates several GB of short-lived maps but holds ~100 MB at once at 240x320;
// without reuse the page faults took ~20 % of its time. What the pool holds (in use + idle) never
// exceeds the most it ever had in use at once, and at most 32 MB of it is idle: idle buffers go
// back to the system before a new one would pass either mark.
#pragma once

#include <cstddef>
#include <new>

namespace hdc::model {

// Buffers below this size come from operator new directly (glibc serves them from its heap
// without page faults).
inline constexpr std::size_t kPoolMinBytes = 64 * 1024;

// Huge: buffers of >= 2 MB newly taken from the system are marked for transparent huge pages
// (faulted in 2 MB at a time; with feature maps and kernel temporaries so marked, a forward pass
// takes ~45 % fewer page faults). Meant for buffers written (nearly) in full, as both are: any
// touched 2 MB piece is committed whole. Small: plain 4 KB pages, for sparsely used buffers.
enum class PoolPages { Huge, Small };

// 64-byte aligned, uninitialised; never nullptr (throws std::bad_alloc).
void* pool_acquire(std::size_t bytes, PoolPages pages = PoolPages::Huge);
void pool_release(void* p, std::size_t bytes) noexcept;
// Frees every idle buffer.
void pool_trim() noexcept;

struct PoolCounters {
  std::size_t idle_bytes = 0;     // held for reuse now
  std::size_t system_allocs = 0;  // buffers taken from the system since start
  std::size_t reuses = 0;         // requests served from idle buffers since start
};
PoolCounters pool_counters() noexcept;

// std::allocator replacement for std::vector: pooled storage, and value-initialisation without
// arguments (vector(n), resize(n)) leaves floats uninitialised, as the maps are written before
// they are read; vector(n, 0.0f) still fills.
template <class T>
struct PoolAllocator {
  using value_type = T;
  PoolAllocator() noexcept = default;
  template <class U>
  PoolAllocator(const PoolAllocator<U>&) noexcept {}
  T* allocate(std::size_t n) { return static_cast<T*>(pool_acquire(n * sizeof(T))); }
  void deallocate(T* p, std::size_t n) noexcept { pool_release(p, n * sizeof(T)); }
  template <class U, class... Args>
  void construct(U* p, Args&&... args) {
    if constexpr (sizeof...(Args) == 0)
      ::new (static_cast<void*>(p)) U;
    else
      ::new (static_cast<void*>(p)) U(static_cast<Args&&>(args)...);
  }
  template <class U>
  bool operator==(const PoolAllocator<U>&) const noexcept {
    return true;
  }
};

}  // namespace hdc::model
