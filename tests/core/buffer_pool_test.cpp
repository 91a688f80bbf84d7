// core/buffer_pool.h: same-size reuse, both bounds (idle bytes, high water mark), the
// operator-new path for small requests, huge-page blocks, trim.
#include "core/buffer_pool.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>

namespace hdc {
namespace {

constexpr std::size_t kMB = 1u << 20;

class BufferPoolTest : public ::testing::Test {
 protected:
  void SetUp() override {
#if defined(__SANITIZE_ADDRESS__)
    GTEST_SKIP() << "under AddressSanitizer every request goes to operator new";
#endif
  }
};

TEST_F(BufferPoolTest, ReleasedBlockServesTheNextRequestOfTheSameSize) {
  BufferPool pool({});
  void* a = pool.acquire(3 * kMB);
  EXPECT_EQ(reinterpret_cast<std::uintptr_t>(a) % 64, 0u);
  std::memset(a, 1, 3 * kMB);
  pool.release(a, 3 * kMB);
  EXPECT_EQ(pool.counters().idle_bytes, 3 * kMB);
  void* other = pool.acquire(2 * kMB);  // another size: a new block
  EXPECT_NE(other, a);
  void* again = pool.acquire(3 * kMB);
  EXPECT_EQ(again, a);
  EXPECT_EQ(pool.counters().reuses, 1u);
  EXPECT_EQ(pool.counters().system_allocs, 2u);
  pool.release(again, 3 * kMB);
  pool.release(other, 2 * kMB);
  pool.trim();
  EXPECT_EQ(pool.counters().idle_bytes, 0u);
}

TEST_F(BufferPoolTest, IdleBytesStayWithinTheirBoundOldestFreedFirst) {
  BufferPool pool({.max_idle_bytes = 5 * kMB});
  void* a = pool.acquire(3 * kMB);
  void* b = pool.acquire(3 * kMB);
  pool.release(a, 3 * kMB);
  pool.release(b, 3 * kMB);  // 6 MB idle > 5: a (the oldest) goes back
  EXPECT_EQ(pool.counters().idle_bytes, 3 * kMB);
  EXPECT_EQ(pool.acquire(3 * kMB), b);
  pool.release(b, 3 * kMB);
}

TEST_F(BufferPoolTest, HighWaterBoundFreesIdleBlocksBeforeGrowing) {
  BufferPool pool({.max_idle_bytes = 64 * kMB, .bound_by_high_water = true});
  void* a = pool.acquire(3 * kMB);  // high water 3 MB
  pool.release(a, 3 * kMB);
  // 3 MB idle + 5 MB new would hold 8 MB, more than ever in use: the idle block goes first.
  void* c = pool.acquire(5 * kMB);
  EXPECT_EQ(pool.counters().idle_bytes, 0u);
  pool.release(c, 5 * kMB);
  EXPECT_EQ(pool.counters().idle_bytes, 5 * kMB);
  // Without the bound the idle block stays.
  BufferPool unbounded({.max_idle_bytes = 64 * kMB});
  void* d = unbounded.acquire(3 * kMB);
  unbounded.release(d, 3 * kMB);
  void* e = unbounded.acquire(5 * kMB);
  EXPECT_EQ(unbounded.counters().idle_bytes, 3 * kMB);
  unbounded.release(e, 5 * kMB);
}

TEST_F(BufferPoolTest, SmallRequestsAreNotPooledButAligned) {
  BufferPool pool({.min_pooled_bytes = 64 * 1024});
  void* s = pool.acquire(100);
  EXPECT_EQ(reinterpret_cast<std::uintptr_t>(s) % 64, 0u);
  pool.release(s, 100);
  EXPECT_EQ(pool.counters().idle_bytes, 0u);
  EXPECT_EQ(pool.counters().system_allocs, 0u);
}

TEST_F(BufferPoolTest, HugePageBlocksStartOn2MBBoundariesAndAreReused) {
  BufferPool pool({.huge_pages = true});
  void* a = pool.acquire(5 * kMB + 123);
  EXPECT_EQ(reinterpret_cast<std::uintptr_t>(a) % (2 * kMB), 0u);
  std::memset(a, 7, 5 * kMB + 123);  // the whole block is writable
  pool.release(a, 5 * kMB + 123);
  EXPECT_EQ(pool.acquire(5 * kMB + 123), a);
  pool.release(a, 5 * kMB + 123);
}

}  // namespace
}  // namespace hdc
