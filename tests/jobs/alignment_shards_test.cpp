// `hdc-eval align` as a job like the main one: shards, resume after being stopped (twice),
// merge to exactly the single run's files; the folder rules of jobs/output_folder.h.
#include <gtest/gtest.h>

#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "io/synth.h"
#include "jobs/alignment_run.h"
#include "jobs/error.h"
#include "jobs/merge.h"
#include "jobs/output_folder.h"
#include "support/test_support.h"

namespace {

namespace fs = std::filesystem;
using hdc::test::read_text;
using hdc::test::TempDir;

// About 40 generated TransCG frames, small enough to check quickly.
const hdc::io::DatasetOptions& forty_frames() {
  static TempDir* dir = new TempDir();
  static const hdc::io::DatasetOptions options = [] {
    hdc::io::synth::SynthOptions synth;
    synth.seed = 11;
    synth.scenes = 4;
    synth.perspectives = 5;
    synth.width = 160;
    synth.height = 120;
    hdc::io::synth::write_transcg(dir->path() / "transcg", synth);
    hdc::io::DatasetOptions d;
    d.dataset = "transcg";
    d.root = dir->path() / "transcg";
    d.split = "all";
    return d;
  }();
  return options;
}

hdc::jobs::AlignmentRunOptions align(const fs::path& out, std::size_t k = 0, std::size_t n = 1) {
  hdc::jobs::AlignmentRunOptions o;
  o.dataset = forty_frames();
  o.out = out;
  o.shard_index = k;
  o.shard_count = n;
  o.checkpoint_seconds = 0.0;
  o.max_overlays = 3;
  o.command = "align test";
  return o;
}

// Stops the run (as a kill would) once `after` more frames are done in this call.
void stop_after(hdc::jobs::AlignmentRunOptions& o, std::size_t after) {
  auto first = std::make_shared<std::optional<std::size_t>>();
  o.progress_interval_seconds = 0.0;
  o.progress = [first, after](const hdc::runs::EvaluationProgress& p) {
    if (!*first) *first = p.done;
    if (p.done >= **first + after) throw std::runtime_error("stopped");
  };
}

const char* const kFiles[] = {"alignment.csv", "alignment.json", "flagged.txt", "alignment.html",
                              "alignment_frames.jsonl"};

TEST(AlignmentShards, ThreeShardsOneStoppedTwiceMergeToTheSingleRun) {
  TempDir dir;
  const std::size_t n = hdc::io::open_dataset(forty_frames())->size();
  ASSERT_GE(n, 39u);
  const auto single = hdc::jobs::run_alignment(align(dir / "single"));
  ASSERT_EQ(single.report.frames.size(), n);
  ASSERT_TRUE(hdc::jobs::read_completion(dir / "single"));

  std::vector<fs::path> shards;
  for (std::size_t k = 0; k < 3; ++k) {
    const fs::path out = dir / ("s" + std::to_string(k + 1));
    shards.push_back(out);
    if (k == 1) {
      for (int stop = 0; stop < 2; ++stop) {
        auto o = align(out, k, 3);
        stop_after(o, 3);
        EXPECT_THROW(hdc::jobs::run_alignment(o), std::runtime_error);
        EXPECT_FALSE(hdc::jobs::read_completion(out));
        EXPECT_TRUE(fs::exists(out / ".hdc-partial"));
      }
      const auto resumed = hdc::jobs::run_alignment(align(out, k, 3));
      EXPECT_GE(resumed.resumed_frames, 6u);
    } else {
      hdc::jobs::run_alignment(align(out, k, 3));
    }
    EXPECT_TRUE(hdc::jobs::read_completion(out));
  }
  const auto merged = hdc::jobs::run_merge({shards, dir / "merged", false, "merge"});
  ASSERT_TRUE(merged.alignment);
  EXPECT_EQ(merged.shards, 3u);
  for (const char* f : kFiles)
    EXPECT_EQ(read_text(dir / "merged" / f), read_text(dir / "single" / f)) << f;
  for (const auto& [id, overlay] : single.report.overlays)
    EXPECT_EQ(read_text(dir / "merged" / overlay), read_text(dir / "single" / overlay)) << id;
  EXPECT_TRUE(hdc::jobs::read_completion(dir / "merged"));

  // The same command into a finished folder has nothing to do; another one is refused.
  EXPECT_TRUE(hdc::jobs::run_alignment(align(dir / "single")).already_finished);
  auto other = align(dir / "single");
  other.checks.thresholds.rot_deg = 0.25;
  std::string e;
  try {
    hdc::jobs::run_alignment(other);
  } catch (const hdc::jobs::JobError& error) {
    e = error.what();
  }
  EXPECT_NE(e.find("it differs in: checks"), std::string::npos) << e;
  // A missing shard, or a shard of another run, is named.
  try {
    hdc::jobs::run_merge({{shards[0], shards[2]}, dir / "m2", false, "merge"});
    ADD_FAILURE() << "merged with a shard missing";
  } catch (const hdc::jobs::JobError& error) {
    EXPECT_NE(std::string(error.what()).find("shard 2/3 is missing"), std::string::npos)
        << error.what();
  }
}

}  // namespace
