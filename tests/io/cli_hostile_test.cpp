// Hostile inputs through the built binary: run-model's input range and --out checks, a
// non-UTF-8 OUTDIR refused before any scoring.
#include <gtest/gtest.h>

#include <fstream>
#include <vector>

#include "io/npy.h"
#include "support/test_support.h"

namespace {

namespace fs = std::filesystem;
using hdc::test::run_command;
using hdc::test::TempDir;

std::string q(const fs::path& p) {
  std::string quoted(1, '\'');
  quoted.append(p.string()).append(1, '\'');
  return quoted;
}

bool contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

class RunModelInputs : public ::testing::Test {
 protected:
  void SetUp() override {
    weights =
        hdc::test::source_dir() / "tests" / "model" / "golden" / "hdcnet-smfm0-btmfm0-240x320.h5";
    std::vector<float> rgb(3 * 128 * 160, 0.5f), depth(128 * 160, 0.8f);
    hdc::io::write_npy(dir / "rgb.npy", {3, 128, 160}, rgb.data());
    hdc::io::write_npy(dir / "depth.npy", {128, 160}, depth.data());
    for (float& v : rgb) v *= 255.0f;
    hdc::io::write_npy(dir / "rgb255.npy", {3, 128, 160}, rgb.data());
    for (float& v : depth) v *= 1000.0f;
    hdc::io::write_npy(dir / "depth_mm.npy", {128, 160}, depth.data());
  }
  int run(const std::string& rgb, const std::string& depth, const fs::path& out, std::string* log) {
    return run_command(hdc::test::hdc_eval_command() + " run-model --weights " + q(weights) +
                           " --rgb " + q(dir / rgb) + " --depth " + q(dir / depth) + " --out " +
                           q(out) + " --threads 1",
                       log);
  }
  TempDir dir;
  fs::path weights;
};

TEST_F(RunModelInputs, RgbIn0To255IsRefused) {
  std::string log;
  EXPECT_NE(run("rgb255.npy", "depth.npy", dir / "p.npy", &log), 0) << log;
  EXPECT_TRUE(contains(log, (dir / "rgb255.npy").string())) << log;
  EXPECT_TRUE(contains(log, "expects 0..1")) << log;
  EXPECT_FALSE(fs::exists(dir / "p.npy"));
}

TEST_F(RunModelInputs, DepthInMillimetresIsRefused) {
  std::string log;
  EXPECT_NE(run("rgb.npy", "depth_mm.npy", dir / "p.npy", &log), 0) << log;
  EXPECT_TRUE(contains(log, (dir / "depth_mm.npy").string())) << log;
  EXPECT_TRUE(contains(log, "millimetres where metres are expected")) << log;
}

TEST_F(RunModelInputs, OutEqualToAnInputIsRefused) {
  std::string log;
  const std::string before = [&] {
    std::ifstream in(dir / "depth.npy", std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }();
  EXPECT_NE(run("rgb.npy", "depth.npy", dir / "." / "depth.npy", &log), 0) << log;
  EXPECT_TRUE(contains(log, "--out is an input of this command")) << log;
  std::ifstream in(dir / "depth.npy", std::ios::binary);
  EXPECT_EQ(std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()),
            before);
  EXPECT_EQ(run("rgb.npy", "depth.npy", dir / "p.npy", &log), 0) << log;  // in range: runs
}

TEST(MainJob, NonUtf8OutdirIsRefusedBeforeScoring) {
  TempDir dir;
  std::string log;
  ASSERT_EQ(run_command(hdc::test::hdc_eval_command() + " synth --layout transcg --out " +
                            q(dir / "t") + " --scenes 2 --perspectives 1 --width 64 --height 36",
                        &log),
            0)
      << log;
  const fs::path out = dir.path().string() + "/out-\xff";
  EXPECT_NE(run_command(hdc::test::hdc_eval_command() + " --dataset transcg --root " +
                            q(dir / "t") + " --split all --method raw --out " + q(out),
                        &log),
            0);
  EXPECT_TRUE(contains(log, "OUTDIR path is not valid UTF-8")) << log;
  EXPECT_TRUE(contains(log, "out-\\xFF")) << log;
  EXPECT_FALSE(contains(log, "json")) << log;
  EXPECT_FALSE(fs::exists(out));  // refused before anything was created or scored
}

// An unsigned option given a sign or beyond 2^64 - 1 is refused, not wrapped or saturated.
TEST(NumberOptions, SeedsThatAreNotWholeNumbersAreRefused) {
  TempDir dir;
  std::string log;
  for (const char* seed : {"-1", "99999999999999999999", "+3", "1e3"}) {
    EXPECT_NE(run_command(hdc::test::hdc_eval_command() + " synth --layout transcg --seed " + seed +
                              " --out " + q(dir / "s"),
                          &log),
              0)
        << seed;
    EXPECT_TRUE(contains(log, "--seed")) << seed << ": " << log;
    EXPECT_FALSE(fs::exists(dir / "s")) << seed;
  }
  EXPECT_EQ(run_command(hdc::test::hdc_eval_command() +
                            " synth --layout transcg --scenes 1 --perspectives 1 --width 64 "
                            "--height 48 --seed 18446744073709551615 --out " +
                            q(dir / "s"),
                        &log),
            0)
      << log;
}

// Out of memory under `ulimit -v`: the message names that limit, not the system's memory.
TEST(MemoryLimits, RunningOutUnderUlimitNamesTheLimit) {
#if defined(__SANITIZE_ADDRESS__)
  GTEST_SKIP() << "AddressSanitizer reserves its shadow memory beyond any ulimit -v";
#else
  TempDir dir;
  std::vector<float> rgb(3 * 2048 * 2048, 0.5f), depth(2048 * 2048, 0.8f);
  hdc::io::write_npy(dir / "rgb.npy", {3, 2048, 2048}, rgb.data());
  hdc::io::write_npy(dir / "depth.npy", {2048, 2048}, depth.data());
  const fs::path weights =
      hdc::test::source_dir() / "tests" / "model" / "golden" / "hdcnet-smfm0-btmfm0-240x320.h5";
  std::string log;
  EXPECT_EQ(run_command("ulimit -v 900000; exec " + hdc::test::hdc_eval_command() +
                            " run-model --weights " + q(weights) + " --rgb " + q(dir / "rgb.npy") +
                            " --depth " + q(dir / "depth.npy") + " --out " + q(dir / "p.npy") +
                            " --threads 1",
                        &log),
            1)
      << log;
  EXPECT_TRUE(contains(log, "RLIMIT_AS (ulimit -v 900000)")) << log;
  EXPECT_FALSE(contains(log, "available)")) << log;
#endif
}

}  // namespace
