// `hdc-eval bench`: the JSON contract (median/min seconds, the layers' FLOP count, GFLOP/s, peak
// RSS, the per-kind profile), the bf16 error report, and a clear error for a bad weights file.
// Timings are only checked for consistency, never against a speed target.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <string>

#include "model/precision.h"
#include "support/test_support.h"

namespace {

using hdc::test::hdc_eval_exe;
using hdc::test::run_command;
using hdc::test::source_dir;

std::string bench(const std::string& extra) {
  return hdc_eval_exe() + " bench --weights " +
         (source_dir() / "tests/model/golden/hdcnet-smfm1-btmfm1-240x320.h5").string() +
         " --width 96 --height 64 --threads 2 --iters 2 --warmup 1 --format json " + extra;
}

nlohmann::json run_json(const std::string& command) {
  std::string out;
  EXPECT_EQ(run_command(command + " 2>/dev/null", &out), 0) << out;
  return nlohmann::json::parse(out);
}

TEST(BenchCommand, JsonHasTheTimingsFlopMemoryAndProfile) {
  const nlohmann::json j = run_json(bench("--profile"));
  EXPECT_EQ(j.at("arch"), "hdcnet");
  EXPECT_EQ(j.at("precision"), "fp32");
  EXPECT_EQ(j.at("times_s").size(), 2u);
  EXPECT_GT(j.at("min_s").get<double>(), 0.0);
  EXPECT_LE(j.at("min_s").get<double>(), j.at("median_s").get<double>());
  EXPECT_GT(j.at("gflop").get<double>(), 0.0);
  EXPECT_NEAR(j.at("gflops_per_s").get<double>(),
              j.at("gflop").get<double>() / j.at("median_s").get<double>(), 1e-9);
  EXPECT_GE(j.at("peak_rss_mb").get<double>(), j.at("peak_rss_after_load_mb").get<double>());
  // The one-off costs, apart from the steady state: loading, and the first pass at the size.
  EXPECT_GT(j.at("load_s").get<double>(), 0.0);
  EXPECT_GT(j.at("first_pass_s").get<double>(), 0.0);
  const auto& p = j.at("profile");
  ASSERT_TRUE(p.contains("conv3x3")) << p.dump();
  EXPECT_GT(p.at("conv3x3").at("calls").get<int>(), 0);
  EXPECT_TRUE(p.contains("attention") && p.contains("mamba_scan")) << p.dump();
  // The per-kind FLOP add up to the model's count.
  double flop = 0.0;
  for (const auto& [kind, v] : p.items())
    if (v.contains("gflop")) flop += v.at("gflop").get<double>();
  EXPECT_NEAR(flop, j.at("gflop").get<double>(), 1e-6 * j.at("gflop").get<double>());
}

TEST(BenchCommand, Bf16ReportsItsErrorAgainstFp32) {
  if (!hdc::model::bf16_supported()) GTEST_SKIP() << "this CPU has no native bf16 arithmetic";
  const nlohmann::json j = run_json(bench("--precision bf16"));
  EXPECT_EQ(j.at("precision"), "bf16");
  const double worst = j.at("vs_fp32").at("max_abs_m"), mean = j.at("vs_fp32").at("mean_abs_m");
  EXPECT_GT(worst, 0.0) << "bf16 gave the fp32 output bit for bit";
  EXPECT_LE(mean, worst);
  EXPECT_LT(worst, 0.05);
}

TEST(BenchCommand, MissingWeightsFileIsOneLineNamingIt) {
  std::string out;
  EXPECT_NE(run_command(hdc_eval_exe() + " bench --weights /nonexistent/w.h5 2>&1", &out), 0);
  EXPECT_NE(out.find("/nonexistent/w.h5"), std::string::npos) << out;
}

}  // namespace
