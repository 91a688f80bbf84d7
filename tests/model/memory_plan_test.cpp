// The forward pass's memory plan: the planner's layout against brute-force live sets, one plan per
// input size, no allocation in a planned pass, and the same output with and without the arena.
#include <gtest/gtest.h>

#include <sys/resource.h>

#include <algorithm>
#include <atomic>
#include <cstdlib>
#include <cstring>
#include <new>
#include <random>
#include <thread>

#include "engine/pass_memory.h"
#include "model/buffer_pool.h"
#include "model/memory_plan.h"
#include "model/model.h"
#include "model/weights_file.h"
#include "model_test_support.h"
#include "support/test_support.h"

// Counts the large allocations made through operator new while counting is on (the buffers a
// planned pass must not make; small ones, such as shape vectors, come from the heap's free lists).
// Not under AddressSanitizer, whose own operator new must pair with its delete (and where every
// pooled buffer is an operator new anyway).
namespace {
std::atomic<bool> counting{false};
std::atomic<long> large_news{0};
constexpr std::size_t kLarge = 64u << 10;
[[maybe_unused]] void note(std::size_t n) {
  if (counting.load(std::memory_order_relaxed) && n >= kLarge) large_news.fetch_add(1);
}
}  // namespace

#if !defined(__SANITIZE_ADDRESS__)
void* operator new(std::size_t n) {
  note(n);
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void* operator new(std::size_t n, std::align_val_t a) {
  note(n);
  const std::size_t al = static_cast<std::size_t>(a);
  if (void* p = std::aligned_alloc(al, (std::max<std::size_t>(n, 1) + al - 1) / al * al)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
#endif

namespace hdc::model {
namespace {

// Random trace: requests of random sizes acquired and released in a random interleaving, a few
// never released (outputs).
AllocationTrace random_trace(unsigned seed, int requests) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<std::size_t> size(1, 5u << 20);
  AllocationTrace t;
  std::vector<std::size_t> held;
  for (int i = 0; i < requests; ++i) {
    held.push_back(t.add_acquire(size(rng)));
    while (!held.empty() && rng() % 3 == 0) {
      const std::size_t k = rng() % held.size();
      t.add_release(held[k]);
      held.erase(held.begin() + static_cast<std::ptrdiff_t>(k));
    }
  }
  for (std::size_t k = 0; k + 2 < held.size(); ++k) t.add_release(held[k]);
  return t;
}

std::size_t rounded(std::size_t b) { return (b + 63) / 64 * 64; }

TEST(MemoryPlan, NoTwoLiveBuffersOverlapAndPeakIsTheLargestLiveSet) {
  for (unsigned seed = 1; seed <= 20; ++seed) {
    const AllocationTrace trace = random_trace(seed, 200);
    const MemoryPlan plan = plan_memory(trace);
    // Brute force: replay the events with the planned offsets.
    std::vector<std::size_t> live;
    std::size_t bytes = 0, peak = 0;
    std::vector<bool> released(trace.sizes.size(), false);
    for (const auto& e : trace.events)
      if (!e.acquire) released[e.request] = true;
    for (const auto& e : trace.events) {
      const std::size_t r = e.request;
      if (!released[r]) {
        EXPECT_EQ(plan.offsets[r], MemoryPlan::kUnplanned)
            << "request " << r << " outlives the pass";
        continue;
      }
      if (!e.acquire) {
        live.erase(std::find(live.begin(), live.end(), r));
        bytes -= rounded(trace.sizes[r]);
        continue;
      }
      const std::size_t a = plan.offsets[r], size = rounded(trace.sizes[r]);
      ASSERT_NE(a, MemoryPlan::kUnplanned);
      EXPECT_EQ(a % 64, 0u);
      EXPECT_LE(a + size, plan.arena_bytes);
      for (std::size_t o : live) {
        const std::size_t b = plan.offsets[o], osize = rounded(trace.sizes[o]);
        EXPECT_TRUE(a + size <= b || b + osize <= a)
            << "seed " << seed << ": requests " << r << " and " << o << " overlap";
      }
      live.push_back(r);
      bytes += size;
      peak = std::max(peak, bytes);
    }
    EXPECT_EQ(plan.peak_live_bytes, peak) << "seed " << seed;
    EXPECT_GE(plan.arena_bytes, plan.peak_live_bytes);
  }
}

TEST(MemoryPlan, ChainOfLayersNeedsExactlyItsLargestLivePair) {
  // x0 -> x1 -> x2 -> x3: each layer reads one map and writes the next, then the input goes.
  AllocationTrace t;
  const std::size_t sizes[] = {4u << 20, 8u << 20, 2u << 20, 6u << 20};
  std::size_t prev = t.add_acquire(sizes[0]);
  for (int i = 1; i < 4; ++i) {
    const std::size_t next = t.add_acquire(sizes[i]);
    t.add_release(prev);
    prev = next;
  }
  t.add_release(prev);
  const MemoryPlan plan = plan_memory(t);
  EXPECT_EQ(plan.peak_live_bytes, (8u + 4u) << 20);
  EXPECT_EQ(plan.arena_bytes, plan.peak_live_bytes);
}

bool inside(const void* p, const std::vector<char>& arena) {
  return p >= static_cast<const void*>(arena.data()) &&
         p < static_cast<const void*>(arena.data() + arena.size());
}

TEST(PassMemory, ReplayFollowsThePlanAndLeavesItAtTheFirstDifference) {
  constexpr std::size_t mb = 1u << 20;
  PassMemory recording;
  {
    const PassMemoryScope scope(recording);
    void* a = acquire_buffer(mb);
    void* b = acquire_buffer(2 * mb);
    release_buffer(a, mb);
    void* c = acquire_buffer(mb);
    release_buffer(b, 2 * mb);
    release_buffer(c, mb);
  }
  const MemoryPlan plan = plan_memory(recording.take_trace());
  ASSERT_EQ(plan.trace.sizes.size(), 3u);
  std::vector<char> arena(plan.arena_bytes);

  PassMemory same(plan, arena.data());
  {
    const PassMemoryScope scope(same);
    void* a = acquire_buffer(mb);
    void* b = acquire_buffer(2 * mb);
    EXPECT_TRUE(inside(a, arena) && inside(b, arena));
    release_buffer(a, mb);
    void* c = acquire_buffer(mb);
    EXPECT_TRUE(inside(c, arena));
    release_buffer(b, 2 * mb);
    release_buffer(c, mb);
  }
  EXPECT_FALSE(same.diverged());
  EXPECT_EQ(same.from_arena(), 3u);
  EXPECT_EQ(same.arena_blocks_held(), 0u);

  // The second request has another size: from there on everything comes from the pool, so the
  // block still held from the arena (a) is never handed out twice.
  PassMemory other(plan, arena.data());
  {
    const PassMemoryScope scope(other);
    void* a = acquire_buffer(mb);
    void* b = acquire_buffer(3 * mb);
    void* c = acquire_buffer(mb);
    EXPECT_TRUE(inside(a, arena));
    EXPECT_FALSE(inside(b, arena));
    EXPECT_FALSE(inside(c, arena));
    release_buffer(c, mb);
    release_buffer(b, 3 * mb);
    EXPECT_EQ(other.arena_blocks_held(), 1u);
    release_buffer(a, mb);
  }
  EXPECT_TRUE(other.diverged());
  EXPECT_EQ(other.arena_blocks_held(), 0u);
}

using model_tests::golden;

bool bit_identical(const Tensor& a, const Tensor& b) {
  return a.shape() == b.shape() && std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0;
}

// A model on 2 threads (unless given), its memory planning on or off.
Model load_model(const std::filesystem::path& path, bool planning, int threads = 2) {
  Model m = Model::load(path);
  m.set_threads(threads);
  m.set_memory_planning(planning);
  return m;
}

long minor_faults() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_minflt;
}

TEST(MemoryPlan, PlannedPassAllocatesNothingAndMatchesTheUnplannedOutput) {
  for (const char* name : {"hdcnet-smfm1-btmfm1-240x320.h5", "dfnet-250x333.h5"}) {
    const std::filesystem::path path = golden(name);
    ASSERT_TRUE(std::filesystem::exists(path)) << path;
    const auto g = read_tensor_group(path, "/golden");
    Model plain = load_model(path, false);
    const Tensor want = plain.forward(g.at("rgb"), g.at("depth"));

    Model m = load_model(path, true);
    EXPECT_TRUE(bit_identical(m.forward(g.at("rgb"), g.at("depth")), want))
        << name << " (recording)";
    EXPECT_EQ(m.memory_stats().plans, 1u);
    EXPECT_TRUE(bit_identical(m.forward(g.at("rgb"), g.at("depth")), want))
        << name << " (first replay)";

    const std::size_t system_allocs = buffer_pool().counters().system_allocs;
    const long faults = minor_faults();
    large_news = 0;
    counting = true;
    const Tensor again = m.forward(g.at("rgb"), g.at("depth"));
    counting = false;
    [[maybe_unused]] const long faulted = minor_faults() - faults;
    EXPECT_TRUE(bit_identical(again, want)) << name;
#if !defined(__SANITIZE_ADDRESS__)  // there every pooled buffer (the output too) is an operator new
    EXPECT_EQ(large_news.load(), 0) << name << ": large operator new calls in a planned pass";
#endif
    EXPECT_EQ(buffer_pool().counters().system_allocs, system_allocs) << name;
    const MemoryPlanStats s = m.memory_stats();
    EXPECT_GT(s.last_from_arena, 10u) << name;
    EXPECT_LE(s.last_from_pool, 2u) << name << ": only the output leaves the arena";
    EXPECT_EQ(s.replans, 0u) << name;
    EXPECT_GE(s.arena_bytes, s.peak_live_bytes);
#if !defined(__SANITIZE_ADDRESS__)
    EXPECT_LT(faulted, 100) << name << ": page faults in a planned pass";
#endif
  }
}

TEST(MemoryPlan, PreparedSizeRunsItsFirstPassFromThePlanWithTheSameOutput) {
  const std::filesystem::path path = golden("dfnet-250x333.h5");
  const auto g = read_tensor_group(path, "/golden");
  const std::int64_t h = g.at("depth").shape()[g.at("depth").shape().size() - 2];
  const std::int64_t w = g.at("depth").shape().back();
  Model fresh = load_model(path, true);
  const Tensor want = fresh.forward(g.at("rgb"), g.at("depth"));

  Model m = load_model(path, true);
  m.prepare(h, w);
  EXPECT_EQ(m.memory_stats().plans, 1u);
  const std::size_t system_allocs = buffer_pool().counters().system_allocs;
  const Tensor got = m.forward(g.at("rgb"), g.at("depth"));
  EXPECT_TRUE(bit_identical(got, want));
  const MemoryPlanStats s = m.memory_stats();
  EXPECT_GT(s.last_from_arena, 10u) << "the first real pass replays the prepared plan";
  EXPECT_EQ(s.replans, 0u);
  EXPECT_EQ(s.plans, 1u);
  // Its arena, the output and the copies of the two inputs; nothing more from the system.
  EXPECT_LE(buffer_pool().counters().system_allocs, system_allocs + 4);

  try {
    m.prepare(0, w);
    ADD_FAILURE() << "prepare(0, w) did not throw";
  } catch (const ModelError& e) {
    EXPECT_NE(std::string(e.what()).find("not a size"), std::string::npos) << e.what();
  }
}

TEST(MemoryPlan, TwoInputSizesKeepTwoPlansAndConcurrentCallersGetArenasOfTheirOwn) {
  const auto a = read_tensor_group(golden("hdcnet-smfm0-btmfm0-240x320.h5"), "/golden");
  const auto b = read_tensor_group(golden("hdcnet-smfm0-btmfm0-250x333.h5"), "/golden");
  Model m = load_model(golden("hdcnet-smfm0-btmfm0-240x320.h5"), true, 1);
  const Tensor pa = m.forward(a.at("rgb"), a.at("depth"));
  const Tensor pb = m.forward(b.at("rgb"), b.at("depth"));
  EXPECT_EQ(m.memory_stats().plans, 2u);
  for (int i = 0; i < 2; ++i) {
    EXPECT_TRUE(bit_identical(m.forward(a.at("rgb"), a.at("depth")), pa));
    EXPECT_TRUE(bit_identical(m.forward(b.at("rgb"), b.at("depth")), pb));
  }
  EXPECT_EQ(m.memory_stats().plans, 2u);
  EXPECT_EQ(m.memory_stats().replans, 0u);

  std::vector<Tensor> results(3);
  std::vector<std::thread> threads;
  for (std::size_t i = 0; i < results.size(); ++i)
    threads.emplace_back([&, i] { results[i] = m.forward(a.at("rgb"), a.at("depth")); });
  for (std::thread& t : threads) t.join();
  for (const Tensor& r : results) EXPECT_TRUE(bit_identical(r, pa));
  EXPECT_EQ(m.memory_stats().replans, 0u);
}

}  // namespace
}  // namespace hdc::model
