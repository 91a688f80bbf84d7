// Storage for the runner's feature maps and kernel temporaries: one process-wide
// hdc::BufferPool (core/buffer_pool.h). A forward pass allocates several GB of short-lived maps
// but holds ~100 MB at once at 240x320; without reuse the page faults took ~20 % of its time.
// Bounds: what the pool holds (in use + idle) never exceeds the most it ever had in use at
// once, at most 32 MB of it idle, so peak memory is that of a run without reuse; blocks of
// >= 2 MB go on transparent huge pages (maps and temporaries are written in full).
#pragma once

#include <cstddef>
#include <new>

#include "core/buffer_pool.h"

namespace hdc::model {

// The runner's pool (blocks below 64 KB come from operator new, not pooled).
BufferPool& buffer_pool();

// What the runner's storage calls: a buffer from the current pass's arena where a planned pass
// runs on this thread (engine/pass_memory.h), from buffer_pool() otherwise.
void* acquire_buffer(std::size_t bytes);
void release_buffer(void* p, std::size_t bytes) noexcept;

// std::allocator replacement for std::vector: pooled storage, and value-initialisation without
// arguments (vector(n), resize(n)) leaves floats uninitialised, as the maps are written before
// they are read; vector(n, 0.0f) still fills.
template <class T>
struct PoolAllocator {
  using value_type = T;
  PoolAllocator() noexcept = default;
  template <class U>
  PoolAllocator(const PoolAllocator<U>&) noexcept {}
  T* allocate(std::size_t n) { return static_cast<T*>(acquire_buffer(n * sizeof(T))); }
  void deallocate(T* p, std::size_t n) noexcept { release_buffer(p, n * sizeof(T)); }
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
