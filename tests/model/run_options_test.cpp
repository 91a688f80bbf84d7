// Model's run options are checked before anything runs: a thread count out
// of range, an input below the network's minimum size and an input whose planned memory exceeds
// the limit are one-line ModelErrors, not thousands of threads, a layer's internal message or
// std::bad_alloc.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "model/model.h"
#include "model_test_support.h"
#include "support/test_support.h"

namespace hdc::model {
namespace {

using model_tests::golden;

// The ModelError's message, or "" when none is thrown.
template <class F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const ModelError& e) {
    return e.what();
  }
  return "";
}

Tensor image(std::int64_t c, std::int64_t h, std::int64_t w, float v) {
  Tensor t({1, c, h, w});
  for (std::int64_t i = 0; i < t.size(); ++i)
    t[i] = v + 0.1f * static_cast<float>((i * 7919) % 11) / 11.0f;
  return t;
}

TEST(RunOptions, ThreadCountOutsideOneTo1024IsRefusedWithTheRange) {
  RunOptions o;
  EXPECT_EQ(o.invalid_reason(), "");
  for (int ok : {0, 1, 2, 1024}) {
    o.threads = ok;
    EXPECT_EQ(o.invalid_reason(), "") << ok;
  }
  for (int bad : {-1, 1025, 10000}) {
    o.threads = bad;
    EXPECT_NE(o.invalid_reason().find("1 to 1024"), std::string::npos) << o.invalid_reason();
  }
  o = {};
  o.memory_limit = -5;
  EXPECT_NE(o.invalid_reason().find("memory_limit -5"), std::string::npos) << o.invalid_reason();
  Model m = Model::load(golden("hdcnet-smfm0-btmfm0-240x320.h5"));
  const std::string e = error_of([&] { m.set_threads(10000); });
  EXPECT_NE(e.find("threads 10000"), std::string::npos) << e;
  EXPECT_NE(e.find("1 to 1024"), std::string::npos) << e;
  EXPECT_EQ(m.run_options().threads, 0);  // unchanged by the refused value
  m.set_threads(1024);
  EXPECT_EQ(m.run_options().threads, 1024);
  EXPECT_NE(error_of([&] { m.set_memory_limit(-5); }).find("memory_limit -5 bytes is negative"),
            std::string::npos);
  EXPECT_EQ(m.run_options().memory_limit, 0);
}

TEST(RunOptions, InputBelowTheMinimumSizeNamesTheMinimum) {
  Model m = Model::load(golden("hdcnet-smfm0-btmfm0-240x320.h5"));
  m.set_threads(1);
  EXPECT_EQ(m.min_input_size(), 49);
  for (const auto& [h, w] : {std::pair<std::int64_t, std::int64_t>{48, 64}, {64, 48}, {3, 3}}) {
    const std::string e = error_of([&] {
      m.forward(image(3, h, w, 0.5f), image(1, h, w, 1.0f).reshaped({h, w}));
    });
    EXPECT_NE(e.find("tdcnet's minimum of 49x49"), std::string::npos) << h << "x" << w << ": " << e;
    EXPECT_EQ(e.find("reflect_pad"), std::string::npos) << e;
  }
  // At the minimum it runs (the smallest map is then 4x4).
  const Tensor out = m.forward(image(3, 49, 49, 0.5f), image(1, 49, 49, 1.0f).reshaped({49, 49}));
  ASSERT_EQ(out.shape(), (std::vector<std::int64_t>{1, 49, 49}));
  for (std::int64_t i = 0; i < out.size(); ++i) ASSERT_TRUE(std::isfinite(out[i]));

  // DFNet pads every input to a multiple of 16: any size runs.
  Model d = Model::load(golden("dfnet-240x320.h5"));
  d.set_threads(1);
  EXPECT_EQ(d.min_input_size(), 1);
  const Tensor small = d.forward(image(3, 5, 7, 0.5f), image(1, 5, 7, 1.0f).reshaped({5, 7}));
  EXPECT_EQ(small.shape(), (std::vector<std::int64_t>{1, 5, 7}));
}

TEST(RunOptions, PlannedMemoryAboveTheLimitIsAClearErrorNotBadAlloc) {
  Model m = Model::load(golden("hdcnet-smfm0-btmfm0-240x320.h5"));
  m.set_threads(1);
  m.set_memory_planning(true);  // the limit applies to planned passes (off under ASan by default)
  m.set_memory_limit(1 << 20);
  const Tensor rgb = image(3, 96, 128, 0.5f), depth = image(1, 96, 128, 1.0f).reshaped({96, 128});
  const std::string e = error_of([&] { m.forward(rgb, depth); });
  EXPECT_NE(e.find("input 128x96: a forward pass needs more than"), std::string::npos) << e;
  EXPECT_NE(e.find("above the limit of 1.05 MB"), std::string::npos) << e;
  // A refused size is not left half-planned: with room it runs, and again from its plan.
  m.set_memory_limit(0);
  const Tensor first = m.forward(rgb, depth);
  const Tensor second = m.forward(rgb, depth);
  ASSERT_EQ(first.shape(), second.shape());
  for (std::int64_t i = 0; i < first.size(); ++i) ASSERT_EQ(first[i], second[i]);
  EXPECT_GT(m.memory_stats().plans, 0u);
}

}  // namespace
}  // namespace hdc::model
