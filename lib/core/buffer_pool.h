// Recycled memory for large, short-lived buffers (decoded frames, feature maps, kernel
// temporaries). Handing a multi-megabyte block back to the C library and asking the kernel for
// fresh zeroed pages the next time costs page faults, which measured more than the work done on
// such buffers (PNG unfiltering in lib/io; ~20 % of a forward pass in lib/model). A pool keeps
// released blocks idle and hands them out again to requests of the same size, within bounds
// that keep peak memory where it would be without reuse. Thread-safe; used by lib/io and
// lib/model, each with its own pool and bounds.
#pragma once

#include <cstddef>
#include <list>
#include <map>
#include <mutex>
#include <unordered_map>

namespace hdc {

class BufferPool {
 public:
  struct Options {
    std::size_t max_idle_bytes = 32u << 20;  // idle blocks beyond this go back, oldest first
    std::size_t min_pooled_bytes = 0;        // smaller requests: operator new, not pooled
    // What the pool holds (in use + idle) never exceeds the most it ever had in use at once:
    // idle blocks go back before a new block would pass that mark.
    bool bound_by_high_water = false;
    // Blocks of >= 2 MB are mapped on 2 MB boundaries and marked for transparent huge pages
    // (faulted in 2 MB at a time). Only for buffers that are written (nearly) in full: a
    // touched 2 MB piece is committed whole.
    bool huge_pages = false;
  };
  struct Counters {
    std::size_t idle_bytes = 0;     // held for reuse now
    std::size_t system_allocs = 0;  // blocks taken from the system so far
    std::size_t reuses = 0;         // requests served from idle blocks so far
  };

  explicit BufferPool(const Options& options);
  ~BufferPool();  // frees the idle blocks; blocks still in use must not outlive the pool
  BufferPool(const BufferPool&) = delete;
  BufferPool& operator=(const BufferPool&) = delete;

  // 64-byte aligned, uninitialised; never nullptr (throws std::bad_alloc). Under
  // AddressSanitizer every request goes to operator new, so that overflows and use after
  // release stay detectable.
  void* acquire(std::size_t bytes);
  // `bytes` as given to acquire.
  void release(void* p, std::size_t bytes) noexcept;
  void trim() noexcept;  // frees every idle block
  Counters counters() const;

 private:
  struct Block {
    void* p = nullptr;
    std::size_t size = 0;
    bool mapped = false;
  };
  Block system_alloc(std::size_t size) const;
  static void system_free(const Block& b);
  Block evict_oldest();  // caller holds mutex_, order_ not empty

  Options options_;
  mutable std::mutex mutex_;
  std::list<Block> order_;                                       // idle blocks, oldest first
  std::multimap<std::size_t, std::list<Block>::iterator> idle_;  // the same, by size
  std::unordered_map<void*, Block> live_;
  std::size_t live_bytes_ = 0, idle_bytes_ = 0, high_water_ = 0, system_allocs_ = 0, reuses_ = 0;
};

}  // namespace hdc
