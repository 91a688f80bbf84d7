// jobs::run_alignment called directly on the synthetic TransCG frames.
#include "jobs/alignment_run.h"

#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "job_fixture.h"
#include "jobs/error.h"
#include "support/test_support.h"

namespace {

namespace fs = std::filesystem;

TEST(AlignmentRunJob, ChecksEveryFrameAndWritesTheReport) {
  hdc::test::TempDir dir;
  hdc::jobs::AlignmentRunOptions o;
  o.dataset = hdc::test::small_transcg();
  o.out = dir / "align";
  o.command = "align test";
  const auto r = hdc::jobs::run_alignment(o);
  const std::size_t n = hdc::io::open_dataset(o.dataset)->size();
  EXPECT_EQ(r.report.frames.size(), n);
  EXPECT_EQ(r.by_status[0] + r.by_status[1] + r.by_status[2] + r.by_status[3], n);
  EXPECT_EQ(r.skipped, 0u);
  for (const char* f : {"alignment.csv", "alignment.json", "flagged.txt", "alignment.html"})
    EXPECT_TRUE(fs::exists(dir / "align" / f)) << f;
  const auto json = nlohmann::json::parse(hdc::test::read_text(dir / "align" / "alignment.json"));
  const auto run = nlohmann::json::parse(hdc::test::read_text(dir / "align" / "alignment_run.json"));
  EXPECT_EQ(run["provenance"]["command"], "align test");
  // The same frames in dataset order, whatever the thread count.
  o.threads = 1;
  o.out = dir / "align1";
  const auto serial = hdc::jobs::run_alignment(o);
  ASSERT_EQ(serial.report.frames.size(), n);
  for (std::size_t i = 0; i < n; ++i)
    EXPECT_EQ(serial.report.frames[i].frame_id, r.report.frames[i].frame_id);
  EXPECT_EQ(hdc::test::read_text(dir / "align1" / "alignment.csv"),
            hdc::test::read_text(dir / "align" / "alignment.csv"));
}

TEST(AlignmentRunJob, ThresholdsThatAreNotPositiveNumbersAreRefused) {
  hdc::test::TempDir dir;
  hdc::jobs::AlignmentRunOptions o;
  o.dataset = hdc::test::small_transcg();
  o.out = dir / "align";
  EXPECT_EQ(o.invalid_reason(), "");
  o.checks.thresholds.rot_deg = std::nan("");
  EXPECT_NE(o.invalid_reason().find("--threshold-rot-deg"), std::string::npos);
  EXPECT_THROW(hdc::jobs::run_alignment(o), hdc::jobs::JobError);
  o.checks.thresholds.rot_deg = 1.0;
  o.checks.thresholds.px = 0.0;
  EXPECT_NE(o.invalid_reason().find("--threshold-px"), std::string::npos);
  EXPECT_FALSE(fs::exists(dir / "align"));
}

}  // namespace
