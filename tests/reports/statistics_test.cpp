// Bootstrap intervals: reproducible for a seed, and covering the true mean in about 95% of
// repetitions on a synthetic population with a known mean; paired differences and breakdowns
// checked against hand-computed values of the fixed evaluation folder.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>

#include "reports/error.h"
#include "reports/eval_run.h"
#include "reports/statistics.h"
#include "support/test_support.h"

using namespace hdc::reports;

namespace {

EvalRun one_run_a() { return load_eval_run(hdc::test::source_dir() / "tests/reports/data/eval_a"); }

}  // namespace

TEST(ReportsStatistics, BootstrapIsDeterministicForASeed) {
  std::vector<double> values;
  std::mt19937_64 rng(7);
  std::normal_distribution<double> normal(0.02, 0.005);
  for (int i = 0; i < 80; ++i) values.push_back(normal(rng));
  BootstrapOptions options;
  const Interval a = bootstrap_mean_ci(values, options);
  const Interval b = bootstrap_mean_ci(values, options);
  EXPECT_EQ(a.lo, b.lo);
  EXPECT_EQ(a.hi, b.hi);
  options.seed += 1;
  const Interval c = bootstrap_mean_ci(values, options);
  EXPECT_NE(a.lo, c.lo);
  double mean = 0;
  for (double v : values) mean += v;
  mean /= values.size();
  EXPECT_NEAR(a.estimate, mean, 1e-15);
  EXPECT_LT(a.lo, mean);
  EXPECT_GT(a.hi, mean);
  // Width close to 2 * 1.96 * s / sqrt(n) for a normal sample.
  double var = 0;
  for (double v : values) var += (v - mean) * (v - mean);
  const double se = std::sqrt(var / (values.size() - 1) / values.size());
  EXPECT_NEAR(a.hi - a.lo, 2 * 1.96 * se, 0.15 * 2 * 1.96 * se);
}

TEST(ReportsStatistics, BootstrapCoversTheTrueMeanAtTheNominalRate) {
  // Exponential population (skewed, like per-frame RMSEs), true mean 0.02.
  const double true_mean = 0.02;
  std::mt19937_64 rng(12345);
  std::exponential_distribution<double> population(1.0 / true_mean);
  const int repetitions = 200;
  int covered = 0;
  BootstrapOptions options;
  options.resamples = 1000;
  for (int rep = 0; rep < repetitions; ++rep) {
    std::vector<double> sample(150);
    for (double& v : sample) v = population(rng);
    options.seed = 1000 + rep;
    const Interval ci = bootstrap_mean_ci(sample, options);
    covered += ci.lo <= true_mean && true_mean <= ci.hi;
  }
  // Binomial(200, 0.95): sd 3.1 repetitions; allow 3 sd, with a little extra below for the
  // percentile bootstrap's known slight under-coverage on skewed data.
  EXPECT_GE(covered, 179) << covered << " of " << repetitions;
  EXPECT_LE(covered, 199) << covered << " of " << repetitions;
}

TEST(ReportsStatistics, BootstrapRejectsBadInput) {
  const std::vector<double> empty;
  EXPECT_THROW(bootstrap_mean_ci(empty, {}), ReportsError);
  const std::vector<double> nan = {1.0, NAN};
  EXPECT_THROW(bootstrap_mean_ci(nan, {}), ReportsError);
  BootstrapOptions bad;
  bad.resamples = 1;
  const std::vector<double> ok = {1.0, 2.0};
  EXPECT_THROW(bootstrap_mean_ci(ok, bad), ReportsError);
}

TEST(ReportsStatistics, MethodIntervalsUseScoredFramesOnly) {
  const EvalRun run = one_run_a();
  const MethodIntervals mi = bootstrap_method(run, "HDCNet", {});
  EXPECT_EQ(mi.frames, 5u);  // 6 frames, one with an empty mask
  // The per-frame values are base * {0.8, 0.9, 1.0, 1.1, 1.2}: mean = base = summary.json value.
  EXPECT_NEAR(mi.metrics[0].estimate, run.find_method("HDCNet")->metrics[0], 1e-12);
  EXPECT_NEAR(mi.metrics[0].estimate, 0.0121, 1e-12);
  EXPECT_GE(mi.metrics[0].lo, 0.0121 * 0.8);
  EXPECT_LE(mi.metrics[0].hi, 0.0121 * 1.2);
  EXPECT_THROW(bootstrap_method(run, "Nope", {}), ReportsError);
}

TEST(ReportsStatistics, PairedDifferenceOnCommonFrames) {
  const EvalRun run = one_run_a();
  const PairedDifference d = paired_difference(run, "DFNet", "HDCNet", {});
  EXPECT_EQ(d.frames, 5u);
  // Frame-wise difference is (0.0182 - 0.0121) * factor, mean 0.0061, always positive.
  EXPECT_NEAR(d.difference[0].estimate, 0.0061, 1e-12);
  EXPECT_GT(d.difference[0].lo, 0.0);
  EXPECT_NEAR(d.difference[3].estimate, 83.76 - 92.704, 1e-9);
  EXPECT_LT(d.difference[3].hi, 0.0);
  const PairedDifference self = paired_difference(run, "HDCNet", "HDCNet", {});
  EXPECT_EQ(self.difference[0].lo, 0.0);
  EXPECT_EQ(self.difference[0].hi, 0.0);
}

TEST(ReportsStatistics, BreakdownsByCameraAndSceneType) {
  const EvalRun run = one_run_a();
  const auto by_camera = breakdown(run, GroupBy::Camera);
  // HDCNet scored frames in order get factors .8, .9, 1.0, 1.1, 1.2 (the empty-mask frame none):
  // d435: scene1/0 (.8), scene7/2 (1.0), scene9/4 (1.1); l515: scene1/0 (.9), scene9/4 (1.2).
  bool seen_d435 = false, seen_l515 = false;
  for (const auto& g : by_camera) {
    if (g.method != "HDCNet") continue;
    if (g.group == "d435") {
      seen_d435 = true;
      EXPECT_EQ(g.frames, 3u);
      EXPECT_NEAR(g.values[0], 0.0121 * (0.8 + 1.0 + 1.1) / 3, 1e-12);
    } else if (g.group == "l515") {
      seen_l515 = true;
      EXPECT_EQ(g.frames, 2u);
      EXPECT_NEAR(g.values[0], 0.0121 * (0.9 + 1.2) / 2, 1e-12);
    } else {
      ADD_FAILURE() << "unexpected group " << g.group;
    }
  }
  EXPECT_TRUE(seen_d435 && seen_l515);
  const auto by_scene = breakdown(run, GroupBy::SceneType);
  std::size_t frames = 0;
  for (const auto& g : by_scene)
    if (g.method == "TDCNet") frames += g.frames;
  EXPECT_EQ(frames, 5u);
  // cluttered: scene1/0/d435, scene1/0/l515, scene9/4/d435 -> factors .8, .9, 1.1
  for (const auto& g : by_scene)
    if (g.method == "TDCNet" && g.group == "cluttered") {
      EXPECT_NEAR(g.values[0], 0.0124 * (0.8 + 0.9 + 1.1) / 3, 1e-12);
    }
}

// By object (frames.csv `objects`, TransCG's model_list): a frame counts for each object it lists;
// frames listing none are in no group.
TEST(ReportsStatistics, BreakdownByObjectCountsAFrameForEachOfItsObjects) {
  hdc::test::TempDir dir;
  const auto source = hdc::test::source_dir() / "tests/reports/data/eval_a";
  for (const auto& entry : std::filesystem::directory_iterator(source))
    if (entry.is_regular_file())
      std::filesystem::copy_file(entry.path(), dir.path() / entry.path().filename());
  std::ofstream(dir.path() / "frames.csv", std::ios::trunc)
      << "frame_id,camera,scene_type,objects\n"
         "scene1/0/d435,d435,cluttered,3 5\n"
         "scene1/0/l515,l515,cluttered,3 5\n"
         "scene7/2/d435,d435,isolated,\n"
         "scene7/2/l515,l515,isolated,\n"
         "scene9/4/d435,d435,cluttered,5\n"
         "scene9/4/l515,l515,isolated,\n";
  const EvalRun run = load_eval_run(dir.path());
  EXPECT_EQ(run.frames.at("scene1/0/d435").objects, (std::vector<std::string>{"3", "5"}));
  EXPECT_TRUE(run.frames.at("scene7/2/d435").objects.empty());
  // HDCNet's factors: scene1/0/d435 .8, scene1/0/l515 .9, scene9/4/d435 1.1.
  std::map<std::string, GroupMetrics> hdcnet;
  for (const auto& g : breakdown(run, GroupBy::Object))
    if (g.method == "HDCNet") hdcnet[g.group] = g;
  ASSERT_EQ(hdcnet.size(), 2u);
  EXPECT_EQ(hdcnet.at("3").frames, 2u);
  EXPECT_NEAR(hdcnet.at("3").values[0], 0.0121 * (0.8 + 0.9) / 2, 1e-12);
  EXPECT_EQ(hdcnet.at("5").frames, 3u);
  EXPECT_NEAR(hdcnet.at("5").values[0], 0.0121 * (0.8 + 0.9 + 1.1) / 3, 1e-12);
  // Numeric ids in numeric order.
  EvalRun many = run;
  many.frames.at("scene9/4/d435").objects = {"10", "2", "b"};
  std::vector<std::string> order;
  for (const auto& g : breakdown(many, GroupBy::Object))
    if (g.method == "HDCNet") order.push_back(g.group);
  EXPECT_EQ(order, (std::vector<std::string>{"2", "3", "5", "10", "b"}));
  // The bundled run (frames.csv without the column) has no object groups.
  EXPECT_TRUE(breakdown(one_run_a(), GroupBy::Object).empty());
}
