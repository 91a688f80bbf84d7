// core::for_each_frame: every index once; the lowest failing index's error, deterministically.
#include "core/for_each_frame.h"

#include <gtest/gtest.h>

#include <atomic>
#include <stdexcept>
#include <string>
#include <vector>

namespace {

TEST(ForEachFrame, RunsEveryIndexOnce) {
  for (int threads : {0, 1, 3}) {
    std::vector<std::atomic<int>> seen(1000);
    hdc::core::for_each_frame(seen.size(), threads, [&](std::size_t i) { ++seen[i]; });
    for (std::size_t i = 0; i < seen.size(); ++i) ASSERT_EQ(seen[i].load(), 1) << i;
  }
  hdc::core::for_each_frame(0, 0, [](std::size_t) { FAIL(); });
}

TEST(ForEachFrame, RethrowsTheLowestFailingIndex) {
  for (int repeat = 0; repeat < 20; ++repeat) {
    std::vector<std::atomic<int>> seen(500);
    try {
      hdc::core::for_each_frame(seen.size(), 0, [&](std::size_t i) {
        ++seen[i];
        if (i % 97 == 13) throw std::runtime_error("frame " + std::to_string(i));
      });
      FAIL() << "no error";
    } catch (const std::runtime_error& e) {
      EXPECT_STREQ(e.what(), "frame 13");
    }
    // Every index below the first failure ran.
    for (std::size_t i = 0; i < 13; ++i) EXPECT_EQ(seen[i].load(), 1) << i;
  }
}

}  // namespace
