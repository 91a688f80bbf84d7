// core::HomeThread: work handed over from any thread runs on one thread, one piece at a time.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <future>
#include <mutex>
#include <set>
#include <stdexcept>
#include <thread>
#include <vector>

#include "core/home_thread.h"

namespace {

TEST(HomeThread, WorkFromManyThreadsRunsOnOneThreadOneAtATime) {
  hdc::core::HomeThread home;
  std::mutex ids_mutex;
  std::set<std::thread::id> ids;
  std::atomic<int> running{0}, most{0}, total{0};
  std::vector<std::thread> callers;
  for (int c = 0; c < 4; ++c)
    callers.emplace_back([&, c] {
      for (int i = 0; i < 50; ++i) {
        const int got = home.run([&] {
          const int now = ++running;
          most = std::max(most.load(), now);
          {
            std::lock_guard<std::mutex> lock(ids_mutex);
            ids.insert(std::this_thread::get_id());
          }
          ++total;
          --running;
          return c * 1000 + i;
        });
        EXPECT_EQ(got, c * 1000 + i);
      }
    });
  for (auto& t : callers) t.join();
  EXPECT_EQ(total.load(), 200);
  EXPECT_EQ(most.load(), 1);
  ASSERT_EQ(ids.size(), 1u);
  EXPECT_NE(*ids.begin(), std::this_thread::get_id());
}

TEST(HomeThread, ExceptionsReachTheCallerAndTheThreadGoesOn) {
  hdc::core::HomeThread home;
  EXPECT_THROW(home.run([]() -> int { throw std::runtime_error("bad frame"); }),
               std::runtime_error);
  EXPECT_EQ(home.run([] { return 7; }), 7);
  // Work handed over from the home thread itself runs at once (no deadlock).
  EXPECT_EQ(home.run([&] { return home.run([] { return 8; }); }), 8);
}

TEST(HomeThread, PostedWorkRunsLaterInOrderWithoutBlockingTheCaller) {
  hdc::core::HomeThread home;
  std::promise<void> gate;
  std::shared_future<void> open = gate.get_future().share();
  std::vector<int> order;  // written on the home thread only
  // The first piece waits for the caller: post() returned before it ran.
  std::future<int> first = home.post([&] {
    open.wait();
    order.push_back(1);
    return 1;
  });
  std::future<void> failing = home.post([&] {
    order.push_back(2);
    throw std::runtime_error("preparation failed");
  });
  EXPECT_EQ(first.wait_for(std::chrono::milliseconds(0)), std::future_status::timeout);
  gate.set_value();
  // run() after post() runs after the posted work.
  EXPECT_EQ(home.run([&] {
    order.push_back(3);
    return 3;
  }),
            3);
  EXPECT_EQ(first.get(), 1);
  EXPECT_THROW(failing.get(), std::runtime_error);
  EXPECT_EQ(order, (std::vector<int>{1, 2, 3}));
}

}  // namespace
