// Resuming a run re-scores a finished frame whose input files changed since it
// was scored (the journal records each frame's input fingerprint); invalid journal options are
// refused by field.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <functional>
#include <string>

#include "io/frame.h"
#include "io/input_fingerprint.h"
#include "metrics/error.h"
#include "runs/run_journal.h"
#include "support/test_support.h"

namespace hdc::runs {
namespace {

namespace fs = std::filesystem;

FrameResults frame(std::size_t position, const std::string& id) {
  FrameResults f;
  f.position = position;
  f.frame_id = id;
  f.camera = "d435";
  f.scene_type = "isolated";
  f.methods.resize(1);
  f.methods[0].error = "no score";  // a failed frame: the simplest valid results
  return f;
}

TEST(RunJournalInputs, ChangedInputFilesAreScoredAgain) {
  hdc::test::TempDir dir;
  const fs::path out = dir / "out";
  std::map<std::string, io::FrameSources> sources;
  for (const char* id : {"a", "b", "c"}) {
    sources[id].gt_depth = (dir / (std::string(id) + "-gt.png")).string();
    std::ofstream(sources[id].gt_depth) << "gt of " << id;
  }
  RunJournalOptions options;
  options.methods = 1;
  options.method_names = {"raw"};
  options.batch_frames = 1;
  options.input_fingerprint = [&](const std::string& id) {
    return io::input_fingerprint(sources.at(id));
  };
  const RunDescription description;  // a default run; the journal only checks it is this one
  const nlohmann::json fingerprint = to_json(description.fingerprint);
  {
    RunJournal journal(out, fingerprint, options);
    journal.add(frame(0, "a"), {});
    journal.add(frame(1, "b"), {});
    // killed here: no finish()
  }
  {
    RunJournal journal(out, fingerprint, options);
    EXPECT_EQ(journal.previous().size(), 2u);
    EXPECT_TRUE(journal.changed().empty());
  }
  std::ofstream(sources["b"].gt_depth) << "a new, longer ground truth";  // b's GT replaced
  {
    RunJournal journal(out, fingerprint, options);
    EXPECT_EQ(journal.previous().size(), 1u);
    EXPECT_TRUE(journal.previous().count("a"));
    ASSERT_EQ(journal.changed(), std::vector<std::string>{"b"});
    journal.add(frame(1, "b"), {});  // scored again
  }
  {
    // Resumed once more: b is there once (its old line was dropped), nothing is listed twice.
    RunJournal journal(out, fingerprint, options);
    EXPECT_EQ(journal.previous().size(), 2u);
    EXPECT_TRUE(journal.changed().empty());
    journal.add(frame(2, "c"), {});
    journal.finish(description);
    journal.close();
  }
  EXPECT_FALSE(fs::exists(out / ".hdc-partial"));
}

TEST(RunJournalOptionsCheck, InvalidOptionsAreRefusedByField) {
  hdc::test::TempDir dir;
  const nlohmann::json fingerprint = to_json(RunDescription().fingerprint);
  const auto refusal = [&](const std::function<void(RunJournalOptions&)>& change) {
    RunJournalOptions o;
    o.methods = 1;
    o.method_names = {"raw"};
    change(o);
    try {
      RunJournal journal(dir / "out", fingerprint, o);
    } catch (const MetricsError& e) {
      return std::string(e.what());
    }
    return std::string("(accepted)");
  };
  EXPECT_EQ(refusal([](RunJournalOptions&) {}), "(accepted)");
  EXPECT_NE(refusal([](RunJournalOptions& o) { o.batch_frames = 0; }).find("batch_frames = 0"),
            std::string::npos);
  EXPECT_NE(
      refusal([](RunJournalOptions& o) { o.batch_seconds = std::nan(""); }).find("batch_seconds"),
      std::string::npos);
  EXPECT_NE(refusal([](RunJournalOptions& o) { o.batch_seconds = -1.0; }).find("batch_seconds"),
            std::string::npos);
  EXPECT_NE(refusal([](RunJournalOptions& o) {
              o.kept_methods = {"inpaint"};
            }).find("kept_methods: 'inpaint'"),
            std::string::npos);
  EXPECT_NE(refusal([](RunJournalOptions& o) { o.methods = 2; }).find("method_names"),
            std::string::npos);
}

}  // namespace
}  // namespace hdc::runs
