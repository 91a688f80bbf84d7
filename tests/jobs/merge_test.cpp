// jobs::run_merge called directly: two shards merge to the single run's results; inputs that
// are not the complete shards of one run, or an output folder that is one of them, are refused;
// so are merge and report options without inputs or --out.
#include "jobs/merge.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "job_fixture.h"
#include "jobs/error.h"
#include "jobs/evaluation_run.h"
#include "jobs/report_run.h"
#include "support/test_support.h"

namespace {

namespace fs = std::filesystem;
using hdc::jobs::JobError;

void run_shard(const fs::path& out, std::size_t index, std::size_t count) {
  hdc::jobs::EvaluationRunOptions o;
  o.dataset = hdc::test::small_transcg();
  o.methods = {"raw"};
  o.out = out;
  o.write_report = false;
  o.shard_index = index;
  o.shard_count = count;
  hdc::jobs::run_evaluation(o);
}

nlohmann::json summary_without_provenance(const fs::path& out) {
  auto j = nlohmann::json::parse(hdc::test::read_text(out / "summary.json"));
  j.erase("provenance");
  return j;
}

class MergeJob : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new hdc::test::TempDir();
    run_shard(*dir_ / "single", 0, 1);
    run_shard(*dir_ / "s1", 0, 2);
    run_shard(*dir_ / "s2", 1, 2);
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }
  static fs::path at(const std::string& name) { return *dir_ / name; }
  static hdc::test::TempDir* dir_;
  hdc::test::TempDir local_;
};
hdc::test::TempDir* MergeJob::dir_ = nullptr;

TEST_F(MergeJob, TwoShardsGiveTheSingleRun) {
  const auto merged = hdc::jobs::run_merge({{at("s2"), at("s1")}, local_ / "m", false, "merge"});
  EXPECT_EQ(merged.shards, 2u);
  EXPECT_TRUE(merged.report.empty());
  EXPECT_EQ(summary_without_provenance(local_ / "m"), summary_without_provenance(at("single")));
  EXPECT_EQ(hdc::test::read_text(local_ / "m" / "per_frame.csv"),
            hdc::test::read_text(at("single") / "per_frame.csv"));
  EXPECT_EQ(hdc::test::read_text(local_ / "m" / "frame_scores.jsonl"),
            hdc::test::read_text(at("single") / "frame_scores.jsonl"));
  const auto run = nlohmann::json::parse(hdc::test::read_text(local_ / "m" / "run.json"));
  EXPECT_EQ(run["merged_from"].size(), 2u);
  EXPECT_EQ(run["fingerprint"]["shard"]["count"], 1);
}

TEST_F(MergeJob, IncompleteOrRepeatedShardsAreRefused) {
  EXPECT_THROW(hdc::jobs::run_merge({{at("s1")}, local_ / "m", false, ""}), JobError);
  EXPECT_THROW(hdc::jobs::run_merge({{at("s1"), at("s1")}, local_ / "m", false, ""}), JobError);
  EXPECT_THROW(hdc::jobs::run_merge({{at("s1"), at("single")}, local_ / "m", false, ""}), JobError);
  EXPECT_THROW(hdc::jobs::run_merge({{}, local_ / "m", false, ""}), JobError);
  EXPECT_FALSE(fs::exists(local_ / "m"));
}

TEST_F(MergeJob, InvalidOptionsAreRefusedByOption) {
  const auto refusal = [](const hdc::jobs::MergeOptions& o) {
    try {
      hdc::jobs::run_merge(o);
    } catch (const JobError& e) {
      return std::string(e.what());
    }
    return std::string("(accepted)");
  };
  EXPECT_NE(refusal({{}, local_ / "m", false, ""}).find("no shard OUTDIR"), std::string::npos);
  EXPECT_NE(refusal({{at("s1"), at("s2")}, "", false, ""}).find("--out is required"),
            std::string::npos);
  const hdc::jobs::ReportRunOptions report{{at("s1")}, {}, "", false};
  EXPECT_NE(report.invalid_reason().find("--out is required"), std::string::npos);
  EXPECT_THROW(hdc::jobs::run_report(report), JobError);
  EXPECT_NE(hdc::jobs::ReportRunOptions{}.invalid_reason().find("--from"), std::string::npos);
}

// Writing into one of the inputs would overwrite the shard being read.
TEST_F(MergeJob, OutputFolderThatIsAnInputIsRefused) {
  const std::string before = hdc::test::read_text(at("s1") / "summary.json");
  try {
    hdc::jobs::run_merge({{at("s1"), at("s2")}, at("s1") / ".", false, ""});
    ADD_FAILURE() << "merged into an input";
  } catch (const JobError& e) {
    EXPECT_NE(std::string(e.what()).find("is one of the inputs"), std::string::npos) << e.what();
  }
  EXPECT_EQ(hdc::test::read_text(at("s1") / "summary.json"), before);
}

}  // namespace
