// jobs::run_evaluation called directly: the OUTDIR it writes, the result it returns, options it
// refuses before doing any work, and --shard parsing.
#include "jobs/evaluation_run.h"
#include "jobs/output_folder.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>

#include "job_fixture.h"
#include "jobs/error.h"
#include "support/test_support.h"

namespace {

namespace fs = std::filesystem;
using hdc::jobs::EvaluationRunOptions;
using hdc::jobs::JobError;

EvaluationRunOptions baselines(const fs::path& out) {
  EvaluationRunOptions o;
  o.dataset = hdc::test::small_transcg();
  o.methods = {"raw", "inpaint"};
  o.out = out;
  o.write_report = false;
  o.command = "test";
  return o;
}

std::size_t frame_count() { return hdc::io::open_dataset(hdc::test::small_transcg())->size(); }

TEST(EvaluationRunJob, WritesTheOutdirAndReturnsTheResult) {
  hdc::test::TempDir dir;
  const auto run = hdc::jobs::run_evaluation(baselines(dir / "out"));
  ASSERT_EQ(run.result.methods.size(), 2u);
  EXPECT_EQ(run.result.methods[0].name, "raw");
  EXPECT_EQ(run.result.methods[1].name, "inpaint");
  EXPECT_EQ(run.result.frames.size(), frame_count());
  EXPECT_EQ(run.protocol.name, "transcg");
  EXPECT_EQ(run.resumed_frames, 0u);
  EXPECT_EQ(run.summary, dir / "out" / "summary.json");
  EXPECT_TRUE(run.report.empty());
  for (const char* f : {"summary.json", "per_frame.csv", "summary.csv", "frames.csv",
                        "frame_scores.jsonl", "run.json"})
    EXPECT_TRUE(fs::exists(dir / "out" / f)) << f;
  EXPECT_FALSE(fs::exists(dir / "out" / ".hdc-partial"));
  EXPECT_FALSE(fs::exists(dir / "out" / "report.html"));
  const auto record = nlohmann::json::parse(hdc::test::read_text(dir / "out" / "run.json"));
  EXPECT_EQ(record["fingerprint"]["methods"].size(), 2u);
  EXPECT_EQ(record["selection"]["selected"].get<std::size_t>(), frame_count());
  const auto summary = nlohmann::json::parse(hdc::test::read_text(dir / "out" / "summary.json"));
  EXPECT_EQ(summary["provenance"]["command"], "test");
}

TEST(EvaluationRunJob, NoticesUnknownExcludedIds) {
  hdc::test::TempDir dir;
  std::ofstream(dir / "exclude.txt") << "no-such-frame\n";
  auto options = baselines(dir / "out");
  options.methods = {"raw"};
  options.exclude = dir / "exclude.txt";
  std::vector<std::string> notices;
  options.notice = [&notices](const std::string& text) { notices.push_back(text); };
  const auto run = hdc::jobs::run_evaluation(options);
  EXPECT_EQ(run.result.unknown_excludes, 1u);
  ASSERT_EQ(notices.size(), 1u);
  EXPECT_NE(notices[0].find("not in the selected frames"), std::string::npos) << notices[0];
}

TEST(EvaluationRunJob, InvalidOptionsAreRefusedBeforeAnyWork) {
  hdc::test::TempDir dir;
  const auto refused = [&](EvaluationRunOptions o, const std::string& expected) {
    EXPECT_NE(o.invalid_reason().find(expected), std::string::npos) << o.invalid_reason();
    try {
      hdc::jobs::run_evaluation(o);
      ADD_FAILURE() << "accepted: " << expected;
    } catch (const JobError& e) {
      EXPECT_NE(std::string(e.what()).find(expected), std::string::npos) << e.what();
    }
    EXPECT_FALSE(fs::exists(dir / "out")) << expected;
  };
  EXPECT_EQ(baselines(dir / "out").invalid_reason(), "");
  auto o = baselines(dir / "out");
  o.dataset.dataset.clear();
  refused(o, "--dataset is required");
  o = baselines(dir / "out");
  o.dataset.root.clear();
  refused(o, "--root is required");
  o = baselines("");
  EXPECT_NE(o.invalid_reason().find("--out is required"), std::string::npos);
  o = baselines(dir / "out");
  o.checkpoint_seconds = std::nan("");
  refused(o, "--checkpoint-seconds");
  o = baselines(dir / "out");
  o.threads = 5000;
  refused(o, "--threads 5000");
  o = baselines(dir / "out");
  o.progress_interval_seconds = -1.0;
  refused(o, "progress_interval_seconds");
  o = baselines(dir / "out");
  o.checkpoint_seconds = -1.0;
  refused(o, "--checkpoint-seconds");
  o = baselines(dir / "out");
  o.overrides.min_depth = std::nan("");
  refused(o, "--min-depth");
  o = baselines(dir / "out");
  o.overrides.max_depth = std::numeric_limits<double>::quiet_NaN();
  refused(o, "--max-depth");
  o = baselines(dir / "out");
  o.shard_index = 2;
  o.shard_count = 2;
  refused(o, "--shard");
  o = baselines(dir / "out");
  o.methods = {"raw", "median"};
  refused(o, "--method 'median'");
}

TEST(EvaluationRunJob, NoMethodIsAnError) {
  hdc::test::TempDir dir;
  auto o = baselines(dir / "out");
  o.methods.clear();
  EXPECT_THROW(hdc::jobs::run_evaluation(o), JobError);
}

TEST(EvaluationRunJob, ShardParsingIsStrict) {
  using hdc::jobs::parse_shard;
  EXPECT_EQ(parse_shard(""), (std::pair<std::size_t, std::size_t>{0, 1}));
  EXPECT_EQ(parse_shard("2/3"), (std::pair<std::size_t, std::size_t>{1, 3}));
  EXPECT_EQ(parse_shard("8/8"), (std::pair<std::size_t, std::size_t>{7, 8}));
  for (const char* bad : {"1/-2", "-1/2", "1/99999999999999999999", "0/2", "3/2", "1/2x", " 1/2",
                          "1/", "/2", "1", "1/+2", "a/b"})
    EXPECT_THROW(parse_shard(bad), JobError) << bad;
}

}  // namespace

namespace {

// A run that fails mid-way keeps its journal; another command into that OUTDIR is refused with
// a message naming --restart, which then discards it.
TEST(EvaluationRunJob, AnUnfinishedRunOfAnotherCommandNamesRestart) {
  hdc::test::TempDir dir;
  fs::create_directories(dir / "empty-store");
  auto failing = baselines(dir / "out");
  failing.methods.clear();
  failing.predictions = {{"stored", dir / "empty-store"}};
  EXPECT_ANY_THROW(hdc::jobs::run_evaluation(failing));
  ASSERT_TRUE(fs::exists(dir / "out" / ".hdc-partial"));
  auto other = baselines(dir / "out");
  try {
    hdc::jobs::run_evaluation(other);
    ADD_FAILURE() << "resumed a different command";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("--restart"), std::string::npos) << e.what();
  }
  other.restart = true;
  const auto run = hdc::jobs::run_evaluation(other);
  EXPECT_EQ(run.result.frames.size(), frame_count());
  EXPECT_FALSE(fs::exists(dir / "out" / ".hdc-partial"));
}

// Two runs into one OUTDIR at once: the second is refused while the first holds the folder's
// advisory lock.
TEST(EvaluationRunJob, AnOutdirInUseIsRefused) {
  hdc::test::TempDir dir;
  fs::create_directories(dir / "out");
  {
    const hdc::jobs::OutputFolder held(dir / "out");
    try {
      hdc::jobs::run_evaluation(baselines(dir / "out"));
      ADD_FAILURE() << "ran into a locked OUTDIR";
    } catch (const JobError& e) {
      EXPECT_NE(std::string(e.what()).find("in use by another run"), std::string::npos) << e.what();
    }
    EXPECT_FALSE(fs::exists(dir / "out" / ".hdc-partial"));
    EXPECT_FALSE(fs::exists(dir / "out" / "summary.json"));
  }
  EXPECT_NO_THROW(hdc::jobs::run_evaluation(baselines(dir / "out")));
  EXPECT_TRUE(fs::exists(dir / "out" / "summary.json"));
}

}  // namespace
