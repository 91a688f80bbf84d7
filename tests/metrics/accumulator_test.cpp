// Dataset aggregation: mean of per-frame values, pooled values, the empty-mask rule both ways,
// and merging.
#include "metrics/accumulator.h"

#include "metrics/error.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

namespace hdc::metrics {
namespace {

PixelSums sums(std::uint64_t n, double sq, double abs, double rel, std::uint64_t w0,
               std::uint64_t w1, std::uint64_t w2) {
  PixelSums s;
  s.pixels = n;
  s.sum_squared_error = sq;
  s.sum_absolute_error = abs;
  s.sum_relative_error = rel;
  s.within_threshold = {w0, w1, w2};
  return s;
}

FrameScore frame(const PixelSums& object, std::size_t bins) {
  FrameScore f;
  f.object = object;
  f.whole = object;
  f.bins.resize(bins);
  if (bins > 0) f.bins[0] = object;
  return f;
}

TEST(Accumulator, DatasetValueIsTheMeanOfPerFrameValues) {
  const Protocol p = make_protocol("transcg");
  DatasetAccumulator acc(p);
  // Frame A: 1 pixel, e = 0.2 -> RMSE 0.2. Frame B: 3 pixels, e^2 sum 0.03 -> RMSE 0.1.
  // Mean RMSE = 0.15 (not the pooled sqrt(0.07 / 4) = 0.1323).
  acc.add(frame(sums(1, 0.04, 0.2, 0.2, 0, 0, 1), 6));
  acc.add(frame(sums(3, 0.03, 0.3, 0.3, 3, 3, 3), 6));
  const DatasetSummary s = acc.summary();
  EXPECT_EQ(s.frames, 2u);
  EXPECT_EQ(s.empty_mask, 0u);
  EXPECT_DOUBLE_EQ(s.metrics->rmse, 0.15);
  EXPECT_DOUBLE_EQ(s.metrics->mae, (0.2 + 0.1) / 2);
  EXPECT_DOUBLE_EQ(s.metrics->d105, (0.0 + 100.0) / 2);
  EXPECT_DOUBLE_EQ(s.metrics->d125, 100.0);
  EXPECT_DOUBLE_EQ(s.pooled->rmse, std::sqrt(0.07 / 4));
  EXPECT_DOUBLE_EQ(s.pooled->d105, 75.0);
  EXPECT_EQ(s.pixels, 4u);
  EXPECT_EQ(s.depth_bins[0].pixels, 4u);
  EXPECT_FALSE(s.depth_bins[1].metrics.has_value());
}

TEST(Accumulator, EmptyMaskFramesAreExcludedAndCounted) {
  Protocol p = make_protocol("transcg");
  DatasetAccumulator acc(p);
  // Frame A: MAE 0.1, d105 0%; frame B: empty object set.
  acc.add(frame(sums(2, 0.02, 0.2, 0.2, 0, 2, 2), 6));
  acc.add(frame(PixelSums{}, 6));
  const DatasetSummary s = acc.summary();
  EXPECT_EQ(s.frames, 1u);
  EXPECT_EQ(s.empty_mask, 1u);
  EXPECT_DOUBLE_EQ(s.metrics->mae, 0.1);
  EXPECT_DOUBLE_EQ(s.metrics->d105, 0.0);
}

TEST(Accumulator, CompatCountsEmptyFramesAsPerfect) {
  // The official code: the empty frame counts with error 0 and thresholds 100%.
  // MAE = (0.1 + 0) / 2 = 0.05; d105 = (0 + 100) / 2 = 50; d110 = (100 + 100) / 2 = 100.
  Protocol p = make_protocol("transcg");
  p.empty_mask = EmptyMaskRule::kZeroErrorFullDelta;
  DatasetAccumulator acc(p);
  acc.add(frame(sums(2, 0.02, 0.2, 0.2, 0, 2, 2), 6));
  acc.add(frame(PixelSums{}, 6));
  const DatasetSummary s = acc.summary();
  EXPECT_EQ(s.frames, 2u);
  EXPECT_EQ(s.empty_mask, 1u);
  EXPECT_DOUBLE_EQ(s.metrics->mae, 0.05);
  EXPECT_DOUBLE_EQ(s.metrics->rmse, 0.05);
  EXPECT_DOUBLE_EQ(s.metrics->d105, 50.0);
  EXPECT_DOUBLE_EQ(s.metrics->d110, 100.0);
}

TEST(Accumulator, EpsilonDenominatorsCountEmptyFramesAsZero) {
  // TDCNet's utils/metrics.py: sum / (0 + 1e-8) = 0 for every metric, deltas included.
  // MAE = (0.1 + 0) / 2; d110 = (100 + 0) / 2.
  Protocol p = make_protocol("tdcnet-code");
  EXPECT_EQ(p.empty_mask, EmptyMaskRule::kZeroErrorZeroDelta);
  DatasetAccumulator acc(p);
  acc.add(frame(sums(2, 0.02, 0.2, 0.2, 0, 2, 2), 8));
  acc.add(frame(PixelSums{}, 8));
  const DatasetSummary s = acc.summary();
  EXPECT_EQ(s.frames, 2u);
  EXPECT_EQ(s.empty_mask, 1u);
  EXPECT_DOUBLE_EQ(s.metrics->mae, 0.05);
  EXPECT_DOUBLE_EQ(s.metrics->d105, 0.0);
  EXPECT_DOUBLE_EQ(s.metrics->d110, 50.0);
}

TEST(Accumulator, NanRuleReportsNullAndKeepsTheCount) {
  // TransCG's utils/metrics.py: 0/0 = NaN and the dataset mean with it; we report null.
  Protocol p = make_protocol("transcg-code");
  DatasetAccumulator acc(p), other(p);
  acc.add(frame(sums(2, 0.02, 0.2, 0.2, 0, 2, 2), 8));
  EXPECT_TRUE(acc.summary().metrics.has_value());
  other.add(frame(PixelSums{}, 8));
  acc.merge(other);
  const DatasetSummary s = acc.summary();
  EXPECT_FALSE(s.metrics.has_value());
  EXPECT_EQ(s.frames, 2u);
  EXPECT_EQ(s.empty_mask, 1u);
  EXPECT_TRUE(s.pooled.has_value());  // pixel-pooled values stay defined
  EXPECT_THROW(acc.merge(DatasetAccumulator(make_protocol("transcg"))), MetricsError);
}

TEST(Accumulator, NoFrameGivesNullNotNaN) {
  DatasetAccumulator acc(make_protocol("cleargrasp"));
  acc.add(frame(PixelSums{}, 8));
  const DatasetSummary s = acc.summary();
  EXPECT_FALSE(s.metrics.has_value());
  EXPECT_FALSE(s.pooled.has_value());
  EXPECT_EQ(s.empty_mask, 1u);
}

double rel_diff(double a, double b) { return std::fabs(a - b) / std::max(1e-300, std::fabs(b)); }

void expect_same(const DatasetSummary& a, const DatasetSummary& b, double tol) {
  ASSERT_EQ(a.frames, b.frames);
  ASSERT_EQ(a.pixels, b.pixels);
  for (const auto& [x, y] : {std::pair{a.metrics, b.metrics}, std::pair{a.pooled, b.pooled},
                             std::pair{a.whole_image, b.whole_image}}) {
    ASSERT_TRUE(x && y);
    EXPECT_LE(rel_diff(x->rmse, y->rmse), tol);
    EXPECT_LE(rel_diff(x->rel, y->rel), tol);
    EXPECT_LE(rel_diff(x->mae, y->mae), tol);
    EXPECT_LE(rel_diff(x->d105, y->d105), tol);
    EXPECT_LE(rel_diff(x->d110, y->d110), tol);
    EXPECT_LE(rel_diff(x->d125, y->d125), tol);
  }
}

TEST(Accumulator, MergedHalvesEqualTheWholeInAnyOrder) {
  const Protocol p = make_protocol("transcg");
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<FrameScore> frames;
  for (int i = 0; i < 5000; ++i) {
    // Widely varying magnitudes make a plain running sum order-dependent.
    const std::uint64_t n = 1 + static_cast<std::uint64_t>(u(rng) * 70000);
    const double scale = std::pow(10.0, -6.0 + 8.0 * u(rng));
    frames.push_back(
        frame(sums(n, scale * u(rng) * n, scale * u(rng) * n, u(rng) * n, n / 3, n / 2, n - 1), 6));
  }
  DatasetAccumulator whole(p);
  for (const auto& f : frames) whole.add(f);

  DatasetAccumulator first(p), second(p);
  for (std::size_t i = 0; i < frames.size(); ++i) (i < 2345 ? first : second).add(frames[i]);
  DatasetAccumulator merged = second;  // merge in the "wrong" order on purpose
  merged.merge(first);
  expect_same(merged.summary(), whole.summary(), 1e-12);

  std::vector<FrameScore> shuffled = frames;
  std::shuffle(shuffled.begin(), shuffled.end(), rng);
  DatasetAccumulator reordered(p);
  for (const auto& f : shuffled) reordered.add(f);
  expect_same(reordered.summary(), whole.summary(), 1e-12);

  // Many small shards merged pairwise.
  std::vector<DatasetAccumulator> shards(17, DatasetAccumulator(p));
  for (std::size_t i = 0; i < shuffled.size(); ++i) shards[i % 17].add(shuffled[i]);
  DatasetAccumulator tree(p);
  for (const auto& s : shards) tree.merge(s);
  expect_same(tree.summary(), whole.summary(), 1e-12);
}

TEST(Accumulator, MergingDifferentProtocolsIsAnError) {
  DatasetAccumulator a(make_protocol("transcg"));
  DatasetAccumulator b(make_protocol("cleargrasp"));
  EXPECT_THROW(a.merge(b), MetricsError);
}

}  // namespace
}  // namespace hdc::metrics
